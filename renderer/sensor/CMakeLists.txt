# prolit::sensor - the camera's image formation after the light arrives (lens, noise, white balance,
# tone curve, quantisation, JPEG): applied by the generator to rendered light fields and by the
# estimator's training to the light fields it reads. Depends on core and io (the JPEG codec) only,
# so the estimator uses it without linking the renderer.
add_library(prolit_sensor src/camera_sensor.cpp)
add_library(prolit::sensor ALIAS prolit_sensor)
target_include_directories(prolit_sensor PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(prolit_sensor PUBLIC prolit::core nlohmann_json::nlohmann_json PRIVATE prolit::io TBB::tbb)
