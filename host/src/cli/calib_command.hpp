// `airec calib ...`: make and inspect calibration blobs, the binary the leader firmware boots from
// (docs/calibration.md).
#pragma once

#include <CLI/CLI.hpp>

namespace airec::host {

// Adds the `calib` subcommand tree (blob, show). The exit code is set when a subcommand ran.
void add_calib_command(CLI::App& app, int& exit_code);

}  // namespace airec::host
