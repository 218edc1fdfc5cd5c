#pragma once
// `padepth train --nproc N`: starts N ranks of the same command on this machine with the variables
// torchrun sets (RANK, WORLD_SIZE, LOCAL_RANK, LOCAL_WORLD_SIZE, MASTER_ADDR=127.0.0.1, MASTER_PORT),
// forwards SIGINT / SIGTERM (and SIGHUP as SIGTERM) to them, and exits with the first non-zero exit
// status of a rank (0 when all succeed). The ranks end with the launcher, also when it is killed
// (stopWithLauncher). No Torch here.
#include <string>
#include <vector>

namespace pose_aware_depth {
namespace train_cli {

/// args: the verb's arguments as given; --nproc and its value are removed for the ranks. port 0 picks
/// a free port; a given port that another program holds is refused at once. threads: --threads of each
/// rank (0: one per core); more threads in all than cores is warned about. grace_s: how long the others
/// may take to stop after one rank failed before they are terminated (they normally stop by
/// themselves, through the c10d timeout). SIGINT and SIGTERM are forwarded, SIGHUP is forwarded as
/// SIGTERM (exit 129 when all ranks stop cleanly). Throws cli::UsageError when RANK or WORLD_SIZE is
/// already set (a launcher inside a launcher) or the port is taken.
int launchLocalRanks(const std::string& verb, const std::vector<std::string>& args, int nproc, int port,
                     int threads, double grace_s);

/// The variable that tells a rank the pid of the --nproc launcher that started it.
constexpr const char* kLauncherPidVariable = "PADEPTH_LAUNCHER_PID";

/// Called first in a rank: when a --nproc launcher started it, the rank is signalled (SIGTERM) when
/// the launcher ends however it ends (PR_SET_PDEATHSIG), and exits at once when the launcher is gone
/// already (its parent is no longer the launcher). No-op otherwise.
void stopWithLauncher();

/// args without --nproc N / --nproc=N (and --master-port P / --master-port=P).
std::vector<std::string> withoutLauncherFlags(const std::vector<std::string>& args);

}  // namespace train_cli
}  // namespace pose_aware_depth
