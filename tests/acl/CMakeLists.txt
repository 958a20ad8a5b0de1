piconet_add_test_folder(acl LIBS piconet::acl)

# acl_tool_test runs the real piconet-acl executable.
if(TARGET acl_acl_tool_test)
  add_dependencies(acl_acl_tool_test piconet-acl)
  target_link_libraries(acl_acl_tool_test PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(acl_acl_tool_test
                             PRIVATE PICONET_ACL_TOOL="$<TARGET_FILE:piconet-acl>")
endif()
