// `airec camera list|grab`: which V4L2 cameras this machine has and what they offer, and a capture check of
// one through the recorder's capture path (host/src/camera, docs/cameras.md).
#pragma once

#include <CLI/CLI.hpp>

namespace airec::host {

// Adds the `camera` subcommand tree to the application. The returned exit code is set when a subcommand ran.
void add_camera_command(CLI::App& app, int& exit_code);

}  // namespace airec::host
