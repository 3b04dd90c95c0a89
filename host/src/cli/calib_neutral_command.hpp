#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace airec::host {

// `calib neutral` under the `calib` command (calib_neutral_command.cpp).
void add_calib_neutral_command(CLI::App& calib, int& exit_code);

// "a,b,c" into finite numbers, one per value; false with a message naming `option` and the offending value.
bool parse_angle_list(const std::string& text, const std::string& option, std::vector<double>& values,
                      std::string& error);

}  // namespace airec::host
