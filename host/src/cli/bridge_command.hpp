// `airec bridge`: the bridge service (docs/bridge.md) — live on CAN / slcan / Dynamixel / the simulated
// follower, or `--replay LOG` through the same pipeline.
#pragma once

#include <CLI/CLI.hpp>

namespace airec::host {

void add_bridge_command(CLI::App& app, int& exit_code);

}  // namespace airec::host
