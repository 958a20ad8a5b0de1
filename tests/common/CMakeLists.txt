piconet_add_test_folder(common LIBS piconet::common)
# The scenario tests read the shipped scenarios.
target_compile_definitions(common_scenario_json_test
                           PRIVATE PICONET_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
target_compile_definitions(common_simulate_link_test
                           PRIVATE PICONET_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
