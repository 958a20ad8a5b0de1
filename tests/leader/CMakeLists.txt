# Tests of the leader's units (piconet_leader_units): the roster, the clock
# policies and the run, driven with a fake network (fake_piconet.hpp).
piconet_add_test_folder(leader LIBS piconet_leader_units)
