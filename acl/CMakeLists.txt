# piconet::acl: FIPA-ACL (SC00061/SC00070) codec, stream framing, formation ontology.
piconet_add_layer(acl DEPS piconet::common)

add_executable(piconet-acl tool/acl_main.cpp)
target_link_libraries(piconet-acl PRIVATE piconet::acl nlohmann_json::nlohmann_json CLI11::CLI11)
piconet_target_options(piconet-acl)
piconet_compile_lightly(tool/acl_main.cpp)
