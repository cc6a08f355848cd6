// run_folder_lock.cpp — the exclusive lock on a run folder (run_folder_lock.h). Must never delete the lock file.
#include "common/run_folder_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

namespace rcac {
namespace {

std::string read_holder(int fd) {
  char buf[512];
  const ssize_t n = pread(fd, buf, sizeof buf - 1, 0);
  std::string s = n > 0 ? std::string(buf, static_cast<size_t>(n)) : std::string();
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s.empty() ? "a process that has not yet written its name" : s;
}

std::string holder_line(const std::string& program) {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) std::strcpy(host, "?");
  const std::time_t now = std::time(nullptr);
  char when[32] = {};
  std::tm tm{};
  gmtime_r(&now, &tm);
  std::strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return "pid " + std::to_string(getpid()) + " on host " + host + " (" + program + ", since " + when + ")\n";
}

}  // namespace

std::string mount_of(const std::string& path) {
  std::error_code ec;
  const std::string p = std::filesystem::weakly_canonical(path, ec).string();
  std::ifstream in("/proc/self/mountinfo");
  std::string line, best_point = "?", best_type = "?";
  size_t best_len = 0;
  while (std::getline(in, line)) {
    // id parent major:minor root mount-point options [optional...] - fstype source super-options
    std::istringstream f(line);
    std::string id, parent, dev, root, point;
    f >> id >> parent >> dev >> root >> point;
    const size_t dash = line.find(" - ");
    if (dash == std::string::npos) continue;
    std::istringstream t(line.substr(dash + 3));
    std::string type;
    t >> type;
    const bool inside = p == point || point == "/" ||
                        (p.size() > point.size() && p.compare(0, point.size(), point) == 0 && p[point.size()] == '/');
    if (inside && point.size() >= best_len) best_len = point.size(), best_point = point, best_type = type;
  }
  return best_point + " (" + best_type + ")";
}

RunFolderLock::RunFolderLock(const std::string& dir, const std::string& program, int wait_ms) {
  const std::string path = file_of(dir);
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw RunFolderLockError("cannot open " + path + ": " + std::strerror(errno));
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::milliseconds(wait_ms);
  while (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    if (e == EINTR) continue;
    if (e != EWOULDBLOCK) {
      ::close(fd_);
      throw RunFolderLockError("cannot lock " + path + " (" + std::strerror(e) + "): the file system of mount " +
                               mount_of(dir) + " does not carry flock(2); put the run folder on one that does "
                               "(a local disk, or NFS with its lock daemon running)");
    }
    if (std::chrono::steady_clock::now() >= give_up) {
      const std::string who = read_holder(fd_);
      ::close(fd_);
      throw RunFolderBusy(who);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const std::string me = holder_line(program);
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, me.data(), me.size(), 0) != static_cast<ssize_t>(me.size())) {
    // The lock holds without the name; a refused process then says the holder has not written it.
  }
}

RunFolderLock::~RunFolderLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock; the file stays (see the header)
}

}  // namespace rcac
