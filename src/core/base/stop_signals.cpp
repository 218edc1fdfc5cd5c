#include "pose_aware_depth/core/base/stop_signals.h"

#include <csignal>

namespace pose_aware_depth {

namespace {

volatile std::sig_atomic_t g_stop_signal = 0;

void onStop(int signo) {
  g_stop_signal = signo;
  std::signal(signo, SIG_DFL);
}

std::string signalName(int signo) {
  return signo == SIGINT ? "SIGINT" : signo == SIGTERM ? "SIGTERM" : "signal " + std::to_string(signo);
}

}  // namespace

StopRequested::StopRequested(int signo)
    : std::runtime_error("stopped by " + signalName(signo) + " before it was complete: nothing was written"),
      signo_(signo) {}

void catchStopSignals() {
  g_stop_signal = 0;
  std::signal(SIGINT, onStop);
  std::signal(SIGTERM, onStop);
}

void releaseStopSignals() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  g_stop_signal = 0;
}

int stopSignal() { return g_stop_signal; }

void throwIfStopRequested() {
  const int s = g_stop_signal;
  if (s != 0) throw StopRequested(s);
}

}  // namespace pose_aware_depth
