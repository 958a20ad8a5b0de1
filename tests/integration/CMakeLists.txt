# Integration tests run the real executables the way a user would: through
# scripts/piconet, or by hand where a test needs a peer that misbehaves.
# Each is one CTest test with label "integration"; they make no timing
# assertion in lockstep and wait with generous timeouts (a loaded 2-core
# machine slows them down, it does not fail them), so lockstep tests run
# side by side. The realtime ones measure time: they take the lock
# piconet_realtime, so no two of them share the CPU (a test counts as realtime
# when its name says "realtime"; the live view and the Bluetooth guest take the
# lock too).
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter)

set(PICONET_INTEGRATION_STEPS 300 CACHE STRING
    "Steps of the shortened scenarios of the lockstep integration tests")

# What the integration tests run: `cmake --build --target
# piconet_integration_programs` builds it without the unit tests.
add_custom_target(piconet_integration_programs DEPENDS leader follower)

set(driver ${CMAKE_CURRENT_SOURCE_DIR}/piconet_integration.py)
set(work ${CMAKE_CURRENT_BINARY_DIR}/work)

# piconet_integration_test(<name> <test> [args...]): one CTest test.
function(piconet_integration_test name test)
  add_test(NAME integration.${name}
           COMMAND Python3::Interpreter ${driver}
                   --bin ${PROJECT_BINARY_DIR}
                   --launcher ${PROJECT_SOURCE_DIR}/scripts/piconet
                   --source ${PROJECT_SOURCE_DIR}
                   --work ${work}
                   --steps ${PICONET_INTEGRATION_STEPS}
                   ${test} ${ARGN})
  set_tests_properties(integration.${name} PROPERTIES
                       LABELS integration
                       TIMEOUT 900
                       SKIP_RETURN_CODE 77)
  # Each test uses its own scratch folder; see above for the lock.
  if(name MATCHES "realtime")
    set_tests_properties(integration.${name} PROPERTIES RESOURCE_LOCK piconet_realtime)
  endif()
endfunction()

# 1. Every formation scenario of scenarios/paper/ (those with followers).
file(GLOB paper_scenarios CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenarios/paper/*.json)
foreach(file IN LISTS paper_scenarios)
  file(READ ${file} text)
  string(JSON followers ERROR_VARIABLE no_followers LENGTH "${text}" followers)
  if(NOT no_followers AND followers GREATER 0)
    get_filename_component(stem ${file} NAME_WE)
    piconet_integration_test(paper.${stem} paper_lockstep ${file})
  endif()
endforeach()

piconet_integration_test(deep_formation deep_formation)                    # 2.
foreach(model ideal faults bluetooth-br)                                   # 2b.
  piconet_integration_test(link_lockstep.${model} link_lockstep ${model})
  piconet_integration_test(sensing_lockstep.${model} sensing_lockstep ${model})
endforeach()
piconet_integration_test(spawn_modes spawn_modes)                          # 2c.
piconet_integration_test(bit_efficient bit_efficient)
piconet_integration_test(leadership_local leadership_local)  # leadership that moves
foreach(variant scheduled_lost silent_paged)
  piconet_integration_test(leadership_lockstep.${variant} leadership_lockstep ${variant})
endforeach()
foreach(variant leader successor stopped)
  piconet_integration_test(leadership_killed_realtime.${variant} leadership_killed_realtime
                           ${variant})
endforeach()
piconet_integration_test(collisions collisions)
piconet_integration_test(realtime realtime)                                # 3.
foreach(model faults bluetooth-br)                                         # 3b.
  piconet_integration_test(realtime_link.${model} realtime_link ${model})
endforeach()
piconet_integration_test(realtime_link.faults_keyed realtime_link faults keyed)
piconet_integration_test(piconet_limit piconet_limit)                      # 4.
piconet_integration_test(join_timeout join_timeout)
piconet_integration_test(netns netns)                                      # 5.
piconet_integration_test(netns_leadership netns leadership)
piconet_integration_test(follower_killed_lockstep follower_killed_lockstep) # 6.
piconet_integration_test(follower_killed_realtime follower_killed_realtime)
piconet_integration_test(follower_silent_realtime follower_silent_realtime)
piconet_integration_test(rejoin_killed_realtime rejoin_killed_realtime)  # issue 11: rejoin
piconet_integration_test(rejoin_link_lost_realtime rejoin_link_lost_realtime)
piconet_integration_test(rejoin_disconnect_realtime rejoin_disconnect_realtime)
piconet_integration_test(leader_killed leader_killed)
piconet_integration_test(leader_killed_traces leader_killed_traces)
piconet_integration_test(interrupt interrupt)
piconet_integration_test(bad_peers bad_peers)                              # 7.
piconet_integration_test(rfcomm rfcomm)                                    # 8.

# Hostile peers against an authenticated piconet (issue 12): label hostile.
foreach(test hostile_fake_f1 hostile_replayed_join hostile_cancel hostile_idle_connections
             insecure_listen hostile_padded_replies hostile_bad_values hostile_one_byte_frames
             stalled_follower_lockstep hostile_claim_leadership)
  piconet_integration_test(${test} ${test})
  set_tests_properties(integration.${test} PROPERTIES LABELS "integration;hostile" TIMEOUT 300)
endforeach()

# --- scripts/plot and scripts/report (plots and tables) -----------------------
# Synthesises run directories in the trace format, runs scripts/plot on them
# (PNG/SVG written, valid, legends; bad CSVs named by file and line), and runs
# scripts/report against a stand-in leader. Needs Debian's python3-matplotlib.
add_test(NAME integration.plot_and_report
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plot_test.py)
# Label `python`: no C++ runs in it, so the sanitizer pass leaves it out.
set_tests_properties(integration.plot_and_report PROPERTIES
  LABELS "integration;python"
  TIMEOUT 300
  ENVIRONMENT "PICONET_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
# --- end of scripts/plot and scripts/report ------------------------------------

# --- binary traces (--trace-format binary: trace_<robot>.npy) -----------------
# leader --local both ways with a link model and sensing: the same doubles bit
# for bit, numpy.load and the plots read both; a lockstep run of processes in
# binary equal to leader --local byte for byte; kill -9 of the leader while it
# writes; bad files named by scripts/plot; a run with leadership in binary
# (the master field; --local, and processes whose periods are merged) read by
# numpy.load and drawn by scripts/plot. Needs Debian's python3-matplotlib.
add_test(NAME integration.binary_traces
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/binary_traces_test.py
                 --bin ${PROJECT_BINARY_DIR}
                 --source ${PROJECT_SOURCE_DIR}
                 --work ${CMAKE_CURRENT_BINARY_DIR}/binary_traces)
set_tests_properties(integration.binary_traces PROPERTIES LABELS integration TIMEOUT 600)

# scripts/bench --realtime on 2 s runs (3 followers at 50 Hz, bluetooth-br at
# 10 Hz): the paced baseline and the realtime runs happen and are read into
# the table and the JSON; then the lockstep bench with --pin 0. Nothing on
# time is asserted; it keeps time, so it takes the realtime lock.
add_test(NAME integration.bench_realtime
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench_realtime_test.py
                 --bin ${PROJECT_BINARY_DIR}
                 --source ${PROJECT_SOURCE_DIR}
                 --work ${CMAKE_CURRENT_BINARY_DIR}/bench_realtime)
set_tests_properties(integration.bench_realtime PROPERTIES
  LABELS "integration;slow" TIMEOUT 600 RESOURCE_LOCK piconet_realtime)

# --- scripts/link-study (sweeps of the link models through GNU parallel) ------
# A tiny sweep (3 s runs, 2 values per axis, 2 seeds) of faults and of
# bluetooth-br run by GNU parallel: the job list's format, the job log, the
# summary-only run folders and the table checked against the summaries it
# gathered. And the margin formulas of scripts/plotlib/margins.py, each
# against a direct computation.
add_test(NAME integration.link_study
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/link_study_test.py
                 --bin ${PROJECT_BINARY_DIR}
                 --source ${PROJECT_SOURCE_DIR}
                 --work ${CMAKE_CURRENT_BINARY_DIR}/link_study)
set_tests_properties(integration.link_study PROPERTIES LABELS integration TIMEOUT 600)
add_test(NAME integration.link_margins
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/link_margins_test.py)
set_tests_properties(integration.link_margins PROPERTIES
  LABELS "integration;python"
  TIMEOUT 300
  ENVIRONMENT "PICONET_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
# --- end of scripts/link-study ------------------------------------------------

find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  # The leader's command line: --help, exit codes, run directory (fast).
  add_test(NAME leader_cli
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_leader_cli.py
                   $<TARGET_FILE:leader>
                   ${PROJECT_SOURCE_DIR}/scenarios/examples/formation_four_robots.json)
  set_tests_properties(leader_cli PROPERTIES LABELS integration TIMEOUT 120)

  # Every experiment of paper section 7 with `leader --local`, checking the
  # acceptance numbers. Label `slow`: the sanitizer run leaves it out (-LE slow).
  add_test(NAME paper_scenarios
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_paper.py
                   $<TARGET_FILE:leader> ${PROJECT_SOURCE_DIR}/scenarios/paper
                   ${CMAKE_CURRENT_BINARY_DIR}/paper_runs)
  set_tests_properties(paper_scenarios PROPERTIES LABELS "integration;slow" TIMEOUT 900)
endif()

# --- the live view (leader --view) in headless Chromium ------------------------
# A --local replay, a lockstep and a realtime piconet, each watched by
# Debian's chromium: the page must have received states and drawn every
# robot; screenshots are left in the work folder. Skips (77) without chromium.
# The followers of its piconets come from PICONET_FOLLOWER_TREE (default this
# tree): the ThreadSanitizer preset builds only the targets that start a
# thread and takes the release tree's followers, which start none.
set(PICONET_FOLLOWER_TREE ${PROJECT_BINARY_DIR} CACHE PATH
    "Build tree whose follower the live view's piconets run")
add_test(NAME integration.live_view
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/live_view_test.py
                 --bin ${PROJECT_BINARY_DIR}
                 --follower-bin ${PICONET_FOLLOWER_TREE}
                 --source ${PROJECT_SOURCE_DIR}
                 --work ${CMAKE_CURRENT_BINARY_DIR}/live_view)
# The sanitizer builds watch the realtime piconet only: the replay and the
# lockstep run feed the same view server, which the release build checks.
if(PICONET_SANITIZE OR PICONET_SANITIZE_THREAD)
  set_tests_properties(integration.live_view PROPERTIES ENVIRONMENT LIVE_VIEW_ONLY_REALTIME=1)
endif()
set_tests_properties(integration.live_view PROPERTIES
                     LABELS "integration;chromium"
                     TIMEOUT 600
                     SKIP_RETURN_CODE 77
                     RESOURCE_LOCK piconet_realtime)
# --- end of the live view --------------------------------------------------------

# --- scripts/test-bluetooth (RFCOMM over virtual controllers in a qemu guest) ---
# The leader and its followers, each its own process, over real RFCOMM sockets
# between btvirt's emulated controllers in a Linux guest (software emulation:
# the host kernel needs no Bluetooth). Release build only: label `slow` keeps
# it out of the sanitizer run (-LE slow), and the guest gets the release
# binaries. Without qemu, busybox-static or the Debian packages it fails and
# says so; it does not skip. Its scratch folder (guest image, the downloaded
# kernel and BlueZ packages, the patched btvirt built once from BlueZ's source
# package, results) is build/bluetooth of the source tree. It runs the star
# layout (the leader on one controller) when the patched btvirt builds, else
# the per-follower fallback, and says which.
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  # The patched btvirt, built once from BlueZ's source package (minutes from
  # nothing), as a test of its own that holds no lock: it builds while the
  # host's realtime tests run, and the guest's test, which needs it, runs
  # after. It never fails the suite: when the build fails, the guest's test
  # runs the per-follower layout and says why (scripts/test-bluetooth).
  add_test(NAME integration.bluetooth_btvirt
           COMMAND sh -c "nice -n 10 \"$0\" \"$1\" \"$2\" >/dev/null || echo 'btvirt not built: integration.bluetooth falls back to the per-follower layout'"
                   ${PROJECT_SOURCE_DIR}/scripts/bluetooth/build-btvirt
                   ${PROJECT_SOURCE_DIR}/build/bluetooth/btvirt
                   ${PROJECT_SOURCE_DIR}/scripts/bluetooth/btvirt-acl-handle.patch)
  set_tests_properties(integration.bluetooth_btvirt PROPERTIES
                       LABELS "integration;bluetooth;slow"
                       TIMEOUT 900
                       COST 20000
                       FIXTURES_SETUP bluetooth_btvirt)
  add_test(NAME integration.bluetooth
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/test-bluetooth
                   --bin ${PROJECT_BINARY_DIR})
  set_tests_properties(integration.bluetooth PROPERTIES
                       LABELS "integration;bluetooth;slow"
                       TIMEOUT 900
                       # The longest test (the guest boots in software
                       # emulation): CTest starts it as early as it can, so
                       # that the lockstep tests run beside it
                       # (scripts/bluetooth/run-guest raises the emulator's
                       # priority for its timed phases); no realtime test
                       # of the host runs with it.
                       COST 10000
                       FIXTURES_REQUIRED bluetooth_btvirt
                       RESOURCE_LOCK piconet_realtime)
endif()
# --- end of scripts/test-bluetooth ----------------------------------------------

# --- acl/PROTOCOL.md held to the code: a follower written from it alone ------
# doc_follower.py (standard-library Python plus C's libm through ctypes) joins
# runs of the real leader over TCP loopback; in lockstep its trace must equal
# `leader --local`'s byte for byte (position_error emptied), and the leader's
# traces of every robot too. One test per case; the realtime one only checks
# that the run completes and the traces parse. See doc_follower_test.py.
set(PICONET_DOC_FOLLOWER_STEPS 1000 CACHE STRING
    "Steps of the shortened scenarios of the doc_follower tests")
foreach(case sbc_ssc bearing_schedule input_limits deep_mixed links realtime
             sbc_ssc_authenticated vectors)
  add_test(NAME integration.doc_follower.${case}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/doc_follower_test.py
                   --bin ${PROJECT_BINARY_DIR}
                   --source ${PROJECT_SOURCE_DIR}
                   --work ${CMAKE_CURRENT_BINARY_DIR}/doc_follower
                   --steps ${PICONET_DOC_FOLLOWER_STEPS}
                   ${case})
  set_tests_properties(integration.doc_follower.${case} PROPERTIES
                       LABELS integration
                       TIMEOUT 900)
  if(case MATCHES "realtime")
    set_tests_properties(integration.doc_follower.${case} PROPERTIES
                         RESOURCE_LOCK piconet_realtime)
  endif()
endforeach()
# --- end of acl/PROTOCOL.md held to the code ----------------------------------

# scripts/soak's smoke: 15 s of the realtime seven-follower formation at
# 100 Hz with followers killed and restarted (they rejoin) and hostile peers;
# the long run is `scripts/soak MINUTES` (README "Soak").
add_test(NAME soak.smoke
         COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/scripts/soak 0.25
                 --kill-every 2 --hostile-every 1.5 --sample 1
                 --out ${work}/soak --bin ${PROJECT_BINARY_DIR})
set_tests_properties(soak.smoke PROPERTIES LABELS "integration;slow" TIMEOUT 300
                     RESOURCE_LOCK piconet_integration)
