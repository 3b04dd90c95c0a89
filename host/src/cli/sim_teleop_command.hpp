// `airec sim teleop`: the whole robot in simulation through the production code, measured per episode and
// optionally recorded as an ACT/ALOHA dataset with rendered cameras (sim_teleop_command.cpp).
#pragma once

#include <CLI/CLI.hpp>

namespace airec::host {

// Adds `teleop` under the `sim` subcommand.
void add_sim_teleop_command(CLI::App& sim_cmd, int& exit_code);

}  // namespace airec::host
