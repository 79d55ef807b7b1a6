add_executable(prolit_sensor_test test_camera_sensor.cpp)
target_link_libraries(prolit_sensor_test PRIVATE prolit::sensor prolit::renderer TBB::tbb prolit_test_support GTest::gtest_main)
gtest_discover_tests(prolit_sensor_test DISCOVERY_TIMEOUT 60)
