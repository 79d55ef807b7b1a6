# prolit::renderer - Embree scene compilation, integrators, light-field rendering, labels, frame output.
add_library(prolit_renderer
  src/compiled_scene.cpp
  src/environment.cpp
  src/integrators.cpp
  src/irradiance_cache.cpp
  src/mip_texture.cpp
  src/render.cpp
  src/view_sharing.cpp
  src/labels.cpp
  src/frame_writer.cpp)
add_library(prolit::renderer ALIAS prolit_renderer)
target_include_directories(prolit_renderer PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}> PRIVATE src)
target_link_libraries(prolit_renderer PUBLIC prolit::core prolit::io prolit::scenes embree TBB::tbb nlohmann_json::nlohmann_json)
if(PROLIT_DEBUG_CHECKS)
  target_compile_definitions(prolit_renderer PRIVATE PROLIT_DEBUG_CHECKS)
endif()
