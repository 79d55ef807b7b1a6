# Importer tests (glTF, assimp, mesh validation, textures). Malformed-input cases read the Debian
# assimp-testmodels files under /usr/share/assimp/models and skip when they are not installed.
include(GoogleTest)
add_executable(prolit_scenes_import_test test_import.cpp)
# TinyGLTF comes first on purpose: Debian's libdraco (pulled in by assimp) exports an incompatible
# copy of the tinygltf symbols, and whichever library the executable lists first wins at run time.
target_link_libraries(prolit_scenes_import_test PRIVATE TinyGLTF::TinyGLTF prolit::scenes prolit_test_support GTest::gtest_main)
gtest_discover_tests(prolit_scenes_import_test DISCOVERY_TIMEOUT 60)
add_executable(prolit_scene_json_test test_scene_json.cpp)
target_link_libraries(prolit_scene_json_test PRIVATE TinyGLTF::TinyGLTF prolit::scenes prolit_test_support GTest::gtest_main)
target_compile_definitions(prolit_scene_json_test PRIVATE PROLIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(prolit_scene_json_test DISCOVERY_TIMEOUT 60)
add_executable(prolit_glassware_test test_glassware.cpp)
target_link_libraries(prolit_glassware_test PRIVATE TinyGLTF::TinyGLTF prolit::scenes prolit_test_support GTest::gtest_main)
gtest_discover_tests(prolit_glassware_test DISCOVERY_TIMEOUT 60)
add_executable(prolit_mesh_measure_test test_mesh_measure.cpp)
target_link_libraries(prolit_mesh_measure_test PRIVATE prolit::scenes prolit_test_support GTest::gtest_main)
gtest_discover_tests(prolit_mesh_measure_test DISCOVERY_TIMEOUT 60)
