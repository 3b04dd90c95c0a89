# The HAL contract suites (label unit): one typed suite per HAL concept (servo_bus_contract.hpp, ...), each
# instantiated on every backend that runs on the host; one source file per backend.
set(airec_hal_contract_sources
    serial_port_contract_test.cpp
    sim_servo_bus_contract_test.cpp
)
add_executable(airec_hal_contract_tests ${airec_hal_contract_sources})
target_include_directories(airec_hal_contract_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ../support)
target_link_libraries(airec_hal_contract_tests PRIVATE airec_sim_hal airec_host GTest::gtest_main util
                                                       airec_warnings)
gtest_discover_tests(airec_hal_contract_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
