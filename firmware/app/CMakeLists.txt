# firmware/app: the leader application (LeaderApp, DxlJointBus, HostLink, boot(), LeaderMain<Board>), written
# against hal/ concepts only and header-only apart from the bench markers. One target for everyone who runs it:
# the boards and the QEMU images (cross build) and the host simulator, the airec binary and the tests (host
# build). Its headers are included as "app/<name>.hpp"; nothing here may include firmware/boards or host/
# (tests/layering/check_layer_includes.sh).
if(CMAKE_CROSSCOMPILING)
  # INTERFACE sources: each image compiles the markers itself, so their -fstack-usage / -fcallgraph-info
  # output lands in the image's own object directory, where the stack analysis reads it.
  add_library(airec_leader_app INTERFACE)
  target_sources(airec_leader_app INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/bench_markers.cpp)
  # airec_core for its headers (and Eigen's); the templates are instantiated in the images' objects for float.
  target_link_libraries(airec_leader_app INTERFACE airec_core airec_hal airec_fw_rules)
  target_include_directories(airec_leader_app INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/..)
else()
  add_library(airec_leader_app STATIC bench_markers.cpp)
  target_link_libraries(airec_leader_app PUBLIC airec_core airec_hal PRIVATE airec_warnings)
  target_include_directories(airec_leader_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
endif()

# What only the test images and their host-side checks use (firmware/test): the hand-copied arm table, the
# image's calibration blob. Never linked by a board's production image or by host/.
add_library(airec_leader_test_tables INTERFACE)
target_include_directories(airec_leader_test_tables INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/../test)
target_link_libraries(airec_leader_test_tables INTERFACE airec_leader_app)
