# Integration tests run the real executables the way a user would.

# --- scripts/plot and scripts/report (plots and tables) -----------------------
# Synthesises run directories in the trace format, runs scripts/plot on them
# (PNG/SVG written, valid, legends; bad CSVs named by file and line), and runs
# scripts/report against a stand-in leader. Needs Debian's python3-matplotlib.
add_test(NAME integration.plot_and_report
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plot_test.py)
set_tests_properties(integration.plot_and_report PROPERTIES
  LABELS integration
  TIMEOUT 300
  ENVIRONMENT "PICONET_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
# --- end of scripts/plot and scripts/report ------------------------------------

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
