# Links prolit_build_flags (warnings, -ffp-contract=off, sanitizers) privately into every library
# and executable defined in this source tree, so the flags never become global options. Included
# at the end of the top-level CMakeLists.txt, after every subdirectory has defined its targets.
function(prolit_collect_targets dir out)
  get_property(targets DIRECTORY "${dir}" PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY "${dir}" PROPERTY SUBDIRECTORIES)
  foreach(sub IN LISTS subdirs)
    prolit_collect_targets("${sub}" subTargets)
    list(APPEND targets ${subTargets})
  endforeach()
  set(${out} ${targets} PARENT_SCOPE)
endfunction()

prolit_collect_targets("${PROJECT_SOURCE_DIR}" prolit_all_targets)
foreach(t IN LISTS prolit_all_targets)
  get_target_property(type ${t} TYPE)
  if(type MATCHES "^(STATIC_LIBRARY|SHARED_LIBRARY|MODULE_LIBRARY|OBJECT_LIBRARY|EXECUTABLE)$")
    target_link_libraries(${t} PRIVATE $<BUILD_INTERFACE:prolit_build_flags>)
  endif()
endforeach()
