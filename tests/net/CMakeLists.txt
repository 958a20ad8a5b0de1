# The authentication vectors are read from the protocol document.
piconet_add_test_folder(net LIBS piconet::net
                        DEFINITIONS PICONET_PROTOCOL_DOC="${PROJECT_SOURCE_DIR}/acl/PROTOCOL.md")
