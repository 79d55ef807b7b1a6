# prolit::estimator - the LIT pose estimator's stage 2 (detection from segmentation and centres,
# depth likelihood volume, particle-filter poses) and its metrics (ADD-S, VOCap AUC, segmentation
# confusion metrics). It reads frames through prolit::io and takes its object models from
# prolit::scenes (the same meshes `prolit assets` writes); it never links the renderer or the
# generator, so it runs the same on a rendered dataset and on a capture in the same layout.
# The stage-1 network (libtorch) is the separate library prolit::estimator_net below, built when
# PROLIT_WITH_TORCH is on; without it stage 1 is the oracle (ground-truth labels) only.
find_package(nanoflann REQUIRED)
add_library(prolit_estimator
  src/object_model.cpp
  src/metrics.cpp
  src/silhouette.cpp
  src/depth_likelihood.cpp
  src/pose_filter.cpp
  src/pipeline.cpp
  src/votes.cpp
  src/detection.cpp
  src/detection_ap.cpp
  src/plot.cpp
  src/overlay.cpp
  src/eval_report.cpp
  src/pmcl.cpp
  src/vsd.cpp
  src/bootstrap.cpp)
add_library(prolit::estimator ALIAS prolit_estimator)
target_include_directories(prolit_estimator PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(prolit_estimator PUBLIC prolit::core prolit::io prolit::scenes TBB::tbb nlohmann_json::nlohmann_json
  PRIVATE nanoflann::nanoflann fmt::fmt)

# prolit::estimator_net - the LIT stage-1 network (libtorch): LIT / LIT-S with the lf, af and 2d
# front ends, training data and light-field-consistent augmentation, training with checkpoints,
# the model folder, inference and the segmentation scores.
if(PROLIT_WITH_TORCH)
  add_library(prolit_estimator_net
    src/net/lit_network.cpp
    src/net/training_data.cpp
    src/net/model.cpp
    src/net/seg_eval.cpp
    src/net/train.cpp
    src/net/training_plot.cpp
    src/net/mask_classifier.cpp
    src/net/network_stage1.cpp)
  add_library(prolit::estimator_net ALIAS prolit_estimator_net)
  target_include_directories(prolit_estimator_net PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(prolit_estimator_net PUBLIC prolit::estimator prolit::io prolit::sensor ${TORCH_LIBRARIES} TBB::tbb fmt::fmt)
  target_compile_definitions(prolit_estimator_net PUBLIC PROLIT_WITH_TORCH=1)
endif()
