# One contract suite per HAL concept, run on every backend (docs/hal-contract.md is the list). CanPort: the
# in-memory bus (with and without wire time), slcan and the UART carrier on pseudo-terminals (label unit);
# SocketCAN inside the test VM (tests/vm, label vm).
add_executable(airec_hal_contract_tests can_port_contract_test.cpp)
target_include_directories(airec_hal_contract_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(airec_hal_contract_tests PRIVATE airec_host airec_sim_hal GTest::gtest_main airec_warnings util)
gtest_discover_tests(airec_hal_contract_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# SocketCAN's run of the same suite: built here, run inside the VM by tests/vm/scripts/socketcan.sh (the
# vm_socketcan boot, label vm): this machine's kernel has no CAN.
add_executable(airec_hal_contract_vm_tests can_port_contract_socketcan_test.cpp)
target_include_directories(airec_hal_contract_vm_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(airec_hal_contract_vm_tests PRIVATE airec_host GTest::gtest_main airec_warnings)
