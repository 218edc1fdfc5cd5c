#pragma once
// `padepth train --nproc N`: starts N ranks of the same command on this machine with the variables
// torchrun sets (RANK, WORLD_SIZE, LOCAL_RANK, LOCAL_WORLD_SIZE, MASTER_ADDR=127.0.0.1, MASTER_PORT),
// forwards SIGINT / SIGTERM to them, and exits with the first non-zero exit status of a rank (0 when all
// succeed). No Torch here.
#include <string>
#include <vector>

namespace pose_aware_depth {
namespace train_cli {

/// args: the verb's arguments as given; --nproc and its value are removed for the ranks. port 0 picks
/// a free port. grace_s: how long the others may take to stop after one rank failed before they are
/// terminated (they normally stop by themselves, through the c10d timeout). Throws cli::UsageError when
/// RANK or WORLD_SIZE is already set (a launcher inside a launcher).
int launchLocalRanks(const std::string& verb, const std::vector<std::string>& args, int nproc, int port,
                     double grace_s);

/// args without --nproc N / --nproc=N (and --master-port P / --master-port=P).
std::vector<std::string> withoutLauncherFlags(const std::vector<std::string>& args);

}  // namespace train_cli
}  // namespace pose_aware_depth
