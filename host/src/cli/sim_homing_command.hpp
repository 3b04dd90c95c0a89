// `airec sim homing`: what a wrong gravity model does to Soft Homing Control on the simulated leader (the
// URDF's nominal model vs an identified one on the same perturbed arm; sim/homing_experiment.hpp,
// docs/calibration.md "Does it matter? (simulation)").
#pragma once

#include <CLI/CLI.hpp>

namespace airec::host {

// Adds `homing` under the `sim` subcommand.
void add_sim_homing_command(CLI::App& sim_cmd, int& exit_code);

}  // namespace airec::host
