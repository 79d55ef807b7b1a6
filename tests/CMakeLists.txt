include(GoogleTest)
# Helpers shared by the test executables (tests/support/prolit/testing/: header-only).
add_library(prolit_test_support INTERFACE)
target_include_directories(prolit_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
add_subdirectory(core)
add_subdirectory(scenes)
add_subdirectory(renderer)
add_subdirectory(sensor)
add_subdirectory(generator)
add_subdirectory(estimator)
add_test(NAME cli.render_outputs_and_bad_input
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_cli.sh $<TARGET_FILE:prolit> ${PROJECT_SOURCE_DIR})
add_test(NAME cli.dataset_generate_resume_validate
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_dataset.sh $<TARGET_FILE:prolit> ${PROJECT_SOURCE_DIR})
# Starts munged/slurmctld/slurmd on localhost (needs root and Debian's slurm-wlm + munge, which
# tools/setup.sh installs); label "cluster" so the sanitizer pass can skip the second run.
add_test(NAME cli.slurm_array_equals_one_process
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_slurm.sh $<TARGET_FILE:prolit> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.slurm_array_equals_one_process PROPERTIES LABELS cluster TIMEOUT 600)
add_test(NAME cli.hostile_input_is_refused_and_nothing_outside_is_touched
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_abuse.sh $<TARGET_FILE:prolit> ${PROJECT_SOURCE_DIR})
add_test(NAME cli.estimate_and_eval_baseline_check
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_eval.sh $<TARGET_FILE:prolit> ${PROJECT_SOURCE_DIR})
if(PROLIT_WITH_TORCH)
  add_test(NAME cli.train_segment_eval_seg
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_network.sh $<TARGET_FILE:prolit> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.train_segment_eval_seg PROPERTIES LABELS torch)
endif()
add_test(NAME cli.comparison_scripts_refuse_a_hostile_out
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_comparison_out_dir.sh ${PROJECT_SOURCE_DIR})
# Byte-identical outputs against tests/golden/outputs.sha256 (renders, a dataset, all five exports).
add_test(NAME cli.outputs_match_golden_bytes
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_golden.sh $<TARGET_FILE:prolit> ${PROJECT_SOURCE_DIR})
# cmake --install + find_package(prolit) from a separate project. Label "install": the sanitizer
# pass skips it (a consumer of sanitized static libraries would need the sanitizer runtime flags).
add_test(NAME cli.install_and_find_package_consumer
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_install.sh $<TARGET_FILE:prolit> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.install_and_find_package_consumer PROPERTIES LABELS install TIMEOUT 900)
# The README's `setup.sh demo` then `setup.sh test` on one folder: the test command reconfigures
# the demo's test-less cache (configure only, into scratch folders). Label "install" with the
# other packaging test: the sanitizer pass has nothing to add to it.
add_test(NAME cli.setup_test_after_demo_configures_the_suite
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_setup.sh $<TARGET_FILE:prolit> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.setup_test_after_demo_configures_the_suite PROPERTIES LABELS install TIMEOUT 600)
