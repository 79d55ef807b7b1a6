# prolit::core - math, rig geometry, randomness, errors. Depends only on Eigen and fmt so the
# estimator can use the rig without linking the renderer.
add_library(prolit_core src/rig.cpp src/color.cpp src/sha256.cpp)
add_library(prolit::core ALIAS prolit_core)
target_include_directories(prolit_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>
                                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(prolit_core PUBLIC Eigen3::Eigen fmt::fmt)
