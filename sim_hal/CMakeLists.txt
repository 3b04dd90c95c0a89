# sim_hal/: simulated backends (host only). One file per peripheral under src/, headers under include/airec/sim.
find_package(mujoco REQUIRED)
file(GLOB_RECURSE airec_sim_hal_sources CONFIGURE_DEPENDS src/*.cpp)
add_library(airec_sim_hal STATIC ${airec_sim_hal_sources} include/airec/sim/arm_plant.hpp)
set_target_properties(airec_sim_hal PROPERTIES LINKER_LANGUAGE CXX)
target_include_directories(airec_sim_hal PUBLIC include)
target_link_libraries(airec_sim_hal PUBLIC airec_core airec_hal mujoco::mujoco PRIVATE airec_warnings)
# Offscreen camera rendering (camera_renderer.cpp): Debian's MuJoCo 2.2.2 renders through an OSMesa context.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
target_link_libraries(airec_sim_hal PRIVATE PkgConfig::OSMESA)
target_compile_definitions(airec_sim_hal PUBLIC AIREC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
