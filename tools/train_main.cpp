// train_main.cpp — rcac-train: the synchronous single-process training loop (tools/train_loop.h).
//   rcac-train --task T --mode rcac|sac_ae|state --seed S --run-dir D [--config F] [--set k=v ...]
//   rcac-train --resume D [--set k=v ...]
// Exit status: 0 done or stopped cleanly, 2 bad command line or config, 3 non-finite loss, 1 other failure.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "common/config.h"
#include "common/project_paths.h"
#include "tools/train_loop.h"

int main(int argc, char** argv) {
  CLI::App app{"rcac-train: one environment, one learner, one process (SAC-AE's loop) for RCAC, SAC-AE or state SAC"};
  std::string task, mode, run_dir, config_file, resume;
  int64_t seed = -1;
  std::vector<std::string> sets;
  bool print_config = false, quiet = false;
  app.add_option("--task", task, "DMC task, e.g. cartpole_swingup");
  app.add_option("--mode", mode, "rcac | sac_ae | state");
  app.add_option("--seed", seed, "seed of everything random in the run");
  app.add_option("--run-dir", run_dir, "directory for config.yaml, train.csv, eval.csv, logs and checkpoints");
  app.add_option("--config", config_file, "YAML file of overrides (after configs/defaults.yaml and the task's file)");
  app.add_option("--set", sets, "key=value override (repeatable); applied last");
  app.add_option("--resume", resume, "continue the run in this directory from its newest intact checkpoint");
  app.add_flag("--print-config", print_config, "print the resolved configuration and exit");
  app.add_flag("--quiet", quiet, "no console output (the log file is still written)");
  CLI11_PARSE(app, argc, argv);

  rcac::train::TrainOptions o;
  try {
    if (!resume.empty()) {
      if (!run_dir.empty() && run_dir != resume) throw rcac::ConfigError("--resume names the run directory: drop --run-dir");
      if (!task.empty() || !mode.empty() || seed >= 0 || !config_file.empty())
        throw rcac::ConfigError("--resume takes the run's own config.yaml; change resumable keys with --set");
      const std::string saved = resume + "/config.yaml";
      if (!std::filesystem::exists(saved)) throw rcac::ConfigError("cannot resume: " + saved + " does not exist");
      rcac::apply_file(o.config, saved, true);
      for (const auto& s : sets) rcac::apply_set(o.config, s);
      rcac::validate(o.config);
      o.run_dir = resume;
      o.resume = true;
    } else {
      rcac::ConfigSources src;
      src.configs_dir = rcac::configs_dir();
      src.file = config_file;
      src.sets = sets;
      if (!mode.empty()) src.sets.push_back("mode=" + mode);
      if (seed >= 0) src.sets.push_back("seed=" + std::to_string(seed));
      src.task_override = task;
      o.config = rcac::load_config(src);
      o.run_dir = run_dir;
    }
  } catch (const rcac::ConfigError& e) {
    std::fprintf(stderr, "rcac-train: %s\n", e.what());
    return 2;
  }
  if (print_config) {
    std::cout << rcac::to_yaml(o.config);
    return 0;
  }
  if (o.run_dir.empty()) {
    std::fprintf(stderr, "rcac-train: --run-dir is required\n");
    return 2;
  }
  if (!o.resume && std::filesystem::exists(o.run_dir + "/config.yaml")) {
    std::fprintf(stderr, "rcac-train: %s already holds a run; use --resume %s or another --run-dir\n",
                 o.run_dir.c_str(), o.run_dir.c_str());
    return 2;
  }
  o.quiet = quiet;
  rcac::train::install_stop_handlers();
  return rcac::train::run_training(o);
}
