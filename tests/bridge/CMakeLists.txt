# The bridge's files read by independent tools (label cli): candump logs through python-can and log2asc.
# Debian's python3-can installs into the system interpreter only; a python3 earlier on PATH (pyenv, venv) would
# not see it, hence the explicit default.
set(AIREC_SYSTEM_PYTHON3 /usr/bin/python3 CACHE FILEPATH "Python 3 that has python-can (Debian python3-can)")
add_executable(write_candump_sample write_candump_sample.cpp)
target_link_libraries(write_candump_sample PRIVATE airec_host airec_warnings)
add_test(NAME cli_candump_interop
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/candump_interop_test.sh $<TARGET_FILE:write_candump_sample>
                 ${AIREC_SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(cli_candump_interop PROPERTIES LABELS cli)

# The no-allocation proof of the real-time I/O calls (replaces the allocator: not with the sanitizers).
if(NOT AIREC_SANITIZE)
  add_executable(bridge_io_alloc_test bridge_io_alloc_test.cpp)
  target_link_libraries(bridge_io_alloc_test PRIVATE airec_host airec_sim_hal airec_warnings util)
  target_include_directories(bridge_io_alloc_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  add_test(NAME bridge_io_allocates_nothing COMMAND bridge_io_alloc_test)
  set_tests_properties(bridge_io_allocates_nothing PROPERTIES LABELS alloc)
endif()

# `airec bridge` from the command line: usage errors, no CAN, and a session recorded through the real loop
# (simulated leaders and follower) replayed identically; python-can reads the replay's log.
add_executable(record_bridge_session record_bridge_session.cpp)
target_link_libraries(record_bridge_session PRIVATE airec_host airec_sim_hal airec_warnings)
target_include_directories(record_bridge_session PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
add_test(NAME cli_bridge
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bridge_replay_cli_test.sh $<TARGET_FILE:airec>
                 $<TARGET_FILE:record_bridge_session> ${AIREC_SYSTEM_PYTHON3} ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_bridge PROPERTIES LABELS cli TIMEOUT 120)

# `airec bridge` live, the real binary, with its leader bus on an slcan adapter faked on a pty: --engage sessions
# replayed without --engage, --log never overwriting, the exit report after q / SIGINT / SIGTERM.
add_executable(fake_slcan_leaders fake_slcan_leaders.cpp)
target_link_libraries(fake_slcan_leaders PRIVATE airec_host airec_warnings util)
add_test(NAME cli_bridge_session
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bridge_session_cli_test.sh $<TARGET_FILE:airec>
                 $<TARGET_FILE:fake_slcan_leaders> ${AIREC_SYSTEM_PYTHON3} ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_bridge_session PROPERTIES LABELS cli TIMEOUT 180)

# The leader's firmware (LeaderApp, DxlJointBus, HostLink on sim_hal's servos and MuJoCo arm) joined to the
# bridge's pipeline built from config/bridge.toml, over an in-memory CAN bus (label hil).
add_executable(airec_leader_to_pipeline_test leader_to_pipeline_test.cpp)
target_include_directories(airec_leader_to_pipeline_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(airec_leader_to_pipeline_test PRIVATE airec_sim_hal airec_host airec_leader_app
                                                            GTest::gtest_main airec_warnings)
target_compile_definitions(airec_leader_to_pipeline_test PRIVATE AIREC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(airec_leader_to_pipeline_test PROPERTIES LABELS hil DISCOVERY_TIMEOUT 60)

# The whole chain in one process: the leader's firmware on sim_hal, the leader bus, the bridge's pipeline,
# the follower bus and the simulated follower, both buses with their CAN FD wire time (label hil).
add_executable(airec_whole_chain_test whole_chain_test.cpp ${PROJECT_SOURCE_DIR}/firmware/app/bench_markers.cpp)
target_include_directories(airec_whole_chain_test PRIVATE ${PROJECT_SOURCE_DIR}/firmware
                                                          ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(airec_whole_chain_test PRIVATE airec_sim_hal airec_host GTest::gtest_main airec_warnings)
target_compile_definitions(airec_whole_chain_test PRIVATE AIREC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(airec_whole_chain_test PROPERTIES LABELS hil DISCOVERY_TIMEOUT 60)

# `airec bridge --record`: episodes recorded live through the real loop (fake slcan leaders, simulated follower),
# started, re-recorded, discarded and saved from the keys; the files checked by `airec dataset check` and h5py.
add_test(NAME cli_bridge_record
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bridge_record_cli_test.sh $<TARGET_FILE:airec>
                 $<TARGET_FILE:fake_slcan_leaders> ${AIREC_SYSTEM_PYTHON3} ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_bridge_record PROPERTIES LABELS cli TIMEOUT 180)
