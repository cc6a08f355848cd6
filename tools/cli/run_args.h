// run_args.h — the command-line options that choose a run's configuration, shared by rcac-train and rcac-launch:
// --task --mode --seed --config --set --run-dir --resume, and how they resolve (a fresh run: the config layers;
// --resume D: D/config.yaml plus --set of resumable keys). Throws ConfigError; never touches the run directory.
#pragma once

#include <CLI/CLI.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/config.h"
#include "common/project_paths.h"

namespace rcac::tools {

struct RunArgs {
  std::string task, mode, run_dir, config_file, resume;
  // rcac-launch's rank k > 0 of a run over several ranks resumes from its own folder's config.yaml (resume/rank-k,
  // which may be node-local), the run's (rank 0's) where that folder has none.
  std::string rank_folder;
  int64_t seed = -1;
  std::vector<std::string> sets;

  // The help names the defaults a run gets without the flag: configs/defaults.yaml's, read now (never stale), once.
  static std::string default_note(const TrainConfig* d, const std::string& value) {
    return d ? " (default: " + value + ", configs/defaults.yaml's)" : " (default: configs/defaults.yaml's)";
  }

  void add_to(CLI::App& app) {
    std::optional<TrainConfig> d;
    try {
      d = load_config({configs_dir(), "", {}, ""});
    } catch (const std::exception&) {
    }
    const TrainConfig* dp = d ? &*d : nullptr;
    app.add_option("--task", task, "DMC task" + default_note(dp, d ? d->task : ""));
    app.add_option("--mode", mode, "rcac | sac_ae | state" + default_note(dp, d ? d->mode : ""));
    app.add_option("--seed", seed,
                   "seed of everything random in the run (0..4294967295)" + default_note(dp, d ? std::to_string(d->seed) : ""))
        ->check(CLI::Range(int64_t{0}, int64_t{4294967295}));
    app.add_option("--config", config_file, "YAML file of overrides (after configs/defaults.yaml and the task's file)");
    app.add_option("--set", sets, "key=value override (repeatable); applied last");
    app.add_option("--run-dir", run_dir, "directory for config.yaml, CSVs, logs and checkpoints");
    app.add_option("--resume", resume, "continue the run in this directory from its newest intact checkpoint");
  }

  bool resuming() const { return !resume.empty(); }
  // The run directory: --resume's, else --run-dir (may be empty).
  std::string directory() const { return resuming() ? resume : run_dir; }

  // extra: "key=value" settings from tool-specific flags (e.g. --actors), applied after --set.
  TrainConfig resolve(const std::vector<std::string>& extra = {}) const {
    TrainConfig c;
    if (resuming()) {
      if (!run_dir.empty() && run_dir != resume) throw ConfigError("--resume names the run directory: drop --run-dir");
      if (!task.empty() || !mode.empty() || seed >= 0 || !config_file.empty())
        throw ConfigError("--resume takes the run's own config.yaml; change resumable keys with --set");
      const bool own = !rank_folder.empty() && std::filesystem::exists(rank_folder + "/config.yaml");
      const std::string saved = (own ? rank_folder : resume) + "/config.yaml";
      if (!std::filesystem::exists(saved))
        throw ConfigError("cannot resume: " + (rank_folder.empty() ? saved : rank_folder + "/config.yaml (nor " +
                                                                            saved + ")") + " does not exist");
      // defaults.yaml first: a key added to rcac after the run was made takes its default.
      apply_file(c, configs_dir() + "/defaults.yaml", true);
      apply_file(c, saved, false);
      const std::string saved_precision = c.precision;
      for (const auto& s : sets) apply_set(c, s);
      for (const auto& s : extra) apply_set(c, s);
      bool names_kernel = false;
      for (const auto* list : {&sets, &extra})
        for (const auto& s : *list) names_kernel = names_kernel || s.rfind("bf16_kernel=", 0) == 0;
      // A resume that switches precision runs the new precision's default kernels, unless --set names them.
      const bool switched = c.precision != saved_precision && !names_kernel;
      if (switched) c.bf16_kernel = "auto";
      // A config.yaml without bf16_kernel was saved before the key existed: its bf16 learner rounded the convs only,
      // on the direct kernels, and resumes on them (unless the resume switches precision or names a kernel).
      const bool saved_without_kernel_keys = !saved_sets_key(saved, "bf16_kernel") && !switched && !names_kernel;
      validate(c);
      resolve_kernels(c, saved_without_kernel_keys);
      return c;
    }
    ConfigSources src;
    src.configs_dir = configs_dir();
    src.file = config_file;
    src.sets = sets;
    if (!mode.empty()) src.sets.push_back("mode=" + mode);
    if (seed >= 0) src.sets.push_back("seed=" + std::to_string(seed));
    for (const auto& s : extra) src.sets.push_back(s);
    src.task_override = task;
    return load_config(src);
  }
};

}  // namespace rcac::tools
