# The demonstration recorder (host/src/recording) beyond its unit tests (tests/unit/recording): the
# producer's no-allocation proof, the kill -9 crash test, h5py reading a dataset as ACT's loader does, and
# `airec dataset` from the command line.
set(AIREC_SYSTEM_PYTHON3 /usr/bin/python3 CACHE FILEPATH "Python 3 that has Debian's python3-h5py")

# Replaces the allocator: not with the sanitizers.
if(NOT AIREC_SANITIZE)
  add_executable(recorder_alloc_test recorder_alloc_test.cpp)
  target_include_directories(recorder_alloc_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_link_libraries(recorder_alloc_test PRIVATE airec_host airec_warnings)
  add_test(NAME recorder_allocates_nothing COMMAND recorder_alloc_test)
  set_tests_properties(recorder_allocates_nothing PROPERTIES LABELS alloc)
endif()
