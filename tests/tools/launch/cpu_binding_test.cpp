// cpu_binding_test.cpp — the binding rule of rcac-launch under mpirun and srun: what counts as a binding the user
// asked for (mpirun's --bind-to, Slurm's --cpu-bind other than none) and what does not (mpirun's --map-by, a
// "none" binding, nothing at all); the kernel's CPU-list format both ways.
#include "tools/launch/cpu_binding.h"

#include <gtest/gtest.h>

#include <map>
#include <utility>
#include <string>

namespace rcac::tools {
namespace {

std::string asked(const std::map<std::string, std::string>& vars) {
  return binding_asked_for([&](const char* name) -> const char* {
    const auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  });
}

// `mpirun --map-by node` exports only the mapping policy; mpirun still binds each rank to a core under it, and that
// default binding is the launcher's to widen. Before, the mapping variable counted as a binding asked for.
TEST(CpuBinding, MapByIsAMappingNotABindingAskedFor) {
  EXPECT_EQ(asked({{"OMPI_COMM_WORLD_SIZE", "2"}, {"OMPI_MCA_rmaps_base_mapping_policy", "node"}}), "");
  EXPECT_EQ(asked({{"OMPI_COMM_WORLD_SIZE", "2"}}), "");
  EXPECT_EQ(asked({}), "");
}

// What OpenMPI 4.1 exports for each option (read with `mpirun … env`): --bind-to X the binding policy; --map-by
// slot:PE=1 and --cpus-per-proc 1 only the mapping policy with PE= and cpus_per_rank — bindings all the same.
TEST(CpuBinding, MpirunsBindingsAreKeptUnlessNone) {
  const std::pair<std::string, std::string> mp = {"OMPI_COMM_WORLD_SIZE", "2"};
  EXPECT_EQ(asked({mp, {"OMPI_MCA_hwloc_base_binding_policy", "core"}}), "OMPI_MCA_hwloc_base_binding_policy=core");
  EXPECT_EQ(asked({mp, {"OMPI_MCA_hwloc_base_binding_policy", "none"}}), "");
  EXPECT_EQ(asked({mp, {"OMPI_MCA_rmaps_base_mapping_policy", "node"}, {"OMPI_MCA_hwloc_base_binding_policy", "socket"}}),
            "OMPI_MCA_hwloc_base_binding_policy=socket");
  EXPECT_EQ(asked({mp, {"OMPI_MCA_rmaps_base_mapping_policy", "slot:PE=1"}}),
            "OMPI_MCA_rmaps_base_mapping_policy=slot:PE=1");
  EXPECT_EQ(asked({mp, {"OMPI_MCA_rmaps_base_mapping_policy", "ppr:2:node:PE=8"}}),
            "OMPI_MCA_rmaps_base_mapping_policy=ppr:2:node:PE=8");
  EXPECT_EQ(asked({mp, {"OMPI_MCA_rmaps_base_cpus_per_rank", "1"}}), "OMPI_MCA_rmaps_base_cpus_per_rank=1");
  // A SLURM_CPU_BIND inherited from the shell mpirun runs in (srun --pty bash) is not this job's.
  EXPECT_EQ(asked({mp, {"SLURM_CPU_BIND", "quiet,mask_cpu:0x3"}}), "");
}

TEST(CpuBinding, SrunsBindingIsKeptUnlessNone) {
  EXPECT_EQ(asked({{"SLURM_CPU_BIND", "quiet,mask_cpu:0x3"}}), "SLURM_CPU_BIND=quiet,mask_cpu:0x3");
  EXPECT_EQ(asked({{"SLURM_CPU_BIND", "quiet,none"}}), "");
  EXPECT_EQ(asked({{"SLURM_CPU_BIND", "none"}}), "");
  EXPECT_EQ(asked({{"SLURM_CPU_BIND", ""}}), "");
}

TEST(CpuBinding, CpuListsParseAndPrintAsTheKernelWritesThem) {
  cpu_set_t s;
  ASSERT_TRUE(parse_cpu_list("0-3,8,10-11", &s));
  EXPECT_EQ(CPU_COUNT(&s), 7);
  EXPECT_TRUE(CPU_ISSET(8, &s));
  EXPECT_FALSE(CPU_ISSET(9, &s));
  EXPECT_EQ(cpu_list(s), "0-3,8,10-11");
  ASSERT_TRUE(parse_cpu_list("5", &s));
  EXPECT_EQ(cpu_list(s), "5");
  for (const char* bad : {"", "x", "3-1", "-1", "0-99999", "1,,a"}) EXPECT_FALSE(parse_cpu_list(bad, &s)) << bad;
}

// The cgroup's set holds this process's own mask (the mask can only be narrower), and is not empty.
TEST(CpuBinding, TheCgroupsSetHoldsThisProcesssMask) {
  cpu_set_t mine, group, both;
  ASSERT_EQ(sched_getaffinity(0, sizeof mine, &mine), 0);
  group = cgroup_cpus();
  EXPECT_GT(CPU_COUNT(&group), 0);
  CPU_AND(&both, &mine, &group);
  EXPECT_TRUE(CPU_EQUAL(&both, &mine)) << cpu_list(mine) << " against the cgroup's " << cpu_list(group);
}

}  // namespace
}  // namespace rcac::tools
