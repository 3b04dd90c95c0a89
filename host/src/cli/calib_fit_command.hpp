#pragma once

#include <CLI/CLI.hpp>

namespace airec::host {

// `calib fit` and `calib validate` under the `calib` command (calib_fit_command.cpp): the gravity model
// identified from `calib capture`'s samples, and its torque prediction on held-out ones.
void add_calib_fit_commands(CLI::App& calib, int& exit_code);

}  // namespace airec::host
