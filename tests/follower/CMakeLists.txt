# Tests of the follower's units (piconet_follower_units): the step and the
# run, the run driven through a fake link to the leader.
piconet_add_test_folder(follower LIBS piconet_follower_units)
