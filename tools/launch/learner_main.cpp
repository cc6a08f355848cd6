// learner_main.cpp — rcac-learner: the learner process of a multi-process run (learner/learner_loop.h).
//   rcac-learner --run-dir D --run-id R [--resume [--resume-at U | --resume-agree IN,OUT]]
// Reads D/config.yaml (written by rcac-launch); attaches to the run's segments, never creates them. Under mpirun
// (its launcher started by it) it is its node's rank of a data-parallel learner (learner/rank_group.h).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include "actor/probe_set.h"
#include "common/config.h"
#include "learner/learner_loop.h"
#include "learner/mpi_rank_group.h"
#include "tools/cli/cli_parse.h"
#include "tools/launch/resume_agreement.h"

int main(int argc, char** argv) {
  // First of all: a stop forwarded by mpirun while MPI starts is a stop, not the default action's death.
  rcac::learner::install_learner_stop_handlers();
  // Started by an rcac-launch that mpirun (or srun) started: this process is the MPI rank of its node.
  rcac::learner::MpiSession mpi(&argc, &argv);
  CLI::App app{"rcac-learner: RAE + task SAC + curious SAC updates over a run's shared replay"};
  rcac::learner::LearnerProcessOptions o;
  app.add_option("--run-dir", o.run_dir, "the run directory (holds config.yaml)")->required();
  app.add_option("--run-id", o.run_id, "the run's segment name")->required();
  app.add_flag("--resume", o.resume, "continue from the newest intact checkpoint in the run directory");
  app.add_option("--resume-at", o.resume_at, "with --resume: the newest checkpoint of an update at most this one "
                                             "(the update every rank of a run holds; rcac-launch passes it)");
  std::vector<int> agree;
  app.add_option("--resume-agree", agree, "with --resume over several ranks: the pipes (IN,OUT) over which this "
                                          "learner tells rcac-launch the update the ranks agreed to resume from "
                                          "(tools/launch/resume_agreement.h; rcac-launch passes them)")
      ->expected(2)
      ->delimiter(',');
  app.add_flag("--quiet", o.quiet, "log to <run-dir>/learner.log only (rcac-launch shows the progress)");
  RCAC_PARSE(app, argc, argv);
  // Before the configuration, which the launcher writes after this agreement (its segments need the update).
  if (!agree.empty()) {
    std::string why;
    int64_t u = -2;  // -2: an error of this rank alone (MPI failed)
    try {
      const MPI_Comm comm = mpi.comm();
      const bool many = mpi.active() && mpi.ranks() > 1;
      u = rcac::tools::agree_resume_update(o.run_dir, agree[0], agree[1], [&](int64_t v) {
        if (many) rcac::learner::check_mpi(MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_INT64_T, MPI_MIN, comm),
                                           "MPI_Allreduce");
        return v;
      }, &why);
    } catch (const std::exception& e) {
      why = e.what();
    }
    if (u < 0) {
      std::fprintf(stderr, "rcac-learner: %s\n", why.c_str());
      return mpi.finish(u == -1 ? 2 : 1, u == -1, "rcac-learner");  // -1: every rank ends here, agreed
    }
    o.resume_at = u;
  }
  try {
    const std::string cfg = o.run_dir + "/config.yaml";
    if (!std::filesystem::exists(cfg)) throw rcac::ConfigError(cfg + " does not exist");
    rcac::apply_file(o.config, cfg, true);
    rcac::validate(o.config);
  } catch (const rcac::ConfigError& e) {
    std::fprintf(stderr, "rcac-learner: %s\n", e.what());
    return mpi.finish(2, false, "rcac-learner");
  }
  if (o.config.pixels() && mpi.rank() == 0) {  // over several ranks only rank 0 writes diagnostics.csv
    try {
      o.probe = rcac::make_probe_set(o.config);
    } catch (const std::exception& e) {  // no GL context here: the run goes on without the probe error
      std::fprintf(stderr, "rcac-learner: no probe set (%s); diagnostics.csv gets no probe error\n", e.what());
    }
  }
  std::unique_ptr<rcac::learner::MpiRankGroup> group;
  if (mpi.active() && mpi.ranks() > 1) {
    group = std::make_unique<rcac::learner::MpiRankGroup>(mpi.comm());
    o.group = group.get();
  }
  bool agreed = false;
  o.exit_agreed = &agreed;
  const int rc = rcac::learner::run_learner_process(o);  // before `agreed` is read
  return mpi.finish(rc, agreed, "rcac-learner");
}
