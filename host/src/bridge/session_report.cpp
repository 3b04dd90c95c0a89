#include "bridge/session_report.hpp"

#include <ctime>
#include <iostream>
#include <vector>

namespace airec::host::bridge {

SessionReporter::SessionReporter(BridgeLoop& loop, const BridgeConfig& config,
                                 const std::array<std::string, 3>& names, std::size_t follower_sinks)
    : loop_(loop),
      arms_enabled_{config.arms[0].enabled, config.arms[1].enabled},
      leader_name_(names[0]),
      follower_names_{names[1], follower_sinks > 1 ? names[1] : std::string()},
      stats_period_s_(config.stats_period_s),
      next_report_(std::chrono::steady_clock::now() +
                   std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                       std::chrono::duration<double>(config.stats_period_s))) {}

void SessionReporter::report() const {
  LoopReport r;
  // A generous wait: under emulation (the VM tests) the loop may take a while to answer.
  if (loop_.take_report(r, 1000))
    std::cerr << format_report(r, arms_enabled_, leader_name_, follower_names_);
  else
    std::cerr << "airec bridge: the loop did not answer the report request within 1 s\n";
}

void SessionReporter::on_time(std::chrono::steady_clock::time_point now) {
  if (stats_period_s_ <= 0 || now < next_report_) return;
  report();
  next_report_ += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(stats_period_s_));
}

SessionLog::SessionLog(const std::string& path, const std::array<std::string, 3>& names,
                       const SessionRecord& session) {
  writer_ = create_session_log(path, std::vector<std::string>(names.begin(), names.end()), std::time(nullptr),
                               path_);
  if (path_ != path)
    std::cerr << "airec bridge: " << path << " exists (an earlier session, kept): this session's log is "
              << path_ << "\n";
  recorder_ = std::make_unique<CandumpRecorder>(*writer_, session);
}

bool SessionLog::close_and_report() {
  writer_->close();
  std::cerr << "airec bridge: log " << path_ << ": " << writer_->written() << " frames written, "
            << writer_->dropped() << " dropped";
  if (writer_->write_failures()) std::cerr << ", write errors: " << writer_->write_error();
  std::cerr << "\n";
  return !writer_->dropped() && !writer_->write_failures();
}

}  // namespace airec::host::bridge
