// `airec sim servos --pty`: simulated Dynamixel servos, free or on the MuJoCo arm, served in real time on a
// pseudo-terminal for a user's own tools (sim_servos_command.cpp).
#pragma once

#include <CLI/CLI.hpp>

namespace airec::host {

// Adds `servos` under the `sim` subcommand.
void add_sim_servos_command(CLI::App& sim_cmd, int& exit_code);

}  // namespace airec::host
