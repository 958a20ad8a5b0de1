piconet_add_test_folder(common LIBS piconet::common)
