# The scenario tests read the shipped scenarios.
piconet_add_test_folder(common LIBS piconet::common
                        DEFINITIONS PICONET_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
# The observer's statistical tests at -O1 in the sanitizer tree too (see
# common/CMakeLists.txt).
if(PICONET_SANITIZE)
  set_source_files_properties(unicycle_ekf_test.cpp simulate_sensing_test.cpp
                              PROPERTIES COMPILE_OPTIONS -O1)
endif()
