# VM tests (label vm): the SocketCAN backend against real SocketCAN, in a QEMU x86_64 VM booting Debian's
# kernel (this machine's kernel has no CAN). See docs/vm-tests.md. Built and run in the release build only:
# each boot costs seconds of emulation, and what they test is the kernel interface, not memory safety.
if(AIREC_SANITIZE)
  return()
endif()

add_executable(airec_socketcan_vm_test socketcan_vm_test.cpp)
target_link_libraries(airec_socketcan_vm_test PRIVATE airec_host GTest::gtest_main airec_warnings)

add_executable(can_relay_probe tools/can_relay_probe.cpp)
target_link_libraries(can_relay_probe PRIVATE airec_host airec_warnings)

add_executable(bridge_probe tools/bridge_probe.cpp)
target_link_libraries(bridge_probe PRIVATE airec_host airec_warnings)

add_executable(vm_exit tools/vm_exit.cpp)
target_link_libraries(vm_exit PRIVATE airec_warnings)

set(vm_kernel_dir ${CMAKE_BINARY_DIR}/vm-kernel)
set(vm_run bash ${CMAKE_CURRENT_SOURCE_DIR}/run_in_vm.sh --kernel-dir ${vm_kernel_dir} --binary $<TARGET_FILE:vm_exit>)

# Downloads the kernel package once (about 70 MB, ~10 s); quick when cached.
add_test(NAME vm_fetch_kernel COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fetch_kernel.sh ${vm_kernel_dir})
set_tests_properties(vm_fetch_kernel PROPERTIES LABELS vm FIXTURES_SETUP vm_kernel TIMEOUT 300)

# One boot: SocketCanChannel against can-utils, the CanPort contract suite (tests/hal_contract) on vcan0, then
# the kernel gateway (cangw) as the reference relay.
add_test(NAME vm_socketcan
         COMMAND ${vm_run} --work-dir ${CMAKE_CURRENT_BINARY_DIR}/socketcan
                 --script ${CMAKE_CURRENT_SOURCE_DIR}/scripts/socketcan.sh
                 --binary $<TARGET_FILE:airec_socketcan_vm_test>
                 --binary $<TARGET_FILE:airec_hal_contract_vm_tests> --timeout 150)
# One boot: latency and loss through relays, measured by can_relay_probe (add a relay in scripts/relay_probe.sh).
add_test(NAME vm_relay_probe
         COMMAND ${vm_run} --work-dir ${CMAKE_CURRENT_BINARY_DIR}/relay_probe
                 --script ${CMAKE_CURRENT_SOURCE_DIR}/scripts/relay_probe.sh
                 --binary $<TARGET_FILE:can_relay_probe> --timeout 150)
# One boot: `airec bridge` on vcan0 -> vcan1 played and checked by bridge_probe and can-utils
# (docs/vm-tests.md, "The bridge").
set(vm_bridge_args --binary $<TARGET_FILE:airec> --binary $<TARGET_FILE:bridge_probe>
                   --file ${CMAKE_CURRENT_SOURCE_DIR}/bridge_vm.toml)
add_test(NAME vm_bridge
         COMMAND ${vm_run} --work-dir ${CMAKE_CURRENT_BINARY_DIR}/bridge
                 --script ${CMAKE_CURRENT_SOURCE_DIR}/scripts/bridge.sh ${vm_bridge_args} --timeout 150)
# One boot: the bridge against cangw on the same traffic, and the full CAN FD bus rate (tests/vm/bench_bridge.sh
# runs it for `make bench`).
add_test(NAME vm_bridge_bench
         COMMAND ${vm_run} --work-dir ${CMAKE_CURRENT_BINARY_DIR}/bridge_bench
                 --script ${CMAKE_CURRENT_SOURCE_DIR}/scripts/bridge_bench.sh ${vm_bridge_args} --timeout 150)
# The boots run alone (RUN_SERIAL: no other test of a parallel ctest beside them). Each is one emulated CPU on a
# small machine; the bridge's timing checks (the staleness watchdog, the report) and the probe's figures need
# it: beside a parallel ctest the emulated leaders fell tens of ms behind and tripped the watchdog.
set_tests_properties(vm_socketcan vm_relay_probe vm_bridge vm_bridge_bench PROPERTIES LABELS vm FIXTURES_REQUIRED vm_kernel
                                                            RUN_SERIAL TRUE TIMEOUT 180)

# The camera capture module (host/src/camera) on vivid, the kernel's virtual camera (docs/vm-tests.md,
# "Cameras"): `airec camera list|grab`, then camera_probe's two cameras and one unplugged. One boot.
add_executable(camera_probe tools/camera_probe.cpp)
target_link_libraries(camera_probe PRIVATE airec_host airec_warnings)
add_test(NAME vm_camera
         COMMAND ${vm_run} --work-dir ${CMAKE_CURRENT_BINARY_DIR}/camera
                 --script ${CMAKE_CURRENT_SOURCE_DIR}/scripts/camera.sh
                 --binary $<TARGET_FILE:airec> --binary $<TARGET_FILE:camera_probe>
                 --vivid "n_devs=2 node_types=0x1,0x1" --timeout 150)
set_tests_properties(vm_camera PROPERTIES LABELS vm FIXTURES_REQUIRED vm_kernel RUN_SERIAL TRUE TIMEOUT 180)
# One boot: `airec bridge --record` on vcan0 -> vcan1 (bridge_probe plays leaders and follower) with vivid's
# two cameras as head and left_wrist; the head unplugged mid-episode: the episode is saved whole and marked.
add_test(NAME vm_bridge_record
         COMMAND ${vm_run} --work-dir ${CMAKE_CURRENT_BINARY_DIR}/bridge_record
                 --script ${CMAKE_CURRENT_SOURCE_DIR}/scripts/bridge_record.sh ${vm_bridge_args}
                 --binary $<TARGET_FILE:camera_probe> --vivid "n_devs=2 node_types=0x1,0x1" --timeout 150)
set_tests_properties(vm_bridge_record PROPERTIES LABELS vm FIXTURES_REQUIRED vm_kernel RUN_SERIAL TRUE TIMEOUT 180)
