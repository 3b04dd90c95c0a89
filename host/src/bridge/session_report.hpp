// What a live bridge session tells its operator on stderr (docs/bridge.md, "Statistics report"): the loop's
// report every stats_period_s, on SIGUSR1, and once at exit while the loop still answers; and the session's
// candump log (--log), opened beside any earlier one and summed up when it closes.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "bridge/bridge_config.hpp"
#include "bridge/bridge_loop.hpp"
#include "bridge/bridge_replay.hpp"
#include "bridge/candump_log.hpp"

namespace airec::host::bridge {

class SessionReporter {
 public:
  // names: log_interface_names(config); follower_sinks: how many the loop drives (one per arm: both named).
  SessionReporter(BridgeLoop& loop, const BridgeConfig& config, const std::array<std::string, 3>& names,
                  std::size_t follower_sinks);
  // The report now (SIGUSR1, the exit report).
  void report() const;
  // The periodic report, when its time has come (stats_period_s 0: never).
  void on_time(std::chrono::steady_clock::time_point now);

 private:
  BridgeLoop& loop_;
  std::array<bool, 2> arms_enabled_{};
  std::string leader_name_;
  std::array<std::string, 2> follower_names_;
  double stats_period_s_;
  std::chrono::steady_clock::time_point next_report_;
};

// The session's log: the writer and the loop's recorder over it.
class SessionLog {
 public:
  // Never over an earlier session: the path taken is said on stderr when it is not `path`. Throws
  // std::runtime_error when no log can be created.
  SessionLog(const std::string& path, const std::array<std::string, 3>& names, const SessionRecord& session);
  FrameRecorder* recorder() { return recorder_.get(); }
  // Closes the log and says how many frames it holds; false if frames were dropped or writes failed.
  bool close_and_report();

 private:
  std::string path_;
  std::unique_ptr<CandumpLogWriter> writer_;
  std::unique_ptr<CandumpRecorder> recorder_;
};

}  // namespace airec::host::bridge
