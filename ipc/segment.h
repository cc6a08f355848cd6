// segment.h — one named shared-memory segment of a run (Boost.Interprocess shared_memory_object + mapped_region,
// never managed_shared_memory), mode 0600, starting with a SegmentHeader. attach() checks every header field and
// throws a SegmentError whose code and message name what differs; a segment whose creator died is Stale.
// Setup code: it throws. It never lives on a hot path and never locks anything in shared memory.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace rcac::ipc {

inline constexpr char kSegmentMagic[8] = {'R', 'C', 'A', 'C', 'S', 'H', 'M', '1'};

enum class SegmentKind : uint32_t { kControl = 1, kReplay = 2, kWeights = 3, kGallery = 4 };
inline constexpr SegmentKind kAllSegmentKinds[] = {SegmentKind::kControl, SegmentKind::kReplay, SegmentKind::kWeights,
                                                   SegmentKind::kGallery};
const char* to_string(SegmentKind k);

struct alignas(64) SegmentHeader {
  char magic[8];
  uint32_t layout_version;
  uint32_t kind;
  uint64_t total_bytes;
  std::array<uint64_t, 6> record_sizes;  // kind-specific sizes (slot bytes, frame bytes, …), checked on attach
  int64_t creator_pid;
  uint64_t creator_start_ticks;  // /proc/<pid>/stat field 22: tells a live creator from a reused pid
  char run_id[48];
  uint64_t config_hash;
  std::atomic<uint32_t> ready;  // 1 once the creator has initialised the payload (release)
};
static_assert(sizeof(SegmentHeader) % 64 == 0);
static_assert(std::atomic<uint32_t>::is_always_lock_free);

struct SegmentSpec {
  std::string run_id;
  SegmentKind kind = SegmentKind::kControl;
  uint32_t layout_version = 1;
  uint64_t config_hash = 0;
  std::array<uint64_t, 6> record_sizes{};
  uint64_t payload_bytes = 0;  // bytes after the header
};

struct SegmentError : std::runtime_error {
  enum class Code { kNotFound, kAlreadyExists, kStale, kBadMagic, kLayoutVersion, kKind, kRecordSize, kRunId,
                    kConfigHash, kSize, kNotReady, kInvalidName, kSystem };
  SegmentError(Code c, const std::string& what) : std::runtime_error(what), code(c) {}
  Code code;
};

enum class Access { kReadWrite, kReadOnly };

class Segment {
 public:
  // Creates the segment (mode 0600), zeroes it and writes the header (ready = 0: call mark_ready() once the
  // payload is initialised). An existing segment is AlreadyExists (live creator) or Stale (dead creator).
  static Segment create(const SegmentSpec& spec);
  // Opens and verifies the segment against `expected`.
  static Segment attach(const SegmentSpec& expected, Access access);
  // Opens without knowing the layout (inspectors, stale checks): verifies the magic only.
  static Segment open_any(const std::string& run_id, SegmentKind kind, Access access);
  static bool remove(const std::string& run_id, SegmentKind kind);  // true if it existed
  static std::string name(const std::string& run_id, SegmentKind kind);

  Segment(Segment&&) noexcept;
  Segment& operator=(Segment&&) noexcept;
  ~Segment();

  const SegmentHeader& header() const { return *reinterpret_cast<const SegmentHeader*>(base_); }
  void* payload() { return static_cast<char*>(base_) + sizeof(SegmentHeader); }
  const void* payload() const { return static_cast<const char*>(base_) + sizeof(SegmentHeader); }
  size_t payload_bytes() const { return size_ - sizeof(SegmentHeader); }
  bool creator_alive() const;
  void mark_ready();
  const std::string& segment_name() const { return name_; }

 private:
  struct Impl;
  Segment(std::unique_ptr<Impl> impl, void* base, size_t size, std::string name);
  std::unique_ptr<Impl> impl_;
  void* base_ = nullptr;
  size_t size_ = 0;
  std::string name_;
};

// Process helpers shared by the liveness checks.
uint64_t process_start_ticks(int64_t pid);  // 0 if the process does not exist or is a zombie
bool process_alive(int64_t pid, uint64_t start_ticks);

// Runs with at least one rcac segment in /dev/shm (for rcac-inspect --list and stale clean-up).
std::vector<std::string> list_runs();

// Segments whose creator process has died (a crashed launcher or rcac-train), for the clean-up at start.
struct StaleSegment {
  std::string run_id;
  SegmentKind kind;
  int64_t creator_pid;
};
// Removes every stale rcac segment of the runs whose id starts with `prefix` ("" = all runs; exact: only the run
// named `prefix`) and returns them. Segments of live creators and files that are not rcac segments are left alone.
std::vector<StaleSegment> remove_stale_segments(const std::string& prefix = "", bool exact = false);
// The stale segments there are, removing nothing.
std::vector<StaleSegment> find_stale_segments(const std::string& prefix = "", bool exact = false);
// Removes the stale segments of one run directory's run, whatever rank made them: the run named `run` (run_id_for
// of the directory) and its ranks' `run`-r<k> (a scheduler that killed a job leaves every node's segments, and the
// next launch on a node may be another rank's). Another run whose id merely starts with `run` is left alone.
std::vector<StaleSegment> remove_stale_segments_of_run(const std::string& run);

}  // namespace rcac::ipc
