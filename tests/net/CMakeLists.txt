piconet_add_test_folder(net LIBS piconet::net)
