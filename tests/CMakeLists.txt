include(GoogleTest)
add_subdirectory(core)
add_subdirectory(scenes)
add_subdirectory(renderer)
add_subdirectory(generator)
add_test(NAME cli.render_outputs_and_bad_input
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_cli.sh $<TARGET_FILE:prolit> ${PROJECT_SOURCE_DIR})
add_test(NAME cli.dataset_generate_resume_validate
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_dataset.sh $<TARGET_FILE:prolit> ${PROJECT_SOURCE_DIR})
