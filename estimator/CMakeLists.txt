# prolit::estimator - the LIT pose estimator's stage 2 (detection from segmentation and centres,
# depth likelihood volume, particle-filter poses) and its metrics (ADD-S, VOCap AUC, segmentation
# confusion metrics). It reads frames through prolit::io and takes its object models from
# prolit::scenes (the same meshes `prolit assets` writes); it never links the renderer or the
# generator, so it runs the same on a rendered dataset and on a capture in the same layout.
# The stage-1 network (libtorch) is not here yet: stage 1 is the oracle (ground-truth labels).
find_package(nanoflann REQUIRED)
add_library(prolit_estimator
  src/object_model.cpp
  src/metrics.cpp
  src/silhouette.cpp
  src/depth_likelihood.cpp
  src/pose_filter.cpp
  src/pipeline.cpp)
add_library(prolit::estimator ALIAS prolit_estimator)
target_include_directories(prolit_estimator PUBLIC include)
target_link_libraries(prolit_estimator PUBLIC prolit::core prolit::io prolit::scenes TBB::tbb nlohmann_json::nlohmann_json
  PRIVATE nanoflann::nanoflann)
