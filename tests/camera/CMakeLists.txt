# The camera capture module (host/src/camera) beyond its unit tests (tests/unit/camera) and its VM test
# (tests/vm, vm_camera): the no-allocation proof of the per-frame and per-sample paths.
# Replaces the allocator: not with the sanitizers.
if(NOT AIREC_SANITIZE)
  add_executable(camera_alloc_test camera_alloc_test.cpp)
  target_include_directories(camera_alloc_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_link_libraries(camera_alloc_test PRIVATE airec_host airec_warnings)
  add_test(NAME camera_allocates_nothing COMMAND camera_alloc_test)
  set_tests_properties(camera_allocates_nothing PROPERTIES LABELS alloc)
endif()
