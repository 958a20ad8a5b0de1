# The leader (piconet master) executable. The run logic lives in functions:
# local_run.cpp (the whole formation in this process) and network_run.cpp
# (the piconet master over net/).
# The units that are not the run itself (the live view's feed, the terminal
# progress line) form a library the tests link (tests/leader).
add_library(piconet_leader_units STATIC terminal_progress.cpp view_feed.cpp)
target_include_directories(piconet_leader_units PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(piconet_leader_units PUBLIC piconet::view piconet::net piconet::common)
piconet_target_options(piconet_leader_units)
add_executable(leader main.cpp local_run.cpp network_run.cpp)
target_include_directories(leader PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(leader PRIVATE piconet_leader_units piconet::view piconet::net piconet::acl
                                     piconet::common spdlog::spdlog CLI11::CLI11)
piconet_target_options(leader)
