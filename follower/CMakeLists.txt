# The follower (piconet slave). Its units form a library the tests link
# (tests/follower): the step (follower_step.cpp), the link to the leader
# (leader_link.cpp), the run that puts them together (follower_run.cpp) and
# the spawner that forks the followers of one host (spawner.cpp).
# main.cpp is the command line.
add_library(piconet_follower_units STATIC follower_step.cpp leader_link.cpp follower_run.cpp
                                          spawner.cpp)
target_include_directories(piconet_follower_units PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(piconet_follower_units PUBLIC piconet::net piconet::acl piconet::common
                                                    spdlog::spdlog)
piconet_target_options(piconet_follower_units)
add_executable(follower main.cpp)
target_link_libraries(follower PRIVATE piconet_succession piconet_follower_units spdlog::spdlog
                                       CLI11::CLI11)
piconet_target_options(follower)
piconet_compile_lightly(main.cpp)
