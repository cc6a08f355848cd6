// checkpoint.cpp — the checkpoint file format and the write-fsync-rename protocol. Never writes in place and never
// returns partially verified data.
#include "learner/checkpoint.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <climits>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "common/nn/serialize.h"

namespace rcac::learner {

namespace fs = std::filesystem;

namespace {
constexpr char kMagic[8] = {'R', 'C', 'A', 'C', 'C', 'K', 'P', 'T'};

struct Header {
  char magic[8];
  uint32_t version;
  uint32_t reserved;
  uint64_t payload_bytes;
  uint64_t checksum;
};
static_assert(sizeof(Header) == 32);

[[noreturn]] void io_fail(const std::string& what, const std::string& path) {
  throw CheckpointError(what + " " + path + ": " + std::strerror(errno));
}

class Writer {
 public:
  explicit Writer(int fd, const std::string& path) : fd_(fd), path_(path) {}
  void write(const void* p, size_t n, bool hash = true) {
    if (hash) sum_ = nn::fnv1a(p, n, sum_);
    const char* c = static_cast<const char*>(p);
    while (n > 0) {
      const ssize_t w = ::write(fd_, c, std::min<size_t>(n, 1 << 26));
      if (w < 0) {
        if (errno == EINTR) continue;
        io_fail("cannot write", path_);
      }
      c += w, n -= static_cast<size_t>(w), bytes_ += static_cast<size_t>(w);
    }
  }
  uint64_t checksum() const { return sum_; }

 private:
  int fd_;
  std::string path_;
  uint64_t sum_ = 1469598103934665603ULL;
  size_t bytes_ = 0;
};
}  // namespace

std::string checkpoint_name(int64_t update) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "ckpt-%012lld.rcac", static_cast<long long>(update));
  return buf;
}

namespace {
// One file of the checkpoint format at `path`, written to a temporary file, fsynced, renamed into place and the
// directory fsynced.
void write_blob_file(const std::string& dir, const std::string& path, const Blobs& blobs) {
  fs::create_directories(dir);
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) io_fail("cannot create", tmp);
  try {
    Header h{};
    std::memcpy(h.magic, kMagic, 8);
    h.version = kCheckpointVersion;
    uint64_t payload = 8;
    for (const auto& [name, data] : blobs) payload += 4 + name.size() + 8 + data.size();
    h.payload_bytes = payload;
    Writer w(fd, tmp);
    w.write(&h, sizeof h, false);  // checksum patched in below
    const uint64_t count = blobs.size();
    w.write(&count, 8);
    for (const auto& [name, data] : blobs) {
      const uint32_t nl = static_cast<uint32_t>(name.size());
      const uint64_t dl = data.size();
      w.write(&nl, 4), w.write(name.data(), nl), w.write(&dl, 8), w.write(data.data(), dl);
    }
    h.checksum = w.checksum();
    if (::pwrite(fd, &h, sizeof h, 0) != static_cast<ssize_t>(sizeof h)) io_fail("cannot write", tmp);
    if (::fsync(fd) != 0) io_fail("cannot fsync", tmp);
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  ::close(fd);
  if (::rename(tmp.c_str(), path.c_str()) != 0) io_fail("cannot rename into", path);
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}
}  // namespace

std::string write_checkpoint(const std::string& dir, int64_t update, const Blobs& blobs, int keep) {
  const std::string path = dir + "/" + checkpoint_name(update);
  write_blob_file(dir, path, blobs);
  const auto all = list_checkpoints(dir);
  for (size_t i = static_cast<size_t>(std::max(keep, 1)); i < all.size(); ++i) fs::remove(all[i]);
  return path;
}

Blobs read_checkpoint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CheckpointError("cannot open checkpoint " + path);
  Header h{};
  in.read(reinterpret_cast<char*>(&h), sizeof h);
  if (!in || std::memcmp(h.magic, kMagic, 8) != 0) throw CheckpointError(path + ": not an rcac checkpoint (bad magic)");
  if (h.version != kCheckpointVersion)
    throw CheckpointError(path + ": checkpoint layout version " + std::to_string(h.version) + ", this build reads " +
                          std::to_string(kCheckpointVersion));
  // The size of the file opened, not of the path: a checkpoint pruned or set aside by another process while this one
  // reads it is then read whole or refused as a CheckpointError (a skipped checkpoint), never a filesystem_error.
  in.seekg(0, std::ios::end);
  const std::streamoff end = in.tellg();
  in.seekg(static_cast<std::streamoff>(sizeof h));
  if (end < 0 || !in) throw CheckpointError(path + ": cannot read its size");
  const uint64_t file_bytes = static_cast<uint64_t>(end);
  if (file_bytes != sizeof h + h.payload_bytes)
    throw CheckpointError(path + ": truncated or padded (" + std::to_string(file_bytes) + " bytes, header says " +
                          std::to_string(sizeof h + h.payload_bytes) + ")");
  std::string payload(h.payload_bytes, '\0');
  in.read(payload.data(), static_cast<std::streamsize>(payload.size()));
  if (!in) throw CheckpointError(path + ": cannot read the payload");
  const uint64_t sum = nn::fnv1a(payload.data(), payload.size());
  if (sum != h.checksum) throw CheckpointError(path + ": checksum mismatch (the file is corrupt)");
  Blobs out;
  size_t at = 0;
  auto take = [&](void* dst, size_t n) {
    if (at + n > payload.size()) throw CheckpointError(path + ": malformed entry table");
    std::memcpy(dst, payload.data() + at, n);
    at += n;
  };
  uint64_t count = 0;
  take(&count, 8);
  for (uint64_t i = 0; i < count; ++i) {
    uint32_t nl = 0;
    uint64_t dl = 0;
    take(&nl, 4);
    std::string name(nl, '\0');
    take(name.data(), nl);
    take(&dl, 8);
    if (at + dl > payload.size()) throw CheckpointError(path + ": malformed entry '" + name + "'");
    out[name] = payload.substr(at, dl);
    at += dl;
  }
  return out;
}

std::vector<std::string> list_checkpoints(const std::string& dir) {
  std::vector<std::string> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.rfind("ckpt-", 0) == 0 && e.path().extension() == ".rcac") out.push_back(e.path().string());
  }
  std::sort(out.rbegin(), out.rend());  // zero-padded update numbers: newest first
  return out;
}

int64_t checkpoint_update(const std::string& path) {
  const std::string n = fs::path(path).filename().string();
  if (n.rfind("ckpt-", 0) != 0 || n.size() < 11 || n.substr(n.size() - 5) != ".rcac") return -1;
  try {
    return std::stoll(n.substr(5, n.size() - 10));
  } catch (const std::exception&) {
    return -1;
  }
}

std::vector<int64_t> intact_checkpoint_updates(const std::string& dir) {
  std::vector<int64_t> out;
  for (const auto& p : list_checkpoints(dir)) {
    try {
      (void)read_checkpoint(p);
      if (const int64_t u = checkpoint_update(p); u >= 0) out.push_back(u);
    } catch (const CheckpointError&) {
    }
  }
  return out;
}

int64_t common_checkpoint(const std::vector<int64_t>& mine, const std::function<int64_t(int64_t)>& min_over_ranks) {
  // The largest of mine ≤ c, -1 if none.
  auto at_most = [&](int64_t c) {
    int64_t best = -1;
    for (int64_t u : mine)
      if (u <= c) best = std::max(best, u);
    return best;
  };
  int64_t c = min_over_ranks(at_most(INT64_MAX));
  for (;;) {  // the same number of steps on every rank: c is the same everywhere after each collective
    if (c < 0) return -1;
    const int64_t next = min_over_ranks(at_most(c));
    if (next == c) return c;
    c = next;
  }
}

int set_aside_newer_checkpoints(const std::string& dir, int64_t update) {
  std::vector<std::pair<std::string, int64_t>> newer;
  for (const auto& p : list_checkpoints(dir))
    if (const int64_t u = checkpoint_update(p); u > update) newer.emplace_back(p, u);
  if (newer.empty()) return 0;
  // One generation kept: the files an earlier set-aside left (GBs at full size) go first, so a second set-aside of
  // the same update never lands on them.
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".abandoned" && e.is_regular_file()) {
      std::error_code rm;
      fs::remove(e.path(), rm);
      if (rm) throw CheckpointError("cannot remove the earlier set-aside " + e.path().string() + ": " + rm.message());
    }
  auto aside = [&](const std::string& from) {
    std::error_code mv;
    fs::rename(from, from + ".abandoned", mv);
    // A newer checkpoint left in place would be taken for the run's newest by the next resume: never go on.
    if (mv) throw CheckpointError("cannot set " + from + " aside (" + mv.message() + "): move it out of " + dir +
                                  " and resume again");
  };
  for (const auto& [p, u] : newer) {
    const std::string replay = (fs::path(dir) / replay_file_name(u)).string();
    if (fs::exists(replay)) aside(replay);
    aside(p);
  }
  return static_cast<int>(newer.size());
}

int remove_unfinished_writes(const std::string& dir) {
  int n = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("ckpt-", 0) == 0 && e.path().extension() == ".tmp") {
      std::error_code rm;
      if (fs::remove(e.path(), rm)) ++n;
    }
  }
  return n;
}

std::optional<std::string> newest_good_checkpoint(const std::string& dir, std::vector<std::string>* skipped,
                                                  int64_t at_most) {
  for (const auto& p : list_checkpoints(dir)) {
    if (at_most >= 0 && checkpoint_update(p) > at_most) {
      if (skipped) skipped->push_back(p + ": newer than update " + std::to_string(at_most) + ", the newest every rank holds");
      continue;
    }
    try {
      (void)read_checkpoint(p);
      return p;
    } catch (const CheckpointError& e) {
      if (skipped) skipped->push_back(e.what());
    }
  }
  return std::nullopt;
}

std::string replay_file_name(int64_t update) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "ckpt-%012lld.replay", static_cast<long long>(update));
  return buf;
}

void write_replay_file(const std::string& dir, int64_t update, std::string content) {
  Blobs b;
  b["replay"] = std::move(content);
  write_blob_file(dir, dir + "/" + replay_file_name(update), b);
}

void prune_replay_files(const std::string& dir, int64_t keep_update) {
  if (!fs::is_directory(dir)) return;
  const std::string keep = replay_file_name(keep_update);
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.rfind("ckpt-", 0) == 0 && e.path().extension() == ".replay" && n != keep) fs::remove(e.path());
  }
}

std::string write_checkpoint_and_replay(const std::string& dir, int64_t update, const Blobs& blobs, int keep,
                                        const ipc::Replay* replay) {
  if (replay) {
    std::string content;
    replay->copy_out(content);
    write_replay_file(dir, update, std::move(content));
  }
  const std::string path = write_checkpoint(dir, update, blobs, keep);
  prune_replay_files(dir, update);
  return path;
}

std::string load_replay(const ResumePoint& rp, const std::string& blob, std::string* why) {
  if (auto it = rp.blobs.find(blob); it != rp.blobs.end()) return it->second;  // a run older than replay files
  const fs::path ckpt(rp.path);
  const std::string stem = ckpt.stem().string();  // ckpt-<update>
  const fs::path file = ckpt.parent_path() / (stem + ".replay");
  if (!fs::exists(file)) {
    if (why) *why = "no replay contents were saved with " + rp.path + " (checkpoint_replay: false, or removed)";
    return {};
  }
  try {
    Blobs b = read_checkpoint(file.string());
    return std::move(b.at("replay"));
  } catch (const std::exception& e) {
    if (why) *why = std::string("the replay saved with the checkpoint is unusable: ") + e.what();
    return {};
  }
}

ResumePoint load_resume_point(const std::string& dir, const TrainConfig& now, int64_t at_most) {
  ResumePoint r;
  // A checkpoint or replay file whose write a crash cut short (ckpt-*.tmp, never renamed into place): the folder's
  // lock says no other process is writing it now.
  if (const int left = remove_unfinished_writes(dir); left > 0)
    r.skipped.push_back(std::to_string(left) + " unfinished checkpoint write(s) (ckpt-*.tmp) removed");
  const auto path = newest_good_checkpoint(dir, &r.skipped, at_most);
  if (!path) {
    std::string why;
    for (const auto& s : r.skipped) why += "\n  " + s;
    throw CheckpointError("no intact checkpoint in " + dir + " to resume from" + why);
  }
  r.path = *path;
  r.blobs = read_checkpoint(r.path);
  // A key the checkpoint's config does not name (added to rcac after it was written) keeps today's value.
  TrainConfig saved = now;
  apply_yaml_text(saved, get_blob(r.blobs, "config"), r.path + " (config)", false);
  const auto conflicts = resume_conflicts(saved, now);
  if (!conflicts.empty()) {
    std::string all;
    for (const auto& k : conflicts) all += "\n  " + k;
    throw ConfigError("cannot resume " + r.path + ": the config differs in keys that define the run:" + all);
  }
  return r;
}

}  // namespace rcac::learner
