// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/output_files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include <nlohmann/json.hpp>

#include "hehpa/emulator/build_info.h"
#include "hehpa/emulator/errors.h"

namespace hehpa::hil {

namespace {

// A target that exists and is not a regular file (/dev/stdout, a FIFO, /dev/full) is written in place:
// renaming a temporary file over it would replace the device or pipe with a file.
void WriteInPlace(const std::filesystem::path& path, const std::string& text) {
  const auto fail = [&](const char* what) {
    throw emulator::SetupError("writing '" + path.string() + "' failed: " + what + ": " + std::strerror(errno));
  };
  const int fd = open(path.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) fail("open");
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int saved = n < 0 ? errno : EIO;
      close(fd);
      errno = saved;
      fail("write");
    }
    done += static_cast<std::size_t>(n);
  }
  if (close(fd) != 0) fail("close");
}

}  // namespace

void WriteTextFile(const std::filesystem::path& path, const std::string& text) {
  struct stat target = {};
  if (stat(path.c_str(), &target) == 0 && !S_ISREG(target.st_mode)) {
    WriteInPlace(path, text);
    return;
  }
  const std::string temporary = path.string() + ".tmp." + std::to_string(getpid());
  const auto fail = [&](const char* what) {
    const std::string reason = std::strerror(errno);
    std::remove(temporary.c_str());
    throw emulator::SetupError("writing '" + path.string() + "' failed: " + what + ": " + reason);
  };
  std::FILE* file = std::fopen(temporary.c_str(), "wb");
  if (file == nullptr) fail("create");
  const bool written = std::fwrite(text.data(), 1, text.size(), file) == text.size() && std::fflush(file) == 0 &&
                       fsync(fileno(file)) == 0;
  const int saved = errno;
  if (std::fclose(file) != 0 || !written) {
    if (!written) errno = saved;
    fail("write");
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) fail("rename");
}

void RenameIntoPlace(const std::string& partial, const std::string& path) {
  if (std::rename(partial.c_str(), path.c_str()) != 0) {
    throw emulator::SetupError("renaming '" + partial + "' to '" + path + "' failed: " + std::strerror(errno));
  }
}

nlohmann::ordered_json ToolJson() {
  const emulator::BuildInfo& b = emulator::Build();
  return {{"name", "hehpa-hil"}, {"version", b.version}, {"commit", b.commit}, {"build_type", b.build_type}};
}

void WriteJsonFile(const std::filesystem::path& path, const nlohmann::ordered_json& value) {
  WriteTextFile(path, value.dump(1) + "\n");
}

nlohmann::ordered_json ReadJsonFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw emulator::ConfigError("'" + path.string() + "': cannot be read: " + std::strerror(errno));
  try {
    return nlohmann::ordered_json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw emulator::ConfigError("'" + path.string() + "': not valid JSON: " + e.what());
  }
}

DirectoryLock::DirectoryLock(const std::filesystem::path& dir, const std::string& what) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) {
    throw emulator::ConfigError(what + " '" + dir.string() + "': cannot create the directory: " + error.message());
  }
  const std::string path = (dir / ".hehpa.lock").string();
  fd_ = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw emulator::ConfigError(what + " '" + dir.string() + "': cannot open its lock file: " + std::strerror(errno));
  }
  // A POSIX record lock, not flock: it belongs to this process alone, so the workers a campaign forks
  // do not hold it, and a campaign killed with -9 frees its directory at once for --resume.
  struct flock lock = {};
  lock.l_type = F_WRLCK;
  lock.l_whence = SEEK_SET;
  int result = 0;
  while ((result = fcntl(fd_, F_SETLK, &lock)) != 0 && errno == EINTR) {
  }
  if (result != 0) {
    const int saved = errno;
    std::string holder = "?";
    struct flock probe = {};
    probe.l_type = F_WRLCK;
    probe.l_whence = SEEK_SET;
    if (fcntl(fd_, F_GETLK, &probe) == 0 && probe.l_type != F_UNLCK) holder = std::to_string(probe.l_pid);
    close(fd_);
    fd_ = -1;
    if (saved != EACCES && saved != EAGAIN) {
      throw emulator::ConfigError(what + " '" + dir.string() + "': cannot lock it: " + std::strerror(saved));
    }
    throw emulator::ConfigError(what + " '" + dir.string() + "' is in use by another hehpa-emu (pid " + holder +
                                "): choose another directory, or wait for it to finish");
  }
  // The pid, for a person looking (the kernel's lock table is what the check above reads).
  const std::string pid = std::to_string(getpid()) + "\n";
  const bool recorded =
      ftruncate(fd_, 0) == 0 && pwrite(fd_, pid.data(), pid.size(), 0) == static_cast<ssize_t>(pid.size());
  static_cast<void>(recorded);
}

DirectoryLock::~DirectoryLock() {
  if (fd_ >= 0) close(fd_);
}

}  // namespace hehpa::hil
