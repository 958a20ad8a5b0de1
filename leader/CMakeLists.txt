# The leader (piconet master). Its units form a library the tests link
# (tests/leader): the formation plan, the roster, the clock policies
# (lockstep, realtime), the run that puts them together over a
# net::PeerNetwork, the live view's feed and the terminal progress line.
# The executable adds the command line (main.cpp), `--local` (local_run.cpp)
# and the real network (network_run.cpp: the hub and signals).
add_library(piconet_leader_units STATIC
  formation_plan.cpp roster.cpp reply_budget.cpp lockstep_clock.cpp realtime_clock.cpp leader_run.cpp
  terminal_progress.cpp view_feed.cpp leadership_merge.cpp network_run.cpp master_period.cpp)
target_include_directories(piconet_leader_units PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(piconet_leader_units PUBLIC piconet::view piconet::net piconet::acl piconet::common
                                                  spdlog::spdlog)
piconet_target_options(piconet_leader_units)
# A robot's process when the master's role moves (succession_run.cpp): it is
# master or follower by turns, so it links the follower's units too; the
# leader and the follower (a candidate) executables both run it.
add_library(piconet_succession STATIC succession_run.cpp)
target_include_directories(piconet_succession PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(piconet_succession PUBLIC piconet_leader_units piconet_follower_units)
piconet_target_options(piconet_succession)
# The role changes, the periods' summaries and their merge run once a
# handover or once a run: their speed does not matter.
piconet_compile_lightly(succession_run.cpp master_period.cpp leadership_merge.cpp)
add_executable(leader main.cpp local_run.cpp)
target_include_directories(leader PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(leader PRIVATE piconet_succession piconet_leader_units piconet::view piconet::net piconet::acl piconet::common
                                     spdlog::spdlog CLI11::CLI11)
piconet_target_options(leader)
piconet_compile_lightly(main.cpp)
