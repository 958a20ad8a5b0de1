# acl_tool_test runs the real piconet-acl executable.
piconet_add_test_folder(acl LIBS piconet::acl nlohmann_json::nlohmann_json
                        DEFINITIONS PICONET_ACL_TOOL="$<TARGET_FILE:piconet-acl>"
                                    PICONET_PROTOCOL_DOC="${PROJECT_SOURCE_DIR}/acl/PROTOCOL.md"
                        DEPENDS piconet-acl)
