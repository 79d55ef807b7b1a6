add_executable(prolit_core_test test_rig.cpp test_sha256.cpp)
target_link_libraries(prolit_core_test PRIVATE prolit::core prolit_test_support GTest::gtest_main)
gtest_discover_tests(prolit_core_test DISCOVERY_TIMEOUT 60)
