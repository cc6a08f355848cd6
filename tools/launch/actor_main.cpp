// actor_main.cpp — rcac-actor: an actor or the evaluator of a multi-process run (actor/actor_loop.h).
//   rcac-actor --run-dir D --run-id R --lane L [--restart K]
//   rcac-actor --run-dir D --run-id R --eval
// Reads D/config.yaml (written by rcac-launch); attaches to the run's segments, never creates them.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>

#include "actor/actor_loop.h"
#include "common/config.h"
#include "tools/cli/cli_parse.h"

int main(int argc, char** argv) {
  CLI::App app{"rcac-actor: one environment and renderer writing transitions into its replay lane (or, with --eval, "
               "the evaluator)"};
  std::string run_dir, run_id;
  int lane = -1, restart = 0, rank = 0;
  bool eval = false;
  app.add_option("--run-dir", run_dir, "the run directory (holds config.yaml)")->required();
  app.add_option("--run-id", run_id, "the run's segment name")->required();
  app.add_option("--lane", lane, "this actor's replay lane (0 .. actors-1)");
  app.add_option("--restart", restart, "how often this lane's actor was restarted (changes its seed)");
  app.add_option("--rank", rank, "this node's rank of a run over several (changes its seed; rank 0: none)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--eval", eval, "run the evaluator instead of an actor");
  RCAC_PARSE(app, argc, argv);
  rcac::TrainConfig c;
  try {
    const std::string cfg = run_dir + "/config.yaml";
    if (!std::filesystem::exists(cfg)) throw rcac::ConfigError(cfg + " does not exist");
    rcac::apply_file(c, cfg, true);
    rcac::validate(c);
    if (!eval && lane < 0) throw rcac::ConfigError("--lane is required (or --eval)");
  } catch (const rcac::ConfigError& e) {
    std::fprintf(stderr, "rcac-actor: %s\n", e.what());
    return 2;
  }
  if (eval) return rcac::run_evaluator_process({c, run_dir, run_id});
  return rcac::run_actor_process({c, run_dir, run_id, lane, restart, rank});
}
