add_executable(prolit_estimator_test test_metrics.cpp test_stage2.cpp test_detection.cpp test_detection_ap.cpp test_eval_report.cpp test_vsd.cpp
  test_bootstrap.cpp)
target_link_libraries(prolit_estimator_test PRIVATE prolit::estimator prolit::io prolit::renderer prolit::scenes prolit_test_support GTest::gtest_main)
target_compile_definitions(prolit_estimator_test PRIVATE PROLIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(prolit_estimator_test DISCOVERY_TIMEOUT 60)

# The stage-1 network's tests need libtorch: built with PROLIT_WITH_TORCH (the Release build).
if(PROLIT_WITH_TORCH)
  add_executable(prolit_estimator_net_test test_network.cpp)
  target_link_libraries(prolit_estimator_net_test PRIVATE prolit::estimator_net prolit::generator prolit_test_support GTest::gtest_main)
  target_compile_definitions(prolit_estimator_net_test PRIVATE PROLIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(prolit_estimator_net_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS torch)

  add_executable(prolit_estimator_net_slow_test test_network_overfit.cpp)
  target_link_libraries(prolit_estimator_net_slow_test PRIVATE prolit::estimator_net prolit::generator prolit_test_support GTest::gtest_main)
  target_compile_definitions(prolit_estimator_net_slow_test PRIVATE PROLIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME estimator.network_overfits_four_frames COMMAND prolit_estimator_net_slow_test)
  set_tests_properties(estimator.network_overfits_four_frames PROPERTIES LABELS "slow;torch" TIMEOUT 900)
endif()
