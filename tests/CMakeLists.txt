# The unit tests (one GoogleTest binary per folder) and the integration tests
# (the real programs, driven by Python). scripts/test builds the unit tests
# in the sanitizer tree only, and the integration tests' programs in both
# (target piconet_integration_programs).
if(PICONET_BUILD_UNIT_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(common)
  add_subdirectory(acl)
  add_subdirectory(net)
  add_subdirectory(view)
  add_subdirectory(leader)
  add_subdirectory(follower)
endif()
add_subdirectory(integration)
