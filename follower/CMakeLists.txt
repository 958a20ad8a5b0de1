# The follower (piconet slave) executable.
add_executable(follower main.cpp)
target_link_libraries(follower PRIVATE piconet::common spdlog::spdlog CLI11::CLI11)
piconet_target_options(follower)
