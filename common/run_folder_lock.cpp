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

MountInfo mount_info(const std::string& path) {
  std::error_code ec;
  const std::string p = std::filesystem::weakly_canonical(path, ec).string();
  std::ifstream in("/proc/self/mountinfo");
  std::string line;
  MountInfo best;
  size_t best_len = 0;
  bool found = false;
  while (std::getline(in, line)) {
    // id parent major:minor root mount-point mount-options [optional...] - fstype source super-options
    std::istringstream f(line);
    std::string id, parent, dev, root, point, options;
    f >> id >> parent >> dev >> root >> point >> options;
    const size_t dash = line.find(" - ");
    if (dash == std::string::npos) continue;
    std::istringstream t(line.substr(dash + 3));
    std::string type, source, super;
    t >> type >> source >> super;
    const bool inside = p == point || point == "/" ||
                        (p.size() > point.size() && p.compare(0, point.size(), point) == 0 && p[point.size()] == '/');
    if (inside && (!found || point.size() >= best_len)) {
      best_len = point.size(), found = true;
      best = MountInfo{point, type, options + "," + super};
    }
  }
  return best;
}

std::string mount_of(const std::string& path) {
  const MountInfo m = mount_info(path);
  return m.point + " (" + m.type + ")";
}

std::string node_local_flock_warning(const MountInfo& m) {
  const std::string o = "," + m.options + ",";
  const auto has = [&](const char* opt) { return o.find(std::string(",") + opt + ",") != std::string::npos; };
  const bool nfs = m.type.rfind("nfs", 0) == 0;
  if ((nfs && (has("nolock") || has("local_lock=flock") || has("local_lock=all"))) ||
      (m.type == "lustre" && has("localflock")))
    return "the run folder's file system (" + m.point + ", " + m.type + ", mounted with " +
           (m.type == "lustre" ? std::string("localflock") : std::string("local locks")) +
           ") takes locks on each host alone: a second process on another host sharing it would not be refused";
  return "";
}

RunFolderLock::RunFolderLock(const std::string& dir, const std::string& program, int wait_ms, bool inherit) {
  const std::string path = file_of(dir);
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | (inherit ? 0 : O_CLOEXEC), 0644);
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
  warning_ = node_local_flock_warning(mount_info(dir));
  const std::string me = holder_line(program);
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, me.data(), me.size(), 0) != static_cast<ssize_t>(me.size())) {
    // The lock holds without the name; a refused process then says the holder has not written it.
  }
}

RunFolderLock::~RunFolderLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock; the file stays (see the header)
}

}  // namespace rcac
