# The scenario tests read the shipped scenarios.
piconet_add_test_folder(common LIBS piconet::common
                        DEFINITIONS PICONET_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
