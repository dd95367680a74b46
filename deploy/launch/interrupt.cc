#include "deploy/launch/interrupt.h"

#include <signal.h>

#include <ctime>

namespace flotilla::deploy {

namespace {
sigset_t Signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}
}  // namespace

InterruptWatcher::InterruptWatcher() {
  const sigset_t set = Signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  thread_ = std::thread([this, set] {
    const timespec tick{0, 100'000'000};
    while (!done_.load()) {
      if (sigtimedwait(&set, nullptr, &tick) > 0) interrupted_.store(true);
    }
  });
}

// The signals stay blocked: a stop that arrives while the process winds
// down (writing its results, or the sanitizers' exit-time leak check) must
// not turn a finished run into one killed by SIGTERM.
InterruptWatcher::~InterruptWatcher() {
  done_.store(true);
  thread_.join();
}

}  // namespace flotilla::deploy
