// Turns SIGINT and SIGTERM into a flag, without a global: while an
// InterruptWatcher lives, the signals are blocked in every thread started
// after it and a watcher thread takes them with sigtimedwait. They stay
// blocked after it ends, so that the process ends with its own exit code.
#pragma once

#include <signal.h>

#include <atomic>
#include <thread>

namespace flotilla::deploy {

// The signals that stop a run: SIGINT and SIGTERM.
sigset_t StopSignals();

class InterruptWatcher {
 public:
  InterruptWatcher();
  ~InterruptWatcher();
  InterruptWatcher(const InterruptWatcher&) = delete;
  InterruptWatcher& operator=(const InterruptWatcher&) = delete;

  const std::atomic<bool>& interrupted() const { return interrupted_; }

 private:
  std::atomic<bool> interrupted_{false};
  std::atomic<bool> done_{false};
  std::thread thread_;
};

}  // namespace flotilla::deploy
