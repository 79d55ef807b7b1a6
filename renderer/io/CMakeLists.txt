# prolit::io - the one layer that touches files: regular-file checks, whole-file reads, atomic file
# writes, output folders that are replaced atomically and never outside what the user named, image
# read/write (OpenImageIO) and the typed reader of a frame's frame.json and label images. Depends
# only on core, so the estimator reads datasets without linking the renderer or the generator.
add_library(prolit_io src/files.cpp src/output_folder.cpp src/image_io.cpp src/frame_record.cpp src/capture_record.cpp)
add_library(prolit::io ALIAS prolit_io)
target_include_directories(prolit_io PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(prolit_io PUBLIC prolit::core nlohmann_json::nlohmann_json PRIVATE OpenImageIO::OpenImageIO)
