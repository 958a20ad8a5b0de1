# piconet::common: the math, no I/O. Eigen and nlohmann-json; {fmt} (privately)
# for the digits of the traces' numbers (common/shortest_double.hpp).
piconet_add_layer(common DEPS Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE_DEPS fmt::fmt)

# The observer's filter is small fixed-size Eigen algebra, run some hundred
# thousand times by its statistical tests; unoptimised (the sanitizer tree
# builds at -O0) they took four minutes of the suite under ASan. At -O1 the
# sanitizers still check every access (the optimisation level they suggest).
if(PICONET_SANITIZE)
  file(GLOB estimation_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/estimation/*.cpp)
  set_source_files_properties(${estimation_sources} PROPERTIES COMPILE_OPTIONS -O1)
endif()
