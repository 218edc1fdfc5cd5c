#include "local_launcher.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <thread>

#include "cli.h"
#include "pose_aware_depth/core/base/error.h"

extern char** environ;

namespace pose_aware_depth {
namespace train_cli {
namespace {

volatile sig_atomic_t g_forward_signal = 0;

void onLauncherSignal(int signo) { g_forward_signal = signo; }

/// A free TCP port on 127.0.0.1 (bound to port 0, then released; rank 0 binds it right after).
int freePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw InputError(std::string("--nproc: cannot open a socket: ") + std::strerror(errno));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof(a);
  if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    const std::string why = std::strerror(errno);
    close(fd);
    throw InputError("--nproc: cannot find a free port on 127.0.0.1 (" + why + "); give --master-port");
  }
  const int port = ntohs(a.sin_port);
  close(fd);
  return port;
}

/// Whether something listens on (or holds) 127.0.0.1:port: binding it fails. The ranks' rendezvous
/// would otherwise connect to a stranger's server.
bool portTaken(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return false;
  const int one = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));  // TIME_WAIT leftovers are not "taken"
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  const bool taken = bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0 && errno == EADDRINUSE;
  close(fd);
  return taken;
}

std::string selfExe() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) throw InputError("--nproc: cannot find the padepth executable (/proc/self/exe)");
  buf[n] = '\0';
  return buf;
}

}  // namespace

std::vector<std::string> withoutLauncherFlags(const std::vector<std::string>& args) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--nproc" || a == "--master-port") {
      ++i;  // and its value
      continue;
    }
    if (a.rfind("--nproc=", 0) == 0 || a.rfind("--master-port=", 0) == 0) continue;
    out.push_back(a);
  }
  return out;
}

void stopWithLauncher() {
  const char* v = std::getenv(kLauncherPidVariable);
  if (v == nullptr) return;
  const long launcher = std::strtol(v, nullptr, 10);
  // The kernel signals this rank when its parent ends, SIGKILL of the launcher included; SIGTERM
  // stops the training like a forwarded one (the checkpoint of the last step is kept).
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  // The launcher may have ended before prctl took effect: then this rank has another parent already.
  if (launcher > 0 && getppid() != static_cast<pid_t>(launcher)) {
    std::cerr << "padepth: the --nproc launcher (pid " << launcher << ") is gone; this rank stops\n";
    std::_Exit(143);
  }
}

int launchLocalRanks(const std::string& verb, const std::vector<std::string>& args, int nproc, int port,
                     int threads, double grace_s) {
  if (std::getenv("RANK") != nullptr || std::getenv("WORLD_SIZE") != nullptr) {
    throw cli::UsageError("--nproc starts its own ranks, but RANK / WORLD_SIZE are already set (a launcher "
                          "such as torchrun started this process): drop --nproc, or unset them");
  }
  if (port == 0) {
    port = freePort();
  } else if (portTaken(port)) {
    throw cli::UsageError("--master-port " + std::to_string(port) + ": another program already uses port " +
                          std::to_string(port) + " on 127.0.0.1, so the ranks could not meet there; choose a free "
                          "port, or --master-port 0 to let padepth pick one");
  }
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const long long per_rank = threads > 0 ? threads : cores;
  if (nproc * per_rank > cores) {
    std::cerr << "padepth " << verb << " --nproc: warning: " << nproc << " ranks x " << per_rank
              << " LibTorch threads" << (threads > 0 ? "" : " (--threads 0: one per core)") << " = "
              << nproc * per_rank << " threads on " << cores << " core(s): the ranks compete for the cores and "
              << "every step gets slower; give --threads " << std::max<long long>(1, cores / nproc)
              << (static_cast<unsigned>(nproc) > cores ? " and at most --nproc " + std::to_string(cores) : std::string())
              << "\n";
  }
  const std::string exe = selfExe();
  std::vector<std::string> argv_s = {exe, verb};
  for (const std::string& a : withoutLauncherFlags(args)) argv_s.push_back(a);
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(&a[0]);
  argv.push_back(nullptr);

  // Forward SIGINT / SIGTERM (no SA_RESTART: waitpid returns with EINTR to forward them).
  struct sigaction sa {};
  sa.sa_handler = onLauncherSignal;
  sigemptyset(&sa.sa_mask);
  // SIGHUP (the terminal or ssh session went away) stops the ranks like SIGTERM.
  struct sigaction old_int {}, old_term {}, old_hup {};
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  sigaction(SIGHUP, &sa, &old_hup);
  g_forward_signal = 0;

  std::vector<pid_t> pids;
  std::vector<int> status(static_cast<std::size_t>(nproc), -1);
  for (int r = 0; r < nproc; ++r) {
    std::vector<std::string> env_s;
    for (char** e = environ; *e; ++e) env_s.emplace_back(*e);
    env_s.push_back("RANK=" + std::to_string(r));
    env_s.push_back("WORLD_SIZE=" + std::to_string(nproc));
    env_s.push_back("LOCAL_RANK=" + std::to_string(r));
    env_s.push_back("LOCAL_WORLD_SIZE=" + std::to_string(nproc));
    env_s.push_back("MASTER_ADDR=127.0.0.1");
    env_s.push_back("MASTER_PORT=" + std::to_string(port));
    // The rank ends when this launcher does, however it ends (stopWithLauncher).
    env_s.push_back(std::string(kLauncherPidVariable) + "=" + std::to_string(::getpid()));
    std::vector<char*> envp;
    for (std::string& e : env_s) envp.push_back(&e[0]);
    envp.push_back(nullptr);
    // Each rank in its own process group: a Ctrl-C at the terminal reaches the launcher only, which
    // forwards it once (a second signal to a rank kills it at once).
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attr, 0);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, exe.c_str(), nullptr, &attr, argv.data(), envp.data());
    posix_spawnattr_destroy(&attr);
    if (rc != 0) {
      for (pid_t p : pids) kill(p, SIGTERM);
      throw InputError("--nproc: cannot start rank " + std::to_string(r) + " (" + std::strerror(rc) + ")");
    }
    pids.push_back(pid);
  }

  int first_failure = 0;
  int received = 0;  // the first stop signal this launcher got (and forwarded)
  int running = nproc;
  auto failed_at = std::chrono::steady_clock::time_point::max();
  bool terminated = false;
  while (running > 0) {
    if (g_forward_signal != 0) {
      const int s = g_forward_signal;
      g_forward_signal = 0;
      for (std::size_t r = 0; r < pids.size(); ++r) {
        if (status[r] < 0) kill(pids[r], s == SIGHUP ? SIGTERM : s);
      }
      if (received == 0) received = s;
    }
    int st = 0;
    const pid_t pid = waitpid(-1, &st, WNOHANG);
    if (pid > 0) {
      for (std::size_t r = 0; r < pids.size(); ++r) {
        if (pids[r] != pid) continue;
        status[r] = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
        --running;
        if (status[r] != 0 && first_failure == 0) {
          first_failure = status[r];
          failed_at = std::chrono::steady_clock::now();
          std::cerr << "padepth " << verb << " --nproc: rank " << r << " exited with status " << status[r]
                    << "; the other ranks stop too\n";
        }
      }
      continue;
    }
    if (pid < 0 && errno != EINTR) break;
    // One rank failed and the others did not follow within the grace time: stop them.
    if (!terminated && std::chrono::steady_clock::now() - failed_at > std::chrono::duration<double>(grace_s)) {
      for (std::size_t r = 0; r < pids.size(); ++r) {
        if (status[r] < 0) kill(pids[r], SIGKILL);
      }
      terminated = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  sigaction(SIGHUP, &old_hup, nullptr);
  // Ranks stopped by the forwarded signal exit 128 + it; the launcher then reports its own signal
  // (SIGHUP: 129, forwarded as SIGTERM: 143). Any other failure wins.
  const int forwarded = received == SIGHUP ? SIGTERM : received;
  if (received != 0 && (first_failure == 0 || first_failure == 128 + forwarded)) return 128 + received;
  return first_failure;
}

}  // namespace train_cli
}  // namespace pose_aware_depth
