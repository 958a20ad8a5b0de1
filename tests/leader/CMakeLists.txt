# Tests of the leader's units that are not the run itself (piconet_leader_units).
piconet_add_test_folder(leader LIBS piconet_leader_units)
