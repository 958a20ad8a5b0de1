# The follower (piconet slave) executable: follower_run.cpp is the process,
# main.cpp its command line.
add_executable(follower main.cpp follower_run.cpp)
target_link_libraries(follower PRIVATE piconet::net piconet::acl piconet::common
                                       spdlog::spdlog CLI11::CLI11)
piconet_target_options(follower)
