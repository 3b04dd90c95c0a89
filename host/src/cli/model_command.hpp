// `airec model ...`: look at an arm model (URDF) the way the core sees it.
#pragma once

#include <CLI/CLI.hpp>

namespace airec::host {

// Adds the `model` subcommand tree to the application. The returned exit code is set when a subcommand ran.
void add_model_command(CLI::App& app, int& exit_code);

}  // namespace airec::host
