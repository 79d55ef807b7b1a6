# prolit::scenes - the plain-data scene description and its readers (JSON, glTF, assimp, images).
add_library(prolit_scenes
  src/scene_desc.cpp
  src/scene_json.cpp
  src/json_read.cpp
  src/environments.cpp
  src/procedural_texture.cpp
  src/shapes.cpp
  src/glassware.cpp
  src/mesh_export.cpp
  src/import_gltf.cpp
  src/import_assimp.cpp
  src/mesh_validate.cpp
  src/mesh_file_check.cpp
  src/texture_io.cpp
  src/silhouette_raster.cpp
  src/mesh_measure.cpp)
add_library(prolit::scenes ALIAS prolit_scenes)
target_include_directories(prolit_scenes PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(prolit_scenes PUBLIC prolit::core prolit::io nlohmann_json::nlohmann_json
  # TinyGLTF before assimp: Debian's libdraco (pulled in by assimp) exports an incompatible copy of
  # the tinygltf symbols, and the first library on the link line wins at run time.
  PRIVATE TinyGLTF::TinyGLTF assimp::assimp)
