// airec: one binary, subcommands like git. Exit status: 0 ok, 1 a runtime failure the command reports,
// 2 bad usage or bad input (unknown option, unreadable or invalid file, malformed values).
#include <CLI/CLI.hpp>

#include <iostream>

#include "cli/bridge_command.hpp"
#include "cli/calib_command.hpp"
#include "cli/camera_command.hpp"
#include "cli/dataset_command.hpp"
#include "cli/dxl_command.hpp"
#include "cli/model_command.hpp"
#include "cli/sim_command.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "airec - leader-follower teleoperation for redundant robot arms (AIREC-Basic).\n"
      "Run 'airec <command> --help' for the options of a command."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("airec 0.1.0"));
  int exit_code = 0;
  airec::host::add_model_command(app, exit_code);
  airec::host::add_dxl_command(app, exit_code);
  airec::host::add_sim_command(app, exit_code);
  airec::host::add_calib_command(app, exit_code);
  airec::host::add_bridge_command(app, exit_code);
  airec::host::add_dataset_command(app, exit_code);
  airec::host::add_camera_command(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);  // prints the message and a hint
    return 2;
  }
  return exit_code;
}
