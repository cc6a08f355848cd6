// rank_env_test.cpp — which rank rcac-launch believes it is, from the launchers' variables: none (a plain start),
// OpenMPI's, Slurm's only with srun's PMIx beside them, and nonsense refused.
#include "tools/launch/rank_env.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <initializer_list>
#include <utility>

namespace rcac::tools {
namespace {

class RankEnvTest : public ::testing::Test {
 protected:
  void SetUp() override { clear(); }
  void TearDown() override { clear(); }
  // The rank read after setting `vars`.
  static RankEnv with(std::initializer_list<std::pair<const char*, const char*>> vars) {
    for (const auto& [k, v] : vars) setenv(k, v, 1);
    return rank_from_environment();
  }
  static void clear() {
    for (const char* v : {"OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE", "PMI_RANK", "PMI_SIZE", "SLURM_PROCID",
                          "SLURM_NTASKS", "PMIX_RANK", "SLURM_STEP_NUM_TASKS", "RCAC_SRUN_INDEPENDENT_RUNS"})
      unsetenv(v);
  }
};

TEST_F(RankEnvTest, APlainStartIsRankZeroOfOne) {
  const RankEnv r = rank_from_environment();
  EXPECT_EQ(r.rank, 0);
  EXPECT_EQ(r.ranks, 1);
}

TEST_F(RankEnvTest, OpenMpisVariablesNameTheRank) {
  const RankEnv r = with({{"OMPI_COMM_WORLD_RANK", "2"}, {"OMPI_COMM_WORLD_SIZE", "4"}});
  EXPECT_EQ(r.rank, 2);
  EXPECT_EQ(r.ranks, 4);
}

TEST_F(RankEnvTest, SlurmsVariablesCountOnlyUnderSrunWithPmix) {
  EXPECT_EQ(with({{"SLURM_PROCID", "1"}, {"SLURM_NTASKS", "3"}}).ranks, 1);  // a batch script's own shell
  const RankEnv r = with({{"PMIX_RANK", "1"}});
  EXPECT_EQ(r.rank, 1);
  EXPECT_EQ(r.ranks, 3);
}

TEST_F(RankEnvTest, ARankOutsideItsSizeIsIgnored) {
  EXPECT_EQ(with({{"OMPI_COMM_WORLD_RANK", "4"}, {"OMPI_COMM_WORLD_SIZE", "4"}}).ranks, 1);
}

// srun's tasks without an MPI rank (Slurm's MpiDefault=none, no --mpi=pmix) are refused, naming --mpi=pmix: each
// would be rank 0 of 1 and train its own run into one folder. What srun sets was read on the local Slurm 22.05: its
// tasks carry SLURM_STEP_NUM_TASKS, a batch script's shell only SLURM_NTASKS / SLURM_PROCID.
TEST_F(RankEnvTest, SrunTasksWithoutAnMpiRankAreRefused) {
  EXPECT_EQ(srun_without_mpi_rank(), "");  // a plain start
  with({{"SLURM_NTASKS", "2"}, {"SLURM_PROCID", "0"}});
  EXPECT_EQ(srun_without_mpi_rank(), "");  // a batch script's shell
  with({{"SLURM_STEP_NUM_TASKS", "2"}});
  EXPECT_NE(srun_without_mpi_rank().find("srun --mpi=pmix"), std::string::npos) << srun_without_mpi_rank();
  with({{"PMIX_RANK", "0"}});
  EXPECT_EQ(srun_without_mpi_rank(), "");  // srun --mpi=pmix
  unsetenv("PMIX_RANK");
  with({{"SLURM_STEP_NUM_TASKS", "1"}});
  EXPECT_EQ(srun_without_mpi_rank(), "");  // one task: a plain run
  with({{"SLURM_STEP_NUM_TASKS", "4"}, {"RCAC_SRUN_INDEPENDENT_RUNS", "1"}});
  EXPECT_EQ(srun_without_mpi_rank(), "");  // independent runs, one per task, said so
  unsetenv("RCAC_SRUN_INDEPENDENT_RUNS");
}

}  // namespace
}  // namespace rcac::tools
