// `hourglass figures DIR [--out FIGDIR] [--no-report] [--only fig1,...]`: the paper's figures (300-dpi PNG and
// vector PDF, per sweep and 3D | 2D side by side), DIR/report.md and DIR/configs.md from the analysis.json files
// in DIR (or its subdirectories), drawn by the Python layer (python/hourglass/figures.py) with Debian's
// /usr/bin/python3 and matplotlib. Nulls in analysis.json are reported as missing, never a crash.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.hpp"
#include "hourglass/core/error.hpp"

namespace hourglass::cli {
namespace {

namespace fs = std::filesystem;

struct FiguresOptions {
  std::string dir, out, only, python = "/usr/bin/python3";
  bool no_report = false;
};

// Where the `hourglass` Python package can be: $HOURGLASS_PYTHONPATH, the source tree next to the
// build directory (build inside the repository), the build tree's copy, an installed share/.
std::vector<std::string> python_paths() {
  std::vector<std::string> found;
  if (const char* env = std::getenv("HOURGLASS_PYTHONPATH")) found.emplace_back(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path bin = exe.parent_path();
    for (const fs::path& candidate : {bin / "../../python", bin / "../python", bin / "../share/hourglass/python"})
      if (fs::exists(candidate / "hourglass" / "figures.py")) found.push_back(fs::weakly_canonical(candidate).string());
  }
  return found;
}

void run_figures(const FiguresOptions& opt) {
  if (!fs::is_directory(opt.dir)) throw IoError(fmt::format("figures: '{}' is not a directory", opt.dir));
  if (!fs::exists(opt.python))
    throw Error(fmt::format("figures: Python interpreter '{}' not found (Debian: apt-get install python3 "
                            "python3-matplotlib python3-numpy)", opt.python));
  const auto paths = python_paths();
  if (paths.empty())
    throw Error("figures: cannot find the hourglass Python package (python/hourglass); set HOURGLASS_PYTHONPATH "
                "to the folder that holds it");
  std::string pythonpath;
  for (const auto& p : paths) pythonpath += (pythonpath.empty() ? "" : ":") + p;
  if (const char* old = std::getenv("PYTHONPATH")) pythonpath += std::string(":") + old;
  std::vector<std::string> args = {opt.python, "-m", "hourglass.figures", opt.dir};
  if (!opt.out.empty()) args.insert(args.end(), {"--out", opt.out});
  if (opt.no_report) args.push_back("--no-report");
  if (!opt.only.empty()) args.insert(args.end(), {"--only", opt.only});
  const pid_t pid = fork();
  if (pid < 0) throw Error(fmt::format("figures: cannot start Python: {}", std::strerror(errno)));
  if (pid == 0) {
    setenv("PYTHONPATH", pythonpath.c_str(), 1);
    setenv("MPLBACKEND", "Agg", 1);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(opt.python.c_str(), argv.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw Error("figures: lost the Python process");
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw Error(fmt::format("figures: the figure scripts failed (exit status {}); their message is above",
                            WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status)));
}

}  // namespace

void add_figures_command(CLI::App& app) {
  auto opt = std::make_shared<FiguresOptions>();
  auto* sub = app.add_subcommand("figures", "the paper's figures (PNG, PDF), report.md and configs.md from analysis.json files");
  sub->add_option("dir", opt->dir, "results directory holding analysis.json, or subdirectories that do")->required();
  sub->add_option("--out", opt->out, "figure directory (default DIR/figures)");
  sub->add_option("--python", opt->python, "Python interpreter with numpy and matplotlib")->capture_default_str();
  sub->add_flag("--no-report", opt->no_report, "do not write DIR/report.md and DIR/configs.md");
  sub->add_option("--only", opt->only,
                  "comma-separated subset: fig1,fig2,fig3,fig4,fig5,flow_rate,outlet_velocity (each per sweep and 3D | 2D)");
  sub->callback([opt] { run_figures(*opt); });
}

}  // namespace hourglass::cli
