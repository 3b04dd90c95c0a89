// `airec sim ...`: the system in simulation. Now: `airec sim leader`, the leader arm's firmware loop against
// simulated servos and the MuJoCo arm, held by a simulated operator; `airec sim servos --pty`, simulated
// servos on a pseudo-terminal for a user's own tools (sim_servos_command.hpp).
#pragma once

#include <CLI/CLI.hpp>

namespace airec::host {

void add_sim_command(CLI::App& app, int& exit_code);

}  // namespace airec::host
