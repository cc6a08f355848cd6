// segment.cpp — creation, verification and removal of the named segments. All checks compare the whole header
// and report the first field that differs with both values.
#include "ipc/segment.h"

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <boost/interprocess/mapped_region.hpp>
#include <boost/interprocess/shared_memory_object.hpp>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

namespace rcac::ipc {

namespace bip = boost::interprocess;

const char* to_string(SegmentKind k) {
  switch (k) {
    case SegmentKind::kControl: return "control";
    case SegmentKind::kReplay: return "replay";
    case SegmentKind::kWeights: return "weights";
    case SegmentKind::kGallery: return "gallery";
  }
  return "unknown";
}

struct Segment::Impl {
  bip::shared_memory_object shm;
  bip::mapped_region region;
};

uint64_t process_start_ticks(int64_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(in, line)) return 0;
  const auto close = line.rfind(')');  // the command name may hold spaces; fields resume after ')'
  if (close == std::string::npos) return 0;
  std::istringstream rest(line.substr(close + 2));
  std::string field;
  for (int i = 3; i <= 22 && rest >> field; ++i) {
    // A zombie (exited, not yet reaped: a container without an init that reaps, a parent that is itself ending)
    // holds no mapping any more: its segments are as stale as a vanished process's.
    if (i == 3 && (field == "Z" || field == "X")) return 0;
    if (i == 22) return std::stoull(field);
  }
  return 0;
}

bool process_alive(int64_t pid, uint64_t start_ticks) {
  if (pid <= 0) return false;
  if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) return false;
  const uint64_t now = process_start_ticks(pid);
  return now != 0 && (start_ticks == 0 || now == start_ticks);
}

namespace {
void check_run_id(const std::string& id) {
  if (id.empty() || id.size() > 40 ||
      id.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") != std::string::npos)
    throw SegmentError(SegmentError::Code::kInvalidName,
                       "run id '" + id + "' must be 1-40 characters of letters, digits, '_' or '-'");
}
std::string describe_creator(const SegmentHeader& h) {
  return "created by pid " + std::to_string(h.creator_pid);
}
}  // namespace

std::string Segment::name(const std::string& run_id, SegmentKind kind) {
  check_run_id(run_id);
  return "rcac." + run_id + "." + to_string(kind);
}

Segment::Segment(std::unique_ptr<Impl> impl, void* base, size_t size, std::string name)
    : impl_(std::move(impl)), base_(base), size_(size), name_(std::move(name)) {}
Segment::Segment(Segment&&) noexcept = default;
Segment& Segment::operator=(Segment&&) noexcept = default;
Segment::~Segment() = default;

bool Segment::creator_alive() const { return process_alive(header().creator_pid, header().creator_start_ticks); }

void Segment::mark_ready() {
  reinterpret_cast<SegmentHeader*>(base_)->ready.store(1, std::memory_order_release);
}

Segment Segment::create(const SegmentSpec& spec) {
  const std::string nm = name(spec.run_id, spec.kind);
  const size_t total = sizeof(SegmentHeader) + spec.payload_bytes;
  auto impl = std::make_unique<Impl>();
  try {
    bip::permissions perm;
    perm.set_permissions(0600);
    impl->shm = bip::shared_memory_object(bip::create_only, nm.c_str(), bip::read_write, perm);
  } catch (const bip::interprocess_exception& e) {
    if (e.get_error_code() == bip::already_exists_error) {
      try {
        Segment old = open_any(spec.run_id, spec.kind, Access::kReadOnly);
        if (!old.creator_alive())
          throw SegmentError(SegmentError::Code::kStale, "segment " + nm + " is stale: its creator (pid " +
                                                             std::to_string(old.header().creator_pid) +
                                                             ") is gone; remove it (rcac-inspect --clean " +
                                                             spec.run_id + ") and start again");
        throw SegmentError(SegmentError::Code::kAlreadyExists,
                           "segment " + nm + " already exists and its creator (pid " +
                               std::to_string(old.header().creator_pid) + ") is alive: run '" + spec.run_id +
                               "' is in use");
      } catch (const SegmentError& inner) {
        if (inner.code == SegmentError::Code::kBadMagic || inner.code == SegmentError::Code::kSize)
          throw SegmentError(SegmentError::Code::kStale, "segment " + nm + " exists but is not a valid rcac segment (" +
                                                             inner.what() + "); remove it and start again");
        throw;
      }
    }
    throw SegmentError(SegmentError::Code::kSystem, "cannot create " + nm + ": " + e.what());
  }
  ::fchmod(impl->shm.get_mapping_handle().handle, 0600);  // whatever the umask says
  impl->shm.truncate(static_cast<bip::offset_t>(total));
  impl->region = bip::mapped_region(impl->shm, bip::read_write);
  void* base = impl->region.get_address();
  std::memset(base, 0, total);
  auto* h = new (base) SegmentHeader{};
  std::memcpy(h->magic, kSegmentMagic, 8);
  h->layout_version = spec.layout_version;
  h->kind = static_cast<uint32_t>(spec.kind);
  h->total_bytes = total;
  h->record_sizes = spec.record_sizes;
  h->creator_pid = ::getpid();
  h->creator_start_ticks = process_start_ticks(::getpid());
  std::strncpy(h->run_id, spec.run_id.c_str(), sizeof(h->run_id) - 1);
  h->config_hash = spec.config_hash;
  return Segment(std::move(impl), base, total, nm);
}

Segment Segment::open_any(const std::string& run_id, SegmentKind kind, Access access) {
  const std::string nm = name(run_id, kind);
  auto impl = std::make_unique<Impl>();
  const auto mode = access == Access::kReadOnly ? bip::read_only : bip::read_write;
  try {
    impl->shm = bip::shared_memory_object(bip::open_only, nm.c_str(), mode);
  } catch (const bip::interprocess_exception& e) {
    if (e.get_error_code() == bip::not_found_error)
      throw SegmentError(SegmentError::Code::kNotFound, "no segment " + nm + " (is run '" + run_id + "' running?)");
    throw SegmentError(SegmentError::Code::kSystem, "cannot open " + nm + ": " + e.what());
  }
  // A segment may be in the middle of its creation (sized, zeroed, header written, then marked ready): wait for
  // that to finish — at most kSettleSeconds, and only while it can still finish — so an attacher starting right
  // after the creator sees the finished segment, not a half-made one.
  constexpr double kSettleSeconds = 10.0;
  const auto t0 = std::chrono::steady_clock::now();
  auto settling = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < kSettleSeconds;
  };
  bip::offset_t size = 0;
  impl->shm.get_size(size);
  while (static_cast<size_t>(size) < sizeof(SegmentHeader) && settling()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    impl->shm.get_size(size);
  }
  if (static_cast<size_t>(size) < sizeof(SegmentHeader))
    throw SegmentError(SegmentError::Code::kSize, "segment " + nm + " is smaller than a header");
  impl->region = bip::mapped_region(impl->shm, mode);
  void* base = impl->region.get_address();
  const auto* h = static_cast<const SegmentHeader*>(base);
  static constexpr char kZero[8] = {};
  for (;;) {
    if (h->ready.load(std::memory_order_acquire) == 1 || !settling()) break;
    const bool zero = std::memcmp(h->magic, kZero, 8) == 0, ours = std::memcmp(h->magic, kSegmentMagic, 8) == 0;
    if (!zero && !ours) break;  // a foreign file: say so at once
    if (ours && h->creator_pid != 0 && h->creator_start_ticks != 0 &&
        !process_alive(h->creator_pid, h->creator_start_ticks))
      break;  // its creator died before finishing it
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (std::memcmp(h->magic, kSegmentMagic, 8) != 0)
    throw SegmentError(SegmentError::Code::kBadMagic, "segment " + nm + " is not an rcac segment (bad magic)");
  if (h->total_bytes != static_cast<size_t>(size))
    throw SegmentError(SegmentError::Code::kSize, "segment " + nm + " holds " + std::to_string(size) +
                                                      " bytes, its header says " + std::to_string(h->total_bytes));
  return Segment(std::move(impl), base, static_cast<size_t>(size), nm);
}

Segment Segment::attach(const SegmentSpec& e, Access access) {
  Segment s = open_any(e.run_id, e.kind, access);
  const SegmentHeader& h = s.header();
  const std::string& nm = s.name_;
  auto fail = [&](SegmentError::Code c, const std::string& what, auto have, auto want) {
    std::ostringstream o;
    o << "segment " << nm << ": " << what << " is " << have << ", expected " << want << " (" << describe_creator(h)
      << ")";
    throw SegmentError(c, o.str());
  };
  if (h.kind != static_cast<uint32_t>(e.kind)) fail(SegmentError::Code::kKind, "kind", h.kind, static_cast<uint32_t>(e.kind));
  if (h.layout_version != e.layout_version)
    fail(SegmentError::Code::kLayoutVersion, "layout version", h.layout_version, e.layout_version);
  if (std::string(h.run_id) != e.run_id) fail(SegmentError::Code::kRunId, "run id", std::string(h.run_id), e.run_id);
  for (size_t i = 0; i < e.record_sizes.size(); ++i)
    if (h.record_sizes[i] != e.record_sizes[i])
      fail(SegmentError::Code::kRecordSize, "record size " + std::to_string(i), h.record_sizes[i], e.record_sizes[i]);
  if (h.config_hash != e.config_hash) fail(SegmentError::Code::kConfigHash, "config hash", h.config_hash, e.config_hash);
  if (h.total_bytes != sizeof(SegmentHeader) + e.payload_bytes)
    fail(SegmentError::Code::kSize, "size", h.total_bytes, sizeof(SegmentHeader) + e.payload_bytes);
  if (!s.creator_alive())
    throw SegmentError(SegmentError::Code::kStale, "segment " + nm + " is stale: its creator (pid " +
                                                       std::to_string(h.creator_pid) + ") is gone");
  if (h.ready.load(std::memory_order_acquire) != 1)
    throw SegmentError(SegmentError::Code::kNotReady, "segment " + nm + " is not initialised yet");
  return s;
}

bool Segment::remove(const std::string& run_id, SegmentKind kind) {
  return bip::shared_memory_object::remove(name(run_id, kind).c_str());
}

std::vector<std::string> list_runs() {
  std::set<std::string> runs;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev/shm", ec)) {
    const std::string f = entry.path().filename().string();
    if (f.rfind("rcac.", 0) != 0) continue;
    const auto dot = f.rfind('.');
    if (dot > 5) runs.insert(f.substr(5, dot - 5));
  }
  return {runs.begin(), runs.end()};
}

std::vector<StaleSegment> find_stale_segments(const std::string& prefix, bool exact) {
  std::vector<StaleSegment> stale;
  for (const auto& run : list_runs()) {
    if (exact ? run != prefix : run.rfind(prefix, 0) != 0) continue;
    for (SegmentKind kind : kAllSegmentKinds) {
      try {
        Segment seg = Segment::open_any(run, kind, Access::kReadOnly);
        if (!seg.creator_alive()) stale.push_back({run, kind, seg.header().creator_pid});
      } catch (const SegmentError&) {
        // absent, or not ours to judge
      }
    }
  }
  return stale;
}

std::vector<StaleSegment> remove_stale_segments(const std::string& prefix, bool exact) {
  std::vector<StaleSegment> removed;
  for (const auto& s : find_stale_segments(prefix, exact))
    if (Segment::remove(s.run_id, s.kind)) removed.push_back(s);
  return removed;
}

std::vector<StaleSegment> remove_stale_segments_of_run(const std::string& run) {
  std::vector<StaleSegment> removed;
  for (const auto& s : find_stale_segments(run, false)) {
    const std::string rest = s.run_id.substr(run.size());
    const bool rank_of_it = rest.size() > 2 && rest.compare(0, 2, "-r") == 0 &&
                            rest.find_first_not_of("0123456789", 2) == std::string::npos;
    if ((rest.empty() || rank_of_it) && Segment::remove(s.run_id, s.kind)) removed.push_back(s);
  }
  return removed;
}

}  // namespace rcac::ipc
