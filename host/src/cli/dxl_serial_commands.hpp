// `airec dxl scan|read|write --port DEV --baud B`: talk to servos on a real serial adapter.
#pragma once

#include <CLI/CLI.hpp>

namespace airec::host {

void add_dxl_serial_commands(CLI::App& dxl, int& exit_code);

}  // namespace airec::host
