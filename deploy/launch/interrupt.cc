#include "deploy/launch/interrupt.h"

#include <pthread.h>

#include <ctime>

namespace flotilla::deploy {

sigset_t StopSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}

InterruptWatcher::InterruptWatcher() {
  const sigset_t set = StopSignals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  thread_ = std::thread([this, set] {
    // Woken by a signal, or by the destructor's own (so an idle process
    // does not wake ten times a second to look at done_).
    const timespec tick{5, 0};
    while (!done_.load()) {
      if (sigtimedwait(&set, nullptr, &tick) > 0 && !done_.load()) interrupted_.store(true);
    }
  });
}

// The signals stay blocked: a stop that arrives while the process winds
// down (writing its results, or the sanitizers' exit-time leak check) must
// not turn a finished run into one killed by SIGTERM.
InterruptWatcher::~InterruptWatcher() {
  done_.store(true);
  pthread_kill(thread_.native_handle(), SIGTERM);  // blocked here: only the watcher takes it
  thread_.join();
}

}  // namespace flotilla::deploy
