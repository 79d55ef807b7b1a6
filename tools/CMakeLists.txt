add_executable(prolit prolit.cpp render_command.cpp bench_command.cpp assets_command.cpp dataset_commands.cpp estimator_commands.cpp)
target_link_libraries(prolit PRIVATE prolit::estimator prolit::generator prolit::renderer prolit::scenes CLI11::CLI11 TBB::tbb OpenImageIO::OpenImageIO)
target_compile_definitions(prolit PRIVATE PROLIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
