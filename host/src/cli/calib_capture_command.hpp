#pragma once

#include <CLI/CLI.hpp>

namespace airec::host {

// `calib capture` under the `calib` command (calib_capture_command.cpp).
void add_calib_capture_command(CLI::App& calib, int& exit_code);

}  // namespace airec::host
