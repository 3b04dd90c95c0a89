// `airec dataset ...`: look at, validate and repair the demonstration datasets the recorder writes
// (docs/dataset.md).
#pragma once

#include <CLI/CLI.hpp>

namespace airec::host {

// Adds the `dataset` subcommand tree to the application. The returned exit code is set when a subcommand ran.
void add_dataset_command(CLI::App& app, int& exit_code);

}  // namespace airec::host
