# piconet_target_options(<target>): warnings and sanitizers for our own targets
# only. Third-party code and CMAKE_CXX_FLAGS are left alone.
function(piconet_target_options target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  if(PICONET_WARNINGS)
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
    if(PICONET_WERROR)
      target_compile_options(${target} PRIVATE -Werror)
    endif()
  endif()
  if(PICONET_SANITIZE)
    target_compile_options(${target} PUBLIC -fsanitize=address,undefined
                                            -fno-omit-frame-pointer
                                            -fno-sanitize-recover=undefined)
    target_link_options(${target} PUBLIC -fsanitize=address,undefined)
  endif()
  if(PICONET_SANITIZE_THREAD)
    target_compile_options(${target} PUBLIC -fsanitize=thread -fno-omit-frame-pointer)
    target_link_options(${target} PUBLIC -fsanitize=thread)
  endif()
  # The distributed run must reproduce simulate() to the last bit: never let
  # the compiler contract a*b+c into an FMA in one binary and not another.
  target_compile_options(${target} PRIVATE -ffp-contract=off)
endfunction()

# piconet_add_layer(<name> DEPS <targets...>): the library of one top-level
# folder, piconet_<name> with alias piconet::<name>. Sources are the folder's
# .cpp files, except files named main*.cpp or *_main.cpp, which belong to
# executables. Headers are included as "<folder>/<file>.hpp" from the root.
function(piconet_add_layer name)
  cmake_parse_arguments(ARG "" "" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  list(FILTER sources EXCLUDE REGEX "/(main[^/]*|[^/]*_main)\\.cpp$")
  if(sources)
    add_library(piconet_${name} STATIC ${sources})
    target_include_directories(piconet_${name} PUBLIC ${PROJECT_SOURCE_DIR})
    target_link_libraries(piconet_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
    piconet_target_options(piconet_${name})
  else()  # a layer with headers only (so far)
    add_library(piconet_${name} INTERFACE)
    target_include_directories(piconet_${name} INTERFACE ${PROJECT_SOURCE_DIR})
    target_link_libraries(piconet_${name} INTERFACE ${ARG_DEPS})
    target_compile_features(piconet_${name} INTERFACE cxx_std_20)
  endif()
  add_library(piconet::${name} ALIAS piconet_${name})
endfunction()

# piconet_add_test_folder(<folder> LIBS <targets...> [DEFINITIONS <defs...>]
#                         [DEPENDS <targets...>]): one GoogleTest binary,
# <folder>_tests, from every *_test.cpp (and *_support.cpp) in tests/<folder>,
# registered with CTest test by test (label = folder). One binary per folder,
# not one per file: a layer's tests share one link step and one main().
function(piconet_add_test_folder folder)
  cmake_parse_arguments(ARG "" "" "LIBS;DEFINITIONS;DEPENDS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/*_support.cpp)
  set(target ${folder}_tests)
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${target} PRIVATE ${ARG_DEFINITIONS})
  if(ARG_DEPENDS)
    add_dependencies(${target} ${ARG_DEPENDS})
  endif()
  piconet_target_options(${target})
  # The code under test is the libraries', compiled as the build type says;
  # the tests' own code needs no -O3 (it costs a quarter more compile time).
  if(CMAKE_BUILD_TYPE STREQUAL "Release")
    target_compile_options(${target} PRIVATE -O1)
  endif()
  gtest_discover_tests(${target} PROPERTIES LABELS ${folder} DISCOVERY_TIMEOUT 60)
endfunction()

# piconet_compile_lightly(<source>...): sources in the calling folder whose
# speed does not matter (a program's command line, parsed once by CLI11's
# header-only implementation; the live view's web server, which sends a few
# snapshots a second) are compiled at -O1 in a Release build: -O3 costs about
# 40 % more compile time on them (g++ 12: 17 s against 12 s for each
# program's main.cpp, 35 s against 24 s for view/live_view.cpp) for nothing.
# The formation's arithmetic is not in them, and it would not change: without
# -ffast-math every -O level gives the same IEEE results.
function(piconet_compile_lightly)
  if(CMAKE_BUILD_TYPE STREQUAL "Release")
    set_source_files_properties(${ARGN} DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                                PROPERTIES COMPILE_OPTIONS -O1)
  endif()
endfunction()
