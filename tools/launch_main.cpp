// launch_main.cpp — rcac-launch: a multi-process run (tools/launcher.h).
//   rcac-launch [--task T] [--actors N] [--mode M] [--seed S] [--config F] [--set k=v ...] [--run-dir D] [--seconds S]
//   rcac-launch --resume D [--set k=v ...] [--seconds S]
// Exit status: 0 finished or stopped cleanly, 1 the learner died or an actor kept dying, 2 refused, 3 non-finite loss.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>

#include "common/config.h"
#include "common/project_paths.h"
#include "tools/launcher.h"

int main(int argc, char** argv) {
  CLI::App app{"rcac-launch: the learner, N actors and the evaluator of one run over shared memory"};
  std::string task, mode, run_dir, config_file, resume;
  int64_t seed = -1, actors = 0;
  std::vector<std::string> sets;
  bool print_config = false;
  rcac::tools::LaunchOptions o;
  bool no_eval = false;
  app.add_option("--task", task, "DMC task (default: configs/defaults.yaml's, cartpole_swingup)");
  app.add_option("--actors", actors, "actor processes (the config's `actors`, 2 by default)");
  app.add_option("--mode", mode, "rcac | sac_ae | state");
  app.add_option("--seed", seed, "seed of everything random in the run");
  app.add_option("--config", config_file, "YAML file of overrides (after configs/defaults.yaml and the task's file)");
  app.add_option("--set", sets, "key=value override (repeatable); applied last");
  app.add_option("--run-dir", run_dir, "run directory (default runs/<task>-<mode>-s<seed>-<date>)");
  app.add_option("--resume", resume, "continue the run in this directory from its newest intact checkpoint");
  app.add_option("--seconds", o.seconds, "stop cleanly after this many seconds (0: run to num_env_steps)");
  app.add_flag("--quiet", o.quiet, "no console output (the log files are still written)");
  app.add_flag("--no-eval", no_eval, "start no evaluator (benchmarks)");
  app.add_flag("--print-config", print_config, "print the resolved configuration and exit");
  CLI11_PARSE(app, argc, argv);
  o.eval = !no_eval;
  try {
    if (!resume.empty()) {
      if (!run_dir.empty() && run_dir != resume) throw rcac::ConfigError("--resume names the run directory: drop --run-dir");
      if (!task.empty() || !mode.empty() || seed >= 0 || !config_file.empty())
        throw rcac::ConfigError("--resume takes the run's own config.yaml; change resumable keys with --set");
      const std::string saved = resume + "/config.yaml";
      if (!std::filesystem::exists(saved)) throw rcac::ConfigError("cannot resume: " + saved + " does not exist");
      rcac::apply_file(o.config, saved, true);
      for (const auto& s : sets) rcac::apply_set(o.config, s);
      if (actors > 0) rcac::apply_set(o.config, "actors=" + std::to_string(actors));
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
      if (actors > 0) src.sets.push_back("actors=" + std::to_string(actors));
      src.task_override = task;
      o.config = rcac::load_config(src);
      o.run_dir = run_dir;
      if (o.run_dir.empty()) {
        char stamp[32];
        const std::time_t t = std::time(nullptr);
        std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&t));
        o.run_dir = "runs/" + o.config.task + "-" + o.config.mode + "-s" + std::to_string(o.config.seed) + "-" + stamp;
      }
    }
  } catch (const rcac::ConfigError& e) {
    std::fprintf(stderr, "rcac-launch: %s\n", e.what());
    return 2;
  }
  if (print_config) {
    std::cout << rcac::to_yaml(o.config);
    return 0;
  }
  rcac::tools::install_launch_signal_handlers();
  try {
    return rcac::tools::run_launch(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rcac-launch: %s\n", e.what());
    return 1;
  }
}
