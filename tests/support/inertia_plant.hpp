// The servo tests' plant is sim_hal's InertiaPlant (also the free servos of `airec sim servos`).
#pragma once

#include "airec/sim/inertia_plant.hpp"

namespace airec::sim::testing {
using sim::InertiaPlant;
}  // namespace airec::sim::testing
