add_executable(prolit_estimator_test test_metrics.cpp test_stage2.cpp)
target_link_libraries(prolit_estimator_test PRIVATE prolit::estimator prolit::io prolit::renderer prolit::scenes GTest::gtest_main)
target_compile_definitions(prolit_estimator_test PRIVATE PROLIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(prolit_estimator_test DISCOVERY_TIMEOUT 60)
