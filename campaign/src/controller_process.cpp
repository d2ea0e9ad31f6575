// SPDX-License-Identifier: Apache-2.0
#include "controller_process.h"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "hehpa/emulator/errors.h"

namespace hehpa::campaign {
namespace {

bool IsExecutable(const std::string& path) {
  struct stat info {};
  return stat(path.c_str(), &info) == 0 && S_ISREG(info.st_mode) && access(path.c_str(), X_OK) == 0;
}

}  // namespace

std::string SubstitutePlaceholders(const std::string& text, const std::map<std::string, std::string>& values,
                                   const std::string& what) {
  std::string out;
  for (std::size_t i = 0; i < text.size();) {
    if (text[i] != '{') {
      out += text[i++];
      continue;
    }
    const std::size_t close = text.find('}', i);
    const std::string name = close == std::string::npos ? "" : text.substr(i + 1, close - i - 1);
    const auto it = values.find(name);
    if (it == values.end()) {
      std::string known;
      for (const auto& [key, value] : values) known += (known.empty() ? "{" : ", {") + key + "}";
      throw emulator::ConfigError(what + " '" + text + "': unknown placeholder '" +
                                  text.substr(i, close == std::string::npos ? std::string::npos : close - i + 1) +
                                  "' (known: " + known + ")");
    }
    out += it->second;
    i = close + 1;
  }
  return out;
}

void CheckCommandExists(const std::string& command, const std::string& what) {
  std::istringstream words(command);
  std::string program;
  words >> program;
  if (program.empty()) throw emulator::ConfigError(what + " is empty");
  // Past `VAR=value` prefixes and `exec`; a command line that opens with shell syntax (case, if, a
  // subshell, ...) names its programs inside it, and the shell reports those as the run's exit 127.
  while (program == "exec" || (program.find('=') != std::string::npos && program.find('/') == std::string::npos)) {
    if (!(words >> program)) return;
  }
  static const char* const kShellSyntax[] = {"case", "if", "for", "while", "until", "{", "(", "!", "time"};
  for (const char* word : kShellSyntax) {
    if (program == word) return;
  }
  if (program.find_first_of("(){};&|<>$`\"'") != std::string::npos) return;
  if (program.find('/') != std::string::npos) {
    if (!IsExecutable(program)) {
      throw emulator::ConfigError(what + " '" + command + "': '" + program + "' is not an executable file");
    }
    return;
  }
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path != nullptr ? path : "/usr/bin:/bin");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    if (IsExecutable((dir.empty() ? std::string(".") : dir) + "/" + program)) return;
  }
  throw emulator::ConfigError(what + " '" + command + "': command not found: '" + program + "' (not on PATH)");
}

ControllerProcess::ControllerProcess(const std::string& command, const std::string& dir) {
  const std::string out_path = dir + "/controller.stdout";
  stderr_path_ = dir + "/controller.stderr";
  const pid_t parent = getpid();
  std::fflush(nullptr);
  pid_ = fork();
  if (pid_ < 0) throw emulator::SetupError(std::string("controller: fork: ") + std::strerror(errno));
  if (pid_ == 0) {
    // Own process group, so that stopping it reaches whatever the command line started; and gone
    // with this worker should the worker be killed.
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    const int in = open("/dev/null", O_RDONLY | O_CLOEXEC);
    const int out = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    const int err = open(stderr_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (in < 0 || out < 0 || err < 0 || dup2(in, STDIN_FILENO) < 0 || dup2(out, STDOUT_FILENO) < 0 ||
        dup2(err, STDERR_FILENO) < 0 || chdir(dir.c_str()) != 0) {
      _exit(126);
    }
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  setpgid(pid_, pid_);  // also here: no race with a Stop() before the child ran
}

ControllerProcess::~ControllerProcess() {
  if (!exited_) Stop(0);
}

bool ControllerProcess::Exited() {
  if (exited_) return true;
  int status = 0;
  pid_t r = 0;
  do {
    r = waitpid(pid_, &status, WNOHANG);
  } while (r < 0 && errno == EINTR);
  if (r == pid_ || (r < 0 && errno == ECHILD)) {
    exited_ = true;
    status_ = r == pid_ ? status : 0;
  }
  return exited_;
}

bool ControllerProcess::WaitForExit(double seconds) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!Exited()) {
    if (std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

void ControllerProcess::Stop(double grace_s) {
  if (WaitForExit(grace_s)) {
    kill(-pid_, SIGKILL);  // what the command line left behind in its group
    return;
  }
  kill(-pid_, SIGTERM);
  if (!WaitForExit(1.0)) {
    kill(-pid_, SIGKILL);
    WaitForExit(5.0);
  }
  kill(-pid_, SIGKILL);
}

std::string ControllerProcess::ExitDescription() const {
  if (!exited_) return "running";
  if (WIFSIGNALED(status_)) return SignalName(WTERMSIG(status_));
  return "exit status " + std::to_string(WIFEXITED(status_) ? WEXITSTATUS(status_) : -1);
}

bool ControllerProcess::Failed() const {
  return exited_ && (WIFSIGNALED(status_) || (WIFEXITED(status_) && WEXITSTATUS(status_) != 0));
}

std::string ControllerProcess::StderrTail(int lines) const {
  std::ifstream in(stderr_path_);
  std::deque<std::string> tail;
  for (std::string line; std::getline(in, line);) {
    tail.push_back(line);
    if (static_cast<int>(tail.size()) > lines) tail.pop_front();
  }
  std::string text;
  for (const std::string& line : tail) text += line + "\n";
  return text;
}

}  // namespace hehpa::campaign
