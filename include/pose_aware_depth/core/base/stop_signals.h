#pragma once
// SIGINT and SIGTERM as a request to stop between two units of work (a frame, a file), so that a long
// conversion unwinds normally: its guards remove the staging folder and nothing half-written is
// left (staging_folder.h). A tool calls catchStopSignals() once; loops call throwIfStopRequested().
// A second signal of the same kind kills at once (the default action is restored by the first).
#include <stdexcept>
#include <string>

namespace pose_aware_depth {

/// Thrown by throwIfStopRequested(); tools exit with 128 + signal() (130 for SIGINT, 143 for SIGTERM),
/// as a shell reports a process that the signal killed.
class StopRequested : public std::runtime_error {
 public:
  explicit StopRequested(int signo);
  int signal() const { return signo_; }

 private:
  int signo_;
};

/// Installs the SIGINT / SIGTERM handlers that record the signal (and forgets an earlier one).
void catchStopSignals();
/// Restores the default actions and forgets a recorded signal (a library caller done with its run).
void releaseStopSignals();
/// The signal recorded since catchStopSignals(), 0 while none.
int stopSignal();
/// Throws StopRequested when a stop signal was recorded.
void throwIfStopRequested();

}  // namespace pose_aware_depth
