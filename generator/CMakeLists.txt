# prolit::generator - ProLIT samples: scenario files, randomisation, rigid-body physics for falling
# objects (Bullet, double precision), flying motion and the tracking rig.
find_path(BULLET_INCLUDE_DIR btBulletDynamicsCommon.h PATH_SUFFIXES bullet REQUIRED)
foreach(lib BulletDynamics BulletCollision LinearMath)
  find_library(BULLET_${lib}_LIBRARY ${lib}-float64 REQUIRED)
  list(APPEND PROLIT_BULLET_LIBRARIES ${BULLET_${lib}_LIBRARY})
endforeach()
add_library(prolit_generator src/physics.cpp src/scenario.cpp src/frame_sampler.cpp src/frame_pipeline.cpp
            src/sampling/bodies.cpp src/sampling/liquid.cpp src/sampling/motion.cpp src/sampling/lights.cpp src/sampling/rig_placement.cpp src/sampling/appearance.cpp src/sampling/textures.cpp src/contact_sheet.cpp src/preview.cpp src/dataset/generate.cpp src/dataset/manifest.cpp src/dataset/validate.cpp
            src/export/export.cpp src/export/bop.cpp src/export/coco.cpp src/export/ndds.cpp src/export/hci.cpp src/export/webdataset.cpp)
add_library(prolit::generator ALIAS prolit_generator)
target_include_directories(prolit_generator PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(prolit_generator SYSTEM PRIVATE ${BULLET_INCLUDE_DIR})
# The float64 build of Debian's Bullet: millimetre contacts on decimetre objects need doubles.
set_source_files_properties(src/physics.cpp PROPERTIES COMPILE_DEFINITIONS BT_USE_DOUBLE_PRECISION)
target_link_libraries(prolit_generator PUBLIC prolit::core prolit::io prolit::sensor prolit::scenes prolit::renderer PRIVATE ${PROLIT_BULLET_LIBRARIES})
