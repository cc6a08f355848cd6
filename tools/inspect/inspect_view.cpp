// inspect_view.cpp — read-only snapshots of a run's segments and their text rendering.
#include "tools/inspect/inspect_view.h"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "common/eval_csv.h"
#include "ipc/limiter.h"
#include "ipc/run_id.h"
#include "ipc/segment.h"

namespace rcac::tools {

using nlohmann::json;

namespace {
double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

std::string field(const char* s, size_t n) { return std::string(s, strnlen(s, n)); }

std::string live_runs_text() {
  std::string all;
  for (const auto& r : ipc::list_runs()) all += (all.empty() ? "" : ", ") + r;
  return all.empty() ? "none" : all;
}

// Turns the segment layer's errors into what a user of the inspector needs to know.
[[noreturn]] void explain(const std::string& run_id, const ipc::SegmentError& e) {
  using C = ipc::SegmentError::Code;
  switch (e.code) {
    case C::kNotFound:
      throw std::runtime_error("no live run '" + run_id + "' (a finished run leaves no segments; live runs: " +
                               live_runs_text() + ")");
    case C::kBadMagic:
      throw std::runtime_error("'" + run_id + "' is not an rcac run: " + std::string(e.what()));
    case C::kLayoutVersion:
      throw std::runtime_error("run '" + run_id + "' was made by another rcac version: " + std::string(e.what()));
    default:
      throw std::runtime_error("cannot attach to run '" + run_id + "': " + std::string(e.what()));
  }
}

double ratio_or_zero(double a, double b) { return b > 0 ? a / b : 0.0; }

std::string fmt_hash(uint64_t h) {
  if (h == 0) return "off";  // sync_check_every: 0 — no state check, so no hash
  char b[24];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}
}  // namespace

RunView::RunView(const std::string& run_id) : run_id_(run_id) {
  try {
    {
      ipc::Segment probe = ipc::Segment::open_any(run_id, ipc::SegmentKind::kControl, ipc::Access::kReadOnly);
      if (!probe.creator_alive())
        throw std::runtime_error("run '" + run_id + "' is not live: its launcher (pid " +
                                 std::to_string(probe.header().creator_pid) +
                                 ") is gone; the next rcac-launch removes its stale segments");
    }
    control_ = std::make_unique<ipc::Control>(ipc::Control::attach_any(run_id, ipc::Access::kReadOnly));
    replay_ = std::make_unique<ipc::Replay>(ipc::Replay::attach_any(run_id, 0, ipc::Access::kReadOnly));
  } catch (const ipc::SegmentError& e) {
    explain(run_id, e);
  }
  try {
    gallery_ = std::make_unique<ipc::WeightBoard>(
        ipc::WeightBoard::attach_any(run_id, ipc::SegmentKind::kGallery, ipc::Access::kReadOnly));
  } catch (const ipc::SegmentError&) {
    // state runs have no gallery
  }
}

json RunView::snapshot() {
  const ipc::ControlBlock& b = control_->block();
  const double t = now_s();
  const uint64_t now_ns = ipc::monotonic_ns();
  json s;
  s["run_id"] = run_id_;
  s["task"] = field(b.task, sizeof b.task);
  s["mode"] = field(b.mode, sizeof b.mode);
  s["run_dir"] = field(b.run_dir, sizeof b.run_dir);
  s["state"] = ipc::to_string(static_cast<ipc::RunState>(b.run_state.load(std::memory_order_acquire)));
  s["stop_requested"] = b.stop_requested.load() != 0;
  s["launcher_pid"] = b.launcher_pid.load();
  const uint64_t steps = b.agent_steps.load(std::memory_order_acquire), updates = b.updates.load(std::memory_order_acquire);
  s["agent_steps"] = steps;
  s["env_steps"] = steps * b.action_repeat;
  s["target_env_steps"] = b.target_agent_steps * b.action_repeat;
  s["updates"] = updates;
  // A run over several ranks (mpirun rcac-launch): this node's rank, the run's counts, and the ranks table the
  // learners gather every few seconds.
  s["rank"] = b.rank, s["num_ranks"] = std::max<uint64_t>(1, b.ranks);
  s["run_env_steps"] = control_->run_agent_steps() * b.action_repeat;
  s["run_target_env_steps"] = b.target_agent_steps * std::max<uint64_t>(1, b.ranks) * b.action_repeat;
  uint64_t gathered_ns = 0;
  json ranks = json::array();
  for (const ipc::RankRow& r : control_->ranks(&gathered_ns))
    ranks.push_back({{"rank", r.rank}, {"host", field(r.host, sizeof r.host)}, {"pid", r.pid}, {"updates", r.updates},
                     {"agent_steps", r.agent_steps}, {"agent_steps_per_s", r.agent_steps_per_s},
                     {"param_hash", fmt_hash(r.param_hash)},
                     {"heartbeat_s", now_ns > gathered_ns ? static_cast<double>(now_ns - gathered_ns) * 1e-9 : 0.0}});
  s["ranks"] = ranks;
  s["limiter"] = {{"ratio", b.ratio}, {"init_steps", b.init_steps}, {"slack", b.slack}, {"origin_steps", b.origin_steps},
                  {"origin_updates", b.origin_updates}, {"refill_steps", b.refill_steps}};
  const ipc::SchedulePhase ph = ipc::schedule_phase(b, b.agent_steps.load(), updates);
  s["schedule"] = {{"phase", ipc::phase_name(ph)}, {"done", ph.done}, {"total", ph.total}};
  // The replay ratio achieved after the burst: updates per agent step since learning began.
  const double learn_steps = static_cast<double>(steps) - static_cast<double>(b.origin_steps + b.refill_steps);
  const double learn_updates = static_cast<double>(updates) - static_cast<double>(b.origin_updates + b.burst_updates);
  s["replay_ratio_achieved"] = learn_steps > 0 && learn_updates > 0 ? learn_updates / learn_steps : 0.0;
  const ipc::LearnerStats& L = b.learner;
  const uint64_t published = L.published_version.load();
  s["learner"] = {{"critic_loss", L.critic_loss.load()},     {"actor_loss", L.actor_loss.load()},
                  {"alpha_loss", L.alpha_loss.load()},       {"rae_loss", L.rae_loss.load()},
                  {"cure_critic_loss", L.cure_critic_loss.load()}, {"cure_actor_loss", L.cure_actor_loss.load()},
                  {"alpha", L.alpha.load()},                 {"alpha_cure", L.alpha_cure.load()},
                  {"rcure_mean", L.rcure_mean.load()},       {"rcure_max", L.rcure_max.load()},
                  {"q_mean", L.q_mean.load()},               {"update_ms", L.update_ms.load()},
                  {"published_version", published},          {"sample_retries", L.sample_retries.load()},
                  {"checksum_failures", L.checksum_failures.load()}};
  json procs = json::array();
  uint64_t oldest = published;
  for (int i = 0; i < ipc::kMaxProcesses; ++i) {
    const ipc::ProcessSlot& p = b.procs[i];
    const int64_t pid = p.pid.load(std::memory_order_acquire);
    if (pid == 0) continue;
    const auto role = static_cast<ipc::Role>(p.role.load());
    const uint64_t hb = p.heartbeat_ns.load(std::memory_order_acquire);
    json j = {{"slot", i},
              {"role", ipc::to_string(role)},
              {"pid", pid},
              {"status", ipc::to_string(static_cast<ipc::ProcStatus>(p.status.load()))},
              {"heartbeat_age_s", hb && now_ns > hb ? static_cast<double>(now_ns - hb) / 1e9 : 0.0},
              {"steps", p.steps.load()},
              {"episodes", p.episodes.load()},
              {"last_return", p.last_return.load()},
              {"rate", p.rate.load()},
              {"weight_version", p.weight_version.load()}};
    if (role == ipc::Role::kActor) {
      j["lane"] = p.lane.load(), j["seed"] = p.seed.load(), j["restarts"] = p.restarts.load();
      j["curious_share"] = p.curious_share.load();
      if (p.weight_version.load() > 0) oldest = std::min<uint64_t>(oldest, p.weight_version.load());
    }
    procs.push_back(j);
  }
  s["processes"] = procs;
  s["policy_lag_versions"] = published - oldest;
  const ipc::ReplayHeader& rh = replay_->header();
  json lanes = json::array();
  for (uint32_t l = 0; l < rh.lanes; ++l) {
    const ipc::LaneHeader& h = replay_->lane(l);
    const uint64_t committed = h.committed.load(std::memory_order_acquire);
    lanes.push_back({{"lane", l},
                     {"committed", committed},
                     {"fill", static_cast<double>(std::min(committed, rh.slots_per_lane)) / static_cast<double>(rh.slots_per_lane)},
                     {"slots", rh.slots_per_lane},
                     {"episodes", h.episodes.load()},
                     {"writer_pid", h.writer_pid.load()},
                     {"torn_restarts", h.torn_restarts.load()}});
  }
  s["lanes"] = lanes;
  json evals = json::array();
  for (const auto& e : control_->evals()) {
    json r = json::array();
    for (uint64_t k = 0; k < e.episodes && k < ipc::kEvalEpisodes; ++k) r.push_back(e.returns[k]);
    evals.push_back({{"env_steps", e.env_steps}, {"mean", e.mean}, {"std", e.std}, {"min", e.min}, {"max", e.max},
                     {"returns", r}});
  }
  s["evaluations"] = evals;
  // The learner's latest curiosity diagnostics row (pixel runs; written to the run directory at every evaluation).
  json diag = nullptr;
  for (const auto& [name, v] : last_csv_row(field(b.run_dir, sizeof b.run_dir) + "/diagnostics.csv")) diag[name] = v;
  s["diagnostics"] = diag;
  // Rates against the previous snapshot.
  json rates = {{"agent_steps_per_s", 0.0}, {"updates_per_s", 0.0}, {"interval_s", 0.0}};
  if (!last_.is_null()) {
    const double dt = t - last_t_;
    rates["interval_s"] = dt;
    rates["agent_steps_per_s"] = ratio_or_zero(static_cast<double>(steps - last_["agent_steps"].get<uint64_t>()), dt);
    rates["updates_per_s"] = ratio_or_zero(static_cast<double>(updates - last_["updates"].get<uint64_t>()), dt);
    const double ds = static_cast<double>(steps - last_["agent_steps"].get<uint64_t>());
    rates["replay_ratio_recent"] = ratio_or_zero(static_cast<double>(updates - last_["updates"].get<uint64_t>()), ds);
    for (size_t l = 0; l < s["lanes"].size(); ++l)
      s["lanes"][l]["writes_per_s"] =
          ratio_or_zero(static_cast<double>(s["lanes"][l]["committed"].get<uint64_t>() -
                                            last_["lanes"][l]["committed"].get<uint64_t>()), dt);
  }
  s["rates"] = rates;
  last_ = s, last_t_ = t;
  return s;
}

namespace {
// rcac-train's process-private replay: "train-<pid>-<number>", and no control segment.
bool is_train_replay(const std::string& run) {
  if (run.rfind("train-", 0) != 0) return false;
  const std::string rest = run.substr(6);
  const size_t dash = rest.find('-');
  auto digits = [](const std::string& s) { return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos; };
  if (dash == std::string::npos || !digits(rest.substr(0, dash)) || !digits(rest.substr(dash + 1))) return false;
  try {
    (void)ipc::Segment::open_any(run, ipc::SegmentKind::kControl, ipc::Access::kReadOnly);
    return false;
  } catch (const ipc::SegmentError&) {
    return true;
  }
}
}  // namespace

std::string run_id_of_directory(const std::string& dir) {
  namespace fs = std::filesystem;
  // The id rcac-launch names the directory's segments with (ipc/run_id.h); a rank's folder (run over several
  // ranks) and anything else by the directory its control block names.
  const std::string id = ipc::run_id_for(dir);
  for (const auto& run : ipc::list_runs())
    if (run == id) return run;
  std::error_code ec;
  const std::string abs = fs::weakly_canonical(fs::absolute(dir), ec).string();
  for (const auto& run : ipc::list_runs()) {
    if (is_train_replay(run)) continue;
    try {
      ipc::Control c = ipc::Control::attach_any(run, ipc::Access::kReadOnly);
      const std::string d = field(c.block().run_dir, sizeof c.block().run_dir);
      if (d == abs || fs::weakly_canonical(d, ec).string() == abs) return run;
    } catch (const ipc::SegmentError&) {
    }
  }
  // Why there is none, as the folder says.
  std::string why;
  if (!fs::is_directory(dir, ec))
    why = "no such folder";
  else if (!fs::exists(fs::path(dir) / "config.yaml", ec))
    why = "not an rcac run folder (no config.yaml)";
  else if (fs::exists(fs::path(dir) / "train.log", ec) && !fs::exists(fs::path(dir) / "launch.log", ec))
    why = "an rcac-train run: one process, nothing to inspect (its train.log says how it goes)";
  else
    why = "not running (a stopped or finished run leaves no segments; continue it with rcac-launch --resume " + dir + ")";
  throw std::runtime_error("no live run in " + dir + ": " + why + "; live runs: " + live_runs_text());
}

std::vector<std::string> describe_runs() {
  std::vector<std::string> out;
  for (const auto& run : ipc::list_runs()) {
    char line[512];
    try {
      // rcac-train keeps one process-private replay segment and no control block ("train-<pid>-…").
      if (is_train_replay(run)) {
        ipc::Segment rep = ipc::Segment::open_any(run, ipc::SegmentKind::kReplay, ipc::Access::kReadOnly);
        std::snprintf(line, sizeof line, "%-34s %s", run.c_str(),
                      rep.creator_alive()
                          ? ("the replay of a running rcac-train, pid " + std::to_string(rep.header().creator_pid) +
                             " (one process: nothing else to inspect)").c_str()
                          : ("stale (creator pid " + std::to_string(rep.header().creator_pid) + " is gone)").c_str());
        out.emplace_back(line);
        continue;
      }
      ipc::Segment probe = ipc::Segment::open_any(run, ipc::SegmentKind::kControl, ipc::Access::kReadOnly);
      if (!probe.creator_alive()) {
        std::snprintf(line, sizeof line, "%-34s stale (creator pid %lld is gone)", run.c_str(),
                      static_cast<long long>(probe.header().creator_pid));
      } else {
        ipc::Control c = ipc::Control::attach_any(run, ipc::Access::kReadOnly);
        const ipc::ControlBlock& b = c.block();
        const unsigned long long node = b.agent_steps.load() * b.action_repeat;
        // Over several ranks the node counts its share; the run's env steps are the node's × ranks.
        const std::string steps = b.ranks > 1 ? std::to_string(node * b.ranks) + " env steps (this node " +
                                                    std::to_string(node) + ", rank " + std::to_string(b.rank) +
                                                    " of " + std::to_string(b.ranks) + ")"
                                              : std::to_string(node) + " env steps";
        std::snprintf(line, sizeof line, "%-34s %-10s %-18s %-7s %s  pid %-7lld %s", run.c_str(),
                      ipc::to_string(static_cast<ipc::RunState>(b.run_state.load())), field(b.task, sizeof b.task).c_str(),
                      field(b.mode, sizeof b.mode).c_str(), steps.c_str(),
                      static_cast<long long>(b.launcher_pid.load()), field(b.run_dir, sizeof b.run_dir).c_str());
      }
    } catch (const ipc::SegmentError& e) {
      std::snprintf(line, sizeof line, "%-34s (no control segment: %s)", run.c_str(), e.what());
    }
    out.emplace_back(line);
  }
  return out;
}

std::string render_diagnostics(const json& d) {
  if (!d.is_object() || !d.contains("coverage")) return "";
  auto num = [&](const char* k) { return d.contains(k) ? d[k].get<double>() : 0.0; };
  // Whether π_cure acted is the learner's one rule, written as cure_acted (learner/diagnostics.h); where it is 0
  // (sac_ae, or rcac inside its init burst) π_cure's columns mean none and show as a dash. Files older than that
  // column: π_cure's coverage or samples, and shown as they are where even the sample counts are missing.
  const bool cure = d.contains("cure_acted")
                        ? num("cure_acted") > 0
                        : num("coverage_cure") > 0 || !d.contains("n_cure") || num("n_cure") > 0;
  auto cell = [&](const char* k, const char* fmt) {
    char b[32] = "—";
    if (cure && d.contains(k)) std::snprintf(b, sizeof b, fmt, num(k));
    return std::string(b);
  };
  const bool v2 = d.contains("rcure_reset");
  std::string floor_note;  // the dither floor of J, where the file states it
  if (d.contains("probe_floor")) {
    char f[48];
    std::snprintf(f, sizeof f, " (dither floor %.1e)", num("probe_floor"));
    floor_note = f;
  }  // r_cure booked under who led to o (older files: the action at o)
  char buf[2048];
  int n = std::snprintf(buf, sizeof buf,
                        "\ndiagnostics at %.0f env steps: replay coverage %.3f (π_task %.3f, π_cure %s)   probe error "
                        "%.5f%s\n",
                        num("env_steps"), num("coverage"), num("coverage_task"), cell("coverage_cure", "%.3f").c_str(),
                        num("probe_error"), floor_note.c_str());
  auto clamp = [&] { n = std::clamp(n, 0, static_cast<int>(sizeof buf) - 1); };  // snprintf returns the untruncated size
  clamp();
  if (d.contains("coverage_cure_only"))
    n += std::snprintf(buf + n, sizeof buf - n,
                       "  cells only π_cure visited %s, only π_task %s; at %.0f transitions each: π_task %s, "
                       "π_cure %s\n",
                       cell("coverage_cure_only", "%.3f").c_str(), cell("coverage_task_only", "%.3f").c_str(),
                       num("states_matched"),
                       cell("coverage_task_matched", "%.3f").c_str(), cell("coverage_cure_matched", "%.3f").c_str());
  clamp();
  if (d.contains("excl_cure_p"))
    n += std::snprintf(buf + n, sizeof buf - n,
                       "  at equal counts (20 draws): only π_cure %s (sd %s), with shuffled labels %s, p %s; only "
                       "π_task %s\n",
                       cell("excl_cure_matched", "%.4f").c_str(), cell("excl_cure_matched_sd", "%.4f").c_str(),
                       cell("excl_cure_null", "%.4f").c_str(), cell("excl_cure_p", "%.3f").c_str(),
                       cell("excl_task_matched", "%.4f").c_str());
  clamp();
  // m ± se (k states) where the file has the standard errors over distinct states; a dash for π_cure where it did
  // not act, the mean alone where the error is nan (fewer than 2 states).
  auto with_se = [&](const char* mean, const char* se, const char* distinct, bool is_cure) {
    char b[80] = "—";
    if (is_cure && !cure) return std::string(b);
    if (d.contains(se) && !std::isnan(num(se)))
      std::snprintf(b, sizeof b, "%.5f ± %.5f (%.0f states)", num(mean), num(se), num(distinct));
    else
      std::snprintf(b, sizeof b, "%.5f", num(mean));
    return std::string(b);
  };
  if (v2)
    n += std::snprintf(buf + n, sizeof buf - n, "  r_cure by who led to o: π_task %s  π_cure %s  random %s  reset %s\n",
                       with_se("rcure_task", "rcure_se_task", "distinct_task", false).c_str(),
                       with_se("rcure_cure", "rcure_se_cure", "distinct_cure", true).c_str(),
                       with_se("rcure_random", "rcure_se_random", "distinct_random", false).c_str(),
                       with_se("rcure_reset", "rcure_se_reset", "distinct_reset", false).c_str());
  else
    n += std::snprintf(buf + n, sizeof buf - n,
                       "  r_cure by the action taken at o (older labelling): π_task %.5f  π_cure %s  random %.5f\n",
                       num("rcure_task"), cell("rcure_cure", "%.5f").c_str(), num("rcure_random"));
  clamp();
  if (d.contains("rcure_new_task"))
    std::snprintf(buf + n, sizeof buf - n, "  r_cure on o's newest frame: π_task %s  π_cure %s  random %s  reset %s\n",
                  with_se("rcure_new_task", "rcure_new_se_task", "distinct_task", false).c_str(),
                  with_se("rcure_new_cure", "rcure_new_se_cure", "distinct_cure", true).c_str(),
                  with_se("rcure_new_random", "rcure_new_se_random", "distinct_random", false).c_str(),
                  with_se("rcure_new_reset", "rcure_new_se_reset", "distinct_reset", false).c_str());
  return buf;
}

std::string render_text(const json& s) {
  std::string o;
  char buf[512];
  auto add = [&](const char* fmt, auto... args) {
    std::snprintf(buf, sizeof buf, fmt, args...);
    o += buf;
  };
  add("run %s  [%s]  %s %s  %s\n", s["run_id"].get<std::string>().c_str(), s["state"].get<std::string>().c_str(),
      s["task"].get<std::string>().c_str(), s["mode"].get<std::string>().c_str(), s["run_dir"].get<std::string>().c_str());
  const auto& r = s["rates"];
  if (s["num_ranks"].get<uint64_t>() > 1)
    add("rank %llu of a run over %llu ranks: run env steps %llu / %llu\n", s["rank"].get<unsigned long long>(),
        s["num_ranks"].get<unsigned long long>(), s["run_env_steps"].get<unsigned long long>(),
        s["run_target_env_steps"].get<unsigned long long>());
  add("env steps %llu / %llu   agent steps %llu   updates %llu\n", s["env_steps"].get<unsigned long long>(),
      s["target_env_steps"].get<unsigned long long>(), s["agent_steps"].get<unsigned long long>(),
      s["updates"].get<unsigned long long>());
  add("%.1f agent steps/s   %.2f updates/s   replay ratio %.3f (target %.3f%s)   policy lag %llu versions\n",
      r["agent_steps_per_s"].get<double>(), r["updates_per_s"].get<double>(), s["replay_ratio_achieved"].get<double>(),
      s["limiter"]["ratio"].get<double>(), s["num_ranks"].get<uint64_t>() > 1 ? ": this node's, the run's × ranks" : "",
      s["policy_lag_versions"].get<unsigned long long>());
  if (s.contains("schedule") && s["schedule"]["phase"] != "at the ratio") {
    const bool burst = s["schedule"]["phase"].get<std::string>().find("burst") != std::string::npos;
    const double rate = burst ? r["updates_per_s"].get<double>() : r["agent_steps_per_s"].get<double>();
    const auto done = s["schedule"]["done"].get<unsigned long long>(), total = s["schedule"]["total"].get<unsigned long long>();
    char eta[48] = "?";
    if (rate > 0) std::snprintf(eta, sizeof eta, "%.0f s", static_cast<double>(total - std::min(done, total)) / rate);
    add("%s %llu/%llu%s (ETA %s): the actors wait for the learner by design\n",
        s["schedule"]["phase"].get<std::string>().c_str(), done, total, burst ? " updates" : " agent steps", eta);
  }
  o += "\nprocesses\n  role       pid      status    heartbeat  steps        rate      episodes  last return  weights  lane  curious  restarts\n";
  for (const auto& p : s["processes"]) {
    add("  %-10s %-8lld %-9s %7.1f s  %-12llu %8.1f  %-9llu %11.1f  v%-7llu", p["role"].get<std::string>().c_str(),
        p["pid"].get<long long>(), p["status"].get<std::string>().c_str(), p["heartbeat_age_s"].get<double>(),
        p["steps"].get<unsigned long long>(), p["rate"].get<double>(), p["episodes"].get<unsigned long long>(),
        p["last_return"].get<double>(), p["weight_version"].get<unsigned long long>());
    if (p.contains("lane"))
      add(" %4u  %7.2f  %8u", p["lane"].get<unsigned>(), p["curious_share"].get<double>(), p["restarts"].get<unsigned>());
    o += "\n";
  }
  if (!s["ranks"].empty()) {
    o += "\nranks of the run\n  rank  host                 pid      updates      agent steps  steps/s  param hash        heartbeat\n";
    for (const auto& k : s["ranks"])
      add("  %-5lld %-20s %-8lld %-12llu %-12llu %7.1f  %-16s %6.1f s\n", k["rank"].get<long long>(),
          k["host"].get<std::string>().c_str(), k["pid"].get<long long>(), k["updates"].get<unsigned long long>(),
          k["agent_steps"].get<unsigned long long>(), k["agent_steps_per_s"].get<double>(),
          k["param_hash"].get<std::string>().c_str(), k["heartbeat_s"].get<double>());
  }
  o += "\nreplay lanes\n  lane  committed    fill    writes/s  episodes  torn restarts\n";
  for (const auto& l : s["lanes"])
    add("  %-5u %-12llu %5.1f%%  %8.1f  %-9llu %llu\n", l["lane"].get<unsigned>(), l["committed"].get<unsigned long long>(),
        100 * l["fill"].get<double>(), l.value("writes_per_s", 0.0), l["episodes"].get<unsigned long long>(),
        l["torn_restarts"].get<unsigned long long>());
  const auto& L = s["learner"];
  add("\nlearner  critic %.4f  actor %.4f  alpha %.4f  rae %.5f  q %.2f  %.0f ms/update\n", L["critic_loss"].get<double>(),
      L["actor_loss"].get<double>(), L["alpha"].get<double>(), L["rae_loss"].get<double>(), L["q_mean"].get<double>(),
      L["update_ms"].get<double>());
  add("curious  critic %.4f  actor %.4f  alpha %.4f  r_cure mean %.5f max %.5f\n", L["cure_critic_loss"].get<double>(),
      L["cure_actor_loss"].get<double>(), L["alpha_cure"].get<double>(), L["rcure_mean"].get<double>(),
      L["rcure_max"].get<double>());
  add("samples drawn again %llu, checksum failures %llu\n", L["sample_retries"].get<unsigned long long>(),
      L["checksum_failures"].get<unsigned long long>());
  o += "\nrecent evaluations (env steps: mean ± std)\n";
  const auto& ev = s["evaluations"];
  for (size_t i = ev.size() > 8 ? ev.size() - 8 : 0; i < ev.size(); ++i)
    add("  %10llu: %8.1f ± %.1f\n", ev[i]["env_steps"].get<unsigned long long>(), ev[i]["mean"].get<double>(),
        ev[i]["std"].get<double>());
  if (ev.empty()) o += "  none yet\n";
  o += render_diagnostics(s["diagnostics"]);
  return o;
}

}  // namespace rcac::tools
