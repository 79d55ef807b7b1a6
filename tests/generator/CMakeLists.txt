add_executable(prolit_generator_test test_physics.cpp)
target_link_libraries(prolit_generator_test PRIVATE prolit::generator prolit::renderer TinyGLTF::TinyGLTF prolit::scenes GTest::gtest_main)
gtest_discover_tests(prolit_generator_test DISCOVERY_TIMEOUT 60)
