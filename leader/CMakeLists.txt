# The leader (piconet master) executable. The run logic lives in functions:
# local_run.cpp (the whole formation in this process) and network_run.cpp
# (the piconet master over net/).
add_executable(leader main.cpp local_run.cpp network_run.cpp view_feed.cpp)
target_include_directories(leader PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(leader PRIVATE piconet::net piconet::acl piconet::common spdlog::spdlog
                                     CLI11::CLI11)
piconet_target_options(leader)
