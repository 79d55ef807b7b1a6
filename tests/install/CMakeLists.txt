# A project outside prolit's tree that uses an installed prolit (tests/tools/test_install.sh
# configures it against `cmake --install` output): find_package(prolit) and link its libraries.
cmake_minimum_required(VERSION 3.20)
project(prolit_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(prolit 0.1 REQUIRED)
add_executable(prolit_consumer consumer.cpp)
target_link_libraries(prolit_consumer PRIVATE prolit::generator prolit::estimator)
target_compile_definitions(prolit_consumer PRIVATE PROLIT_DATA_DIR="${PROLIT_DATA_DIR}")
