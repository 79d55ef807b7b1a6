add_executable(prolit_generator_test test_physics.cpp test_world.cpp test_export.cpp)
target_link_libraries(prolit_generator_test PRIVATE prolit::generator prolit::renderer TinyGLTF::TinyGLTF prolit::scenes OpenImageIO::OpenImageIO GTest::gtest_main)
target_compile_definitions(prolit_generator_test PRIVATE PROLIT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(prolit_generator_test DISCOVERY_TIMEOUT 60)
