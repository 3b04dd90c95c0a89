// The bridge loop on its own real-time thread: made real-time as far as this process may (a warning on
// stderr for each step that did not take, RealtimeConfig), then BridgeLoop::run until stopped. Stopping is
// separate from the operator's quit: the loop must still answer the exit report (session_report.hpp).
#pragma once

#include <atomic>
#include <thread>

#include "bridge/bridge_config.hpp"
#include "bridge/bridge_loop.hpp"

namespace airec::host::bridge {

class LoopThread {
 public:
  LoopThread(BridgeLoop& loop, const RealtimeConfig& realtime);
  ~LoopThread() { stop(); }
  LoopThread(const LoopThread&) = delete;
  LoopThread& operator=(const LoopThread&) = delete;
  // Stops the loop and waits for its thread.
  void stop();

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace airec::host::bridge
