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

# Episodes with checkable contents, through the real recorder (the crash test's victim, the CLI test's input).
add_executable(record_test_episodes record_test_episodes.cpp)
target_include_directories(record_test_episodes PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(record_test_episodes PRIVATE airec_host airec_warnings)

# `airec dataset` from the command line (h5py writes the wrong files it must reject).
add_test(NAME cli_dataset
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/dataset_cli_test.sh $<TARGET_FILE:airec>
                 $<TARGET_FILE:record_test_episodes> ${AIREC_SYSTEM_PYTHON3})
set_tests_properties(cli_dataset PROPERTIES LABELS cli TIMEOUT 120)

# `airec dataset video`: ffprobe counts the MP4's frames and sizes, ffmpeg decodes frames to compare; the
# refusals. Needs ffmpeg/ffprobe (Debian package ffmpeg, scripts/install-deps.sh); fails, never skips, without.
add_test(NAME cli_dataset_video
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/dataset_video_test.sh $<TARGET_FILE:airec>
                 $<TARGET_FILE:record_test_episodes> ${AIREC_SYSTEM_PYTHON3})
set_tests_properties(cli_dataset_video PROPERTIES LABELS cli TIMEOUT 120)

# kill -9 at 20 seeded random moments of a recording: complete episodes intact, the partial reported and
# recovered to exactly its flushed, correct samples.
add_executable(recorder_crash_test recorder_crash_test.cpp)
target_include_directories(recorder_crash_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(recorder_crash_test PRIVATE airec_host airec_warnings)
add_test(NAME recorder_crash COMMAND recorder_crash_test $<TARGET_FILE:record_test_episodes> 20261221)
set_tests_properties(recorder_crash PROPERTIES LABELS unit TIMEOUT 120)

# h5py (Debian's python3-h5py, hence the system interpreter) reads a recorded dataset as ACT's loader does.
add_test(NAME recorder_act_loader
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/act_loader_test.sh $<TARGET_FILE:record_test_episodes>
                 ${AIREC_SYSTEM_PYTHON3})
set_tests_properties(recorder_act_loader PROPERTIES LABELS unit)

# `airec sim teleop --record`: the simulator's datasets (both SHC conditions, cameras) checked and loaded as
# ACT loads them; the same seed gives the same qpos.
add_test(NAME cli_sim_teleop_record
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sim_teleop_record_test.sh $<TARGET_FILE:airec> ${AIREC_SYSTEM_PYTHON3})
set_tests_properties(cli_sim_teleop_record PROPERTIES LABELS "cli;sim" TIMEOUT 300
                     ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/sim/lsan_mesa.supp")
