cmake_minimum_required(VERSION 3.25)
project(airec VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(AIREC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AIREC_BUILD_TESTS "Build the test suites" ON)
option(AIREC_BUILD_BENCH "Build the benchmarks" ON)
option(AIREC_LIBFUZZER "Build only the fuzz targets, for libFuzzer (clang)" OFF)

include(cmake/AirecOptions.cmake)

if(CMAKE_CROSSCOMPILING)
  # The cross toolchain searches only its sysroot (find-root mode ONLY), where Debian's header-only Eigen is not:
  # name the host's headers directly. Nothing of Eigen is linked, so this is safe for the MCU.
  set(AIREC_EIGEN3_INCLUDE_DIR /usr/include/eigen3 CACHE PATH "Eigen 3 headers for the cross build")
  add_library(Eigen3::Eigen INTERFACE IMPORTED)
  set_target_properties(Eigen3::Eigen PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${AIREC_EIGEN3_INCLUDE_DIR}")
else()
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()

add_subdirectory(hal)
add_subdirectory(common)

if(NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(firmware/app)  # the leader application, which the host simulator runs (airec_leader_app)
  add_subdirectory(sim_hal)
  add_subdirectory(host)
  if(AIREC_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
  endif()
  if(AIREC_BUILD_BENCH)
    add_subdirectory(bench)
  endif()
else()
  add_subdirectory(firmware)
endif()
