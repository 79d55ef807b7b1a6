# `cmake --install BUILD [--prefix P]`: the prolit executable in P/bin, its data (bundled scenes,
# scenarios, textures, the bundled LIT-S model) in P/share/prolit with the source tree's layout (so
# the scenes' relative paths hold), the libraries in P/lib and their headers in P/include, and a
# CMake package (P/lib/cmake/prolit) so another project can
#   find_package(prolit REQUIRED)
#   target_link_libraries(app PRIVATE prolit::generator prolit::estimator)
# The installed prolit finds its data next to itself (bin/../share/prolit); see tools/data_paths.cpp.
include(CMakePackageConfigHelpers)

set(prolit_libraries prolit_core prolit_io prolit_sensor prolit_scenes prolit_renderer prolit_generator prolit_estimator)
if(PROLIT_WITH_TORCH)
  list(APPEND prolit_libraries prolit_estimator_net)
endif()
foreach(lib IN LISTS prolit_libraries)
  string(REPLACE "prolit_" "" exportName ${lib})
  set_target_properties(${lib} PROPERTIES EXPORT_NAME ${exportName})
endforeach()
# The OpenImageIO shim (Debian's OIIO config is unusable, see the top-level CMakeLists.txt) travels
# with the package, as prolit::oiio.
set_target_properties(prolit_oiio PROPERTIES EXPORT_NAME oiio)

install(TARGETS prolit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS ${prolit_libraries} prolit_oiio EXPORT prolitTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
foreach(dir renderer/core/include renderer/io/include renderer/sensor/include scenes/include renderer/include generator/include estimator/include)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
endforeach()
install(FILES ${CMAKE_BINARY_DIR}/generated/prolit/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/prolit)

set(prolit_data_dir ${CMAKE_INSTALL_DATADIR}/prolit)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenes/demo ${PROJECT_SOURCE_DIR}/scenes/scenarios ${PROJECT_SOURCE_DIR}/scenes/examples
        DESTINATION ${prolit_data_dir}/scenes)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/assets/textures ${PROJECT_SOURCE_DIR}/assets/models DESTINATION ${prolit_data_dir}/assets)

set(prolit_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/prolit)
install(EXPORT prolitTargets NAMESPACE prolit:: DESTINATION ${prolit_cmake_dir})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/prolitConfig.cmake.in ${CMAKE_BINARY_DIR}/prolitConfig.cmake
                              INSTALL_DESTINATION ${prolit_cmake_dir} PATH_VARS prolit_data_dir)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/prolitConfigVersion.cmake VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/prolitConfig.cmake ${CMAKE_BINARY_DIR}/prolitConfigVersion.cmake DESTINATION ${prolit_cmake_dir})
