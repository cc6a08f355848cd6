// checkpoint.h — checkpoint files: header (magic "RCACCKPT", layout version, payload size, FNV-1a checksum of the
// payload) and named blobs. Written to a temporary file, fsynced, renamed into place and the directory fsynced,
// so a crash leaves either the old set or the new file, never a half file under a checkpoint's name. Reading
// verifies everything before returning anything; a corrupt file is refused with a message saying what is wrong.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/config.h"
#include "ipc/replay.h"
#include "learner/blob_io.h"

namespace rcac::learner {

inline constexpr uint32_t kCheckpointVersion = 1;

struct CheckpointError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string checkpoint_name(int64_t update);  // ckpt-000000012345.rcac
// Writes <dir>/checkpoint_name(update) atomically and then removes all but the newest `keep` checkpoints.
// Returns the path. Throws CheckpointError on an I/O failure (the previous checkpoints stay).
std::string write_checkpoint(const std::string& dir, int64_t update, const Blobs& blobs, int keep);
Blobs read_checkpoint(const std::string& path);  // throws CheckpointError
// Checkpoint files of dir, newest first.
std::vector<std::string> list_checkpoints(const std::string& dir);
// The newest checkpoint that reads back intact, of an update ≤ at_most where at_most ≥ 0; `skipped` gets one line
// per newer file refused (and why).
std::optional<std::string> newest_good_checkpoint(const std::string& dir, std::vector<std::string>* skipped,
                                                  int64_t at_most = -1);
int64_t checkpoint_update(const std::string& path);  // from its name (ckpt-<update>.rcac); -1 if not one
// The updates of dir's checkpoints that read back intact, newest first (each file is read whole).
std::vector<int64_t> intact_checkpoint_updates(const std::string& dir);
// A run over several ranks resumes from the newest update every rank holds an intact checkpoint of (a rank killed
// between two ranks' checkpoints leaves them one apart): -1 if there is none. `mine` is this rank's
// (intact_checkpoint_updates), `min_over_ranks` a collective giving the smallest of every rank's value. Every rank
// makes the same calls: each step lowers the candidate to the largest update ≤ it that every rank has, and it ends
// when no rank lowers it further.
int64_t common_checkpoint(const std::vector<int64_t>& mine, const std::function<int64_t(int64_t)>& min_over_ranks);
// A resume from update `update` abandons this rank's newer checkpoints (a timeline the other ranks never reached):
// they are renamed to <name>.abandoned, with their replay files, so that neither a later resume nor the pruning of
// the newest `keep` ever takes them for the run's newest. One generation is kept: the .abandoned files of an earlier
// set-aside are removed first. Returns how many checkpoints were set aside; throws CheckpointError where a file
// cannot be renamed or an older one removed (a newer checkpoint left in place must never be resumed from).
int set_aside_newer_checkpoints(const std::string& dir, int64_t update);
// Removes the ckpt-*.tmp files of writes a crash cut short (never renamed into place); how many. Called by
// load_resume_point, under the run folder's lock.
int remove_unfinished_writes(const std::string& dir);

// The replay's contents saved with checkpoint `update` (checkpoint_replay: true), in their own file beside it,
// ckpt-<update>.replay, of the same format (one blob, "replay"). Written before the checkpoint itself; once the
// checkpoint is written, prune_replay_files removes every other update's, so a run keeps one replay on disk.
std::string replay_file_name(int64_t update);
void write_replay_file(const std::string& dir, int64_t update, std::string content);  // throws CheckpointError
void prune_replay_files(const std::string& dir, int64_t keep_update);
// A checkpoint and, with `replay` (null: none), the replay beside it, in the order that keeps every checkpoint's
// replay readable across a crash: the replay file, the checkpoint (the newest `keep` kept), then every other
// update's replay file removed. The replay may be written to meanwhile (Replay::copy_out). Returns the
// checkpoint's path; throws CheckpointError.
std::string write_checkpoint_and_replay(const std::string& dir, int64_t update, const Blobs& blobs, int keep,
                                        const ipc::Replay* replay);

// What a resume starts from: the newest intact checkpoint of dir whose saved config agrees with `now` on every
// key that defines the run. Throws CheckpointError if none is intact, ConfigError listing every conflicting key.
struct ResumePoint {
  std::string path;
  Blobs blobs;
  std::vector<std::string> skipped;  // newer files refused, one reason each
};
// at_most ≥ 0: the newest such checkpoint of an update ≤ at_most (common_checkpoint's).
ResumePoint load_resume_point(const std::string& dir, const TrainConfig& now, int64_t at_most = -1);
// The replay contents saved with rp's checkpoint: the checkpoint's own blob named `blob` (runs made before replay
// files) or its replay file. Empty, with the reason in *why, when there is none or it does not read back intact.
std::string load_replay(const ResumePoint& rp, const std::string& blob, std::string* why);

}  // namespace rcac::learner
