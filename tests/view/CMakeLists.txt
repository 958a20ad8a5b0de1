piconet_add_test_folder(view LIBS piconet::view)
