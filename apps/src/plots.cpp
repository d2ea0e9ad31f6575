// SPDX-License-Identifier: Apache-2.0
#include "hehpa/apps/plots.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string_view>

namespace hehpa::apps {
namespace embedded {
std::string_view PlotTraceScript();     // generated from apps/plot/plot_trace.py
std::string_view PlotCampaignScript();  // generated from apps/plot/plot_campaign.py
}  // namespace embedded

namespace {

std::string PythonInterpreter() {
  if (const char* chosen = std::getenv("HEHPA_PYTHON"); chosen != nullptr && *chosen != '\0') return chosen;
  // Debian's interpreter is the one python3-matplotlib installs into; a pyenv or venv python3 earlier
  // on PATH usually lacks it.
  if (access("/usr/bin/python3", X_OK) == 0) return "/usr/bin/python3";
  return "python3";
}

// Runs `script` on Debian's python3 with `script_args`, the script fed on stdin.
void RunPlotScript(std::string_view script, const std::vector<std::string>& script_args) {
  const std::string python = PythonInterpreter();
  std::vector<std::string> args = {python, "-"};
  args.insert(args.end(), script_args.begin(), script_args.end());
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  int script_pipe[2];
  if (pipe2(script_pipe, O_CLOEXEC) != 0) throw PlotError(std::string("pipe: ") + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, script_pipe[0], STDIN_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int spawn_error = posix_spawnp(&pid, python.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(script_pipe[0]);
  if (spawn_error != 0) {
    close(script_pipe[1]);
    throw PlotError("cannot start " + python + ": " + std::strerror(spawn_error));
  }
  std::size_t written = 0;
  while (written < script.size()) {
    const ssize_t n = write(script_pipe[1], script.data() + written, script.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) break;  // the interpreter exited early; its status below says why
    written += static_cast<std::size_t>(n);
  }
  close(script_pipe[1]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw PlotError(std::string("waitpid: ") + std::strerror(errno));
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw PlotError(python + " failed drawing the plots (exit status " +
                    std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status)) +
                    "); python3-matplotlib is installed by scripts/setup.sh");
  }
}

}  // namespace

void RenderPlots(const std::string& out_dir, const std::vector<std::pair<std::string, std::string>>& traces) {
  std::vector<std::string> args = {out_dir};
  for (const auto& [label, path] : traces) args.push_back(label + "=" + path);
  RunPlotScript(embedded::PlotTraceScript(), args);
}

void RenderCampaignPlots(const std::string& out_dir, const std::string& results_path,
                         const std::string& campaign_json_path,
                         const std::vector<std::pair<std::string, std::string>>& worst_traces) {
  std::vector<std::string> args = {out_dir, results_path, campaign_json_path};
  for (const auto& [label, path] : worst_traces) {
    args.push_back(label);
    args.push_back(path);
  }
  RunPlotScript(embedded::PlotCampaignScript(), args);
}

}  // namespace hehpa::apps
