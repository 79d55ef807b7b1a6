add_executable(prolit prolit.cpp render_command.cpp bench_command.cpp assets_command.cpp dataset_commands.cpp estimator_commands.cpp network_commands.cpp data_paths.cpp strict_numbers.cpp)
target_link_libraries(prolit PRIVATE prolit::estimator prolit::generator prolit::renderer prolit::scenes CLI11::CLI11 TBB::tbb)
# Only the build-tree fallback of dataPath (tools/data_paths.cpp): an installed prolit finds its
# data in PREFIX/share/prolit.
target_compile_definitions(prolit PRIVATE PROLIT_BUILD_TREE_DATA_DIR="${PROJECT_SOURCE_DIR}")
if(PROLIT_WITH_TORCH)
  target_link_libraries(prolit PRIVATE prolit::estimator_net)
endif()
