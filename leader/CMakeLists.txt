# The leader (piconet master) executable.
add_executable(leader main.cpp)
target_link_libraries(leader PRIVATE piconet::common spdlog::spdlog CLI11::CLI11)
piconet_target_options(leader)
