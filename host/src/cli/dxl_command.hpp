// `airec dxl ...`: Dynamixel Protocol 2.0 from the command line: decode and encode packets, and talk to
// servos on a real serial adapter (scan, read, write).
#pragma once

#include <CLI/CLI.hpp>

namespace airec::host {

void add_dxl_command(CLI::App& app, int& exit_code);

}  // namespace airec::host
