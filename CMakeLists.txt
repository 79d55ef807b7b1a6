cmake_minimum_required(VERSION 3.25)
project(prolit VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(PROLIT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PROLIT_BUILD_TESTS "Build the GoogleTest suite" ON)
# Invariant checks in hot loops (every ray finite and normalised before Embree sees it): on in
# Debug builds and, by default, in the sanitizer build that CI runs.
# The stage-1 network of the estimator (prolit train / segment / eval-seg, --stage1 MODEL_DIR) needs
# libtorch (Debian: libtorch-dev, CPU). Debian's libtorch is not built with sanitizers, so the
# sanitizer build leaves it out by default; everything else builds without it.
if(PROLIT_SANITIZE)
  set(_prolit_torch_default OFF)
else()
  set(_prolit_torch_default ON)
endif()
option(PROLIT_WITH_TORCH "Build the estimator's stage-1 network with libtorch" ${_prolit_torch_default})
option(PROLIT_DEBUG_CHECKS "Check hot-loop invariants (rays) also in optimised builds" ${PROLIT_SANITIZE})

# Bit-identical results across runs need identical floating-point code: no FMA contraction
# differences between call sites, no fast-math.
# These flags live on an interface target that prolit's own targets link (cmake/build_flags.cmake
# attaches it to every target defined in this tree), never as global options: third-party code
# built in the same project, and projects that link an installed prolit, are not compiled with them.
add_library(prolit_build_flags INTERFACE)
target_compile_options(prolit_build_flags INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter -ffp-contract=off)
if(PROLIT_SANITIZE)
  target_compile_options(prolit_build_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(prolit_build_flags INTERFACE -fsanitize=address,undefined)
endif()
include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(embree 3.13 REQUIRED)
# Debian 12's OpenImageIOConfig.cmake lists /usr/include/opencv4 as an include directory even when
# OpenCV is not installed, which makes CMake reject the imported target. Locate the library
# directly instead (pkg-config would work too).
find_path(OIIO_INCLUDE_DIR OpenImageIO/imageio.h REQUIRED)
find_library(OIIO_LIBRARY OpenImageIO REQUIRED)
find_library(OIIO_UTIL_LIBRARY OpenImageIO_Util REQUIRED)
add_library(prolit_oiio INTERFACE)
target_include_directories(prolit_oiio SYSTEM INTERFACE ${OIIO_INCLUDE_DIR})
target_link_libraries(prolit_oiio INTERFACE ${OIIO_LIBRARY} ${OIIO_UTIL_LIBRARY})
add_library(OpenImageIO::OpenImageIO ALIAS prolit_oiio)
find_package(assimp REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(TBB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
if(PROLIT_WITH_TORCH)
  find_package(Torch REQUIRED)
endif()

configure_file(cmake/version.h.in ${CMAKE_BINARY_DIR}/generated/prolit/version.h)

add_subdirectory(renderer/core)
add_subdirectory(renderer/io)
add_subdirectory(renderer/sensor)
add_subdirectory(scenes)
add_subdirectory(renderer)
add_subdirectory(assets)
add_subdirectory(generator)
add_subdirectory(estimator)
add_subdirectory(tools)

if(PROLIT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

include(cmake/build_flags.cmake)
include(cmake/install.cmake)
