#include "sweep_jobs.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <map>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"

namespace hourglass::cli {
namespace {

namespace fs = std::filesystem;

volatile sig_atomic_t g_interrupted = 0;
extern "C" void on_sweep_signal(int sig) { g_interrupted = sig; }

pid_t spawn(const std::vector<std::string>& args, const fs::path& log_path) {
  const pid_t pid = fork();
  if (pid < 0) throw Error(fmt::format("sweep: cannot start a run: {}", std::strerror(errno)));
  if (pid == 0) {
    const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    std::vector<char*> argv;
    for (const auto& s : args) argv.push_back(const_cast<char*>(s.c_str()));
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());  // a launcher (mpirun) is found on PATH
    const std::string msg = fmt::format("hourglass sweep: cannot start {}: {}\n", args[0], std::strerror(errno));
    (void)!write(STDERR_FILENO, msg.data(), msg.size());
    _exit(127);
  }
  return pid;
}

}  // namespace

void install_sweep_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_sweep_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool sweep_interrupted() { return g_interrupted != 0; }

std::vector<std::string> run_jobs(const std::vector<Job>& jobs, int parallel, const fs::path& logs) {
  std::map<pid_t, const Job*> running;
  std::vector<std::string> failed;
  std::size_t next = 0, finished_runs = 0;
  bool forwarded = false;
  const auto started = std::chrono::steady_clock::now();
  while (next < jobs.size() || !running.empty()) {
    while (!g_interrupted && next < jobs.size() && static_cast<int>(running.size()) < parallel) {
      const Job& job = jobs[next++];
      const fs::path log = logs / (job.name + ".log");
      fmt::print(stderr, "hourglass sweep: run {} of {}: {}: {} (log: {})\n", next, jobs.size(), job.name,
                 job.shown, log.string());
      running[spawn(job.argv, log)] = &job;
    }
    if (running.empty()) break;
    if (g_interrupted && !forwarded) {
      // A signal sent to the sweep alone (not to its process group) must still stop the runs, each
      // of which writes a checkpoint on SIGTERM (mpirun passes it on to its ranks).
      for (const auto& [pid, job] : running) kill(pid, SIGTERM);
      forwarded = true;
    }
    int status = 0;
    const pid_t done = waitpid(-1, &status, 0);
    if (done < 0) {
      if (errno == EINTR) continue;
      throw Error(fmt::format("sweep: waiting for runs failed: {}", std::strerror(errno)));
    }
    const auto it = running.find(done);
    if (it == running.end()) continue;
    const Job& job = *it->second;
    running.erase(it);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
      std::ofstream(job.dir / ".sweep_done") << "finished\n";
      ++finished_runs;
      // ETA from the mean wall time per finished run so far (the runs of a sweep cost alike).
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      const double eta = elapsed / static_cast<double>(finished_runs) * static_cast<double>(jobs.size() - finished_runs);
      fmt::print(stderr, "hourglass sweep: {}: finished ({} of {} done, {:.0f} s elapsed{})\n", job.name, finished_runs,
                 jobs.size(), elapsed, finished_runs < jobs.size() ? fmt::format(", ETA {:.0f} s", eta) : std::string());
    } else {
      const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      fmt::print(stderr, "hourglass sweep: {}: exited with status {} (see {})\n", job.name, code,
                 (logs / (job.name + ".log")).string());
      failed.push_back(job.name);
    }
  }
  return failed;
}

}  // namespace hourglass::cli
