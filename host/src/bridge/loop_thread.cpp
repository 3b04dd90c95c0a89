#include "bridge/loop_thread.hpp"

#include <iostream>
#include <string>

namespace airec::host::bridge {

LoopThread::LoopThread(BridgeLoop& loop, const RealtimeConfig& realtime)
    : thread_([this, &loop, realtime] {
        for (const std::string& w :
             make_thread_realtime(realtime.fifo_priority, realtime.cpu, realtime.lock_memory))
          std::cerr << "airec bridge: warning: " << w << "\n";
        loop.run(stop_);
      }) {}

void LoopThread::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

}  // namespace airec::host::bridge
