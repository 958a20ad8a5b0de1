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
