# The HAL contract suites (label unit): one typed suite per HAL concept (servo_bus_contract.hpp,
# can_port_contract.hpp), each instantiated on every backend that runs on the host; one source file per backend.
# ServoBus: SimServoBus (virtual time) and SerialPort on a pseudo-terminal. CanPort: the in-memory bus (with and
# without wire time), slcan and the UART carrier on pseudo-terminals; SocketCAN inside the test VM (below).
set(airec_hal_contract_sources
    can_port_contract_test.cpp
    serial_port_contract_test.cpp
    sim_servo_bus_contract_test.cpp
)
add_executable(airec_hal_contract_tests ${airec_hal_contract_sources})
target_include_directories(airec_hal_contract_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ../support)
target_link_libraries(airec_hal_contract_tests PRIVATE airec_sim_hal airec_host GTest::gtest_main util
                                                       airec_warnings)
gtest_discover_tests(airec_hal_contract_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# SocketCAN's run of the CanPort suite: built here, run inside the VM by tests/vm/scripts/socketcan.sh (the
# vm_socketcan boot, label vm): this machine's kernel has no CAN.
add_executable(airec_hal_contract_vm_tests can_port_contract_socketcan_test.cpp)
target_include_directories(airec_hal_contract_vm_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ../support)
target_link_libraries(airec_hal_contract_vm_tests PRIVATE airec_host GTest::gtest_main airec_warnings)
