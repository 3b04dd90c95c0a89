# Firmware proofs (label firmware), run from the host build. They cross-build the firmware-m4 preset into
# build/firmware-m4 and check the linked image: no heap, no exceptions or RTTI, flash/RAM and worst-case stack
# within budget, the self-checking image passing under qemu-system-arm -M mps2-an386, and the instructions of
# one control tick. Needs gcc-arm-none-eabi, libnewlib-arm-none-eabi, libstdc++-arm-none-eabi-newlib and
# qemu-system-arm (scripts/install-deps.sh). See docs/firmware.md.
#
# The firmware does not depend on the host's build type, so the proofs run once: not again in the sanitized
# build (make test runs both).
if(AIREC_SANITIZE)
  return()
endif()

find_package(GTest REQUIRED)
include(GoogleTest)

set(airec_fw_script ${CMAKE_CURRENT_SOURCE_DIR}/build_and_run.sh)

# Host tools of the proofs.
add_executable(airec_fw_stack_report tools/stack_report.cpp)
target_link_libraries(airec_fw_stack_report PRIVATE airec_warnings)

# The hand-copied arm table of the image against the URDF.
add_executable(airec_fw_arm_table_test arm_table_test.cpp)
target_link_libraries(airec_fw_arm_table_test PRIVATE airec_core airec_host airec_leader_test_tables GTest::gtest_main
                                                      airec_warnings)
target_compile_definitions(airec_fw_arm_table_test PRIVATE AIREC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
gtest_discover_tests(airec_fw_arm_table_test TEST_PREFIX firmware_ PROPERTIES LABELS firmware DISCOVERY_TIMEOUT 60)

# The boot decision (firmware/app/boot.hpp) with the real LeaderApp, and the committed calibration blob against
# its generator and the table it replaced.
# And a gravity calibration's blob, as `airec calib neutral` and `calib blob --calib` write it (the binary runs).
add_executable(airec_fw_boot_test boot_test.cpp calibration_blob_image_test.cpp systick_time_test.cpp
                                  gravity_calibration_boot_test.cpp)
target_include_directories(airec_fw_boot_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(airec_fw_boot_test PRIVATE airec_core airec_host airec_leader_test_tables GTest::gtest_main
                                                 airec_warnings)
target_compile_definitions(airec_fw_boot_test PRIVATE AIREC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
                                                      AIREC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                      AIREC_BINARY="$<TARGET_FILE:airec>")
add_dependencies(airec_fw_boot_test airec)
gtest_discover_tests(airec_fw_boot_test TEST_PREFIX firmware_ PROPERTIES LABELS firmware DISCOVERY_TIMEOUT 60)

# A dead servo bus (the no-servos state), the boot report on the link, torque off in the safe state: LeaderApp,
# HostLink and the torque-off helper on the host, the last against sim_hal's simulated servos.
add_executable(airec_fw_dead_bus_test dead_bus_test.cpp)
target_link_libraries(airec_fw_dead_bus_test PRIVATE airec_core airec_sim_hal airec_leader_test_tables
                                                     GTest::gtest_main airec_warnings)
gtest_discover_tests(airec_fw_dead_bus_test TEST_PREFIX firmware_ PROPERTIES LABELS firmware DISCOVERY_TIMEOUT 60)

# The cross build first (a fixture), then the checks of its image. They share build/firmware-m4, so they do
# not run concurrently with each other.
add_test(NAME firmware_build COMMAND bash ${airec_fw_script} build)
set_tests_properties(firmware_build PROPERTIES FIXTURES_SETUP airec_firmware_image TIMEOUT 900)

add_test(NAME firmware_heap_guard COMMAND bash ${airec_fw_script} heap-guard)
add_test(NAME firmware_no_heap_no_exceptions COMMAND bash ${airec_fw_script} symbols)
add_test(NAME firmware_size COMMAND bash ${airec_fw_script} size)
add_test(NAME firmware_stack COMMAND bash ${airec_fw_script} stack $<TARGET_FILE:airec_fw_stack_report>)
add_test(NAME firmware_qemu_selftest COMMAND bash ${airec_fw_script} run)
add_test(NAME firmware_failure_paths COMMAND bash ${airec_fw_script} failure-paths)
add_test(NAME firmware_instructions_per_tick COMMAND bash ${airec_fw_script} bench)
set_tests_properties(firmware_heap_guard firmware_no_heap_no_exceptions firmware_size firmware_stack
                     firmware_qemu_selftest firmware_failure_paths firmware_instructions_per_tick
                     PROPERTIES FIXTURES_REQUIRED airec_firmware_image TIMEOUT 300)

set_tests_properties(firmware_build firmware_heap_guard firmware_no_heap_no_exceptions firmware_size firmware_stack
                     firmware_qemu_selftest firmware_failure_paths firmware_instructions_per_tick
                     PROPERTIES LABELS firmware RESOURCE_LOCK airec_firmware_build_dir)

# The closed loop in QEMU: the closed-loop image drives its own UART0 and Dynamixel code against the simulated
# servos and MuJoCo arm of sim_servo_peer, over QEMU's chardev socket (docs/firmware.md, "Closed loop in QEMU").
add_executable(airec_fw_sim_servo_peer tools/sim_servo_peer.cpp)
target_link_libraries(airec_fw_sim_servo_peer PRIVATE airec_sim_hal airec_leader_test_tables airec_warnings)
add_test(NAME firmware_qemu_closed_loop
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/closed_loop.sh $<TARGET_FILE:airec_fw_sim_servo_peer>
                 $<TARGET_FILE:airec_fw_stack_report>)
set_tests_properties(firmware_qemu_closed_loop PROPERTIES FIXTURES_REQUIRED airec_firmware_image TIMEOUT 180
                     LABELS firmware RESOURCE_LOCK airec_firmware_build_dir)

# The STM32G474 board port: built, heap-guarded, symbol-scanned, sized and stack-checked on its ELF (it cannot
# run here: no emulator models the G474). Builds only its own target, so it needs no fixture.
add_test(NAME firmware_stm32g474
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_stm32g474.sh $<TARGET_FILE:airec_fw_stack_report>)
set_tests_properties(firmware_stm32g474 PROPERTIES TIMEOUT 900 LABELS firmware
                     RESOURCE_LOCK airec_firmware_build_dir)
