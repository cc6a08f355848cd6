// inspect_view.h — rcac-inspect's view of a live run: attaches read-only to its control, replay and gallery
// segments, takes snapshots of every counter (two snapshots give the rates), and renders them as text or JSON.
// Never writes to a segment and never claims a process slot: attaching or detaching cannot disturb the run.
#pragma once

#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <vector>

#include "ipc/control.h"
#include "ipc/replay.h"
#include "ipc/weight_board.h"

namespace rcac::tools {

// Throws std::runtime_error with a message for people (no such run, a stale or foreign segment, another layout).
class RunView {
 public:
  explicit RunView(const std::string& run_id);
  // One snapshot of everything; rates are taken against the previous call's snapshot (none on the first call).
  nlohmann::json snapshot();
  const std::string& run_id() const { return run_id_; }
  ipc::Replay& replay() { return *replay_; }
  ipc::WeightBoard* gallery() { return gallery_.get(); }
  const ipc::ControlBlock& block() const { return control_->block(); }

 private:
  std::string run_id_;
  std::unique_ptr<ipc::Control> control_;
  std::unique_ptr<ipc::Replay> replay_;
  std::unique_ptr<ipc::WeightBoard> gallery_;
  nlohmann::json last_;
  double last_t_ = 0;
};

// One line per live run: id, state, task, mode, env steps, launcher pid, run directory (or why it is not live).
std::vector<std::string> describe_runs();
// The live run whose control block names `dir` (a run folder, the natural first argument) as its directory; throws
// std::runtime_error naming the folder where none does (a finished run, or one made by rcac-train, has no
// control block).
std::string run_id_of_directory(const std::string& dir);
std::string render_text(const nlohmann::json& snap);
// The diagnostics part of render_text from the latest diagnostics.csv row (null or no coverage: nothing); π_cure's
// columns are a dash where π_cure took no transition.
std::string render_diagnostics(const nlohmann::json& row);

}  // namespace rcac::tools
