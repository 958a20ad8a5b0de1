piconet_add_test_folder(acl LIBS piconet::acl)
