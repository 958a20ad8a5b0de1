# The leader (piconet master) executable. The run logic lives in functions
# (local_run.cpp) that the networked modes reuse.
add_executable(leader main.cpp local_run.cpp)
target_include_directories(leader PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(leader PRIVATE piconet::common spdlog::spdlog CLI11::CLI11)
piconet_target_options(leader)
