// cpu_binding.h — the CPUs a node of a run may use: its cgroup's cpuset (what Slurm's --cpus-per-task or a
// container gives the job), and resetting this process's affinity to it. mpirun binds each rank to one core (np ≤ 2)
// or socket, and rcac-launch's children — the learner's OpenMP threads, every actor, the evaluator — would inherit
// that one core. Never widens past the cgroup's cpuset and never touches another process.
#pragma once

#include <sched.h>

#include <functional>
#include <string>

namespace rcac::tools {

// A CPU list as the kernel writes it ("0-3,8,10-11") into a set; false if it does not parse.
bool parse_cpu_list(const std::string& list, cpu_set_t* out);
std::string cpu_list(const cpu_set_t& s);  // the other way round

// The cpuset of this process's cgroup (v2 cpuset.cpus.effective, or v1 cpuset.effective_cpus / cpuset.cpus, walking
// up from the process's cgroup to the root), else the process's own mask (nothing to widen to).
cpu_set_t cgroup_cpus();

// The binding a user asked for, as "VARIABLE=value" ("" for none). Under mpirun (OMPI_COMM_WORLD_SIZE): --bind-to
// other than none (OMPI_MCA_hwloc_base_binding_policy), --map-by …:PE=n, --cpus-per-proc n; a plain --map-by
// (OMPI_MCA_rmaps_base_mapping_policy without PE=) is a mapping, not a binding: under it mpirun still binds by
// default, one core per rank at np ≤ 2; an inherited SLURM_CPU_BIND does not count. Otherwise (srun): SLURM_CPU_BIND
// unless "none" (any spelling: "quiet,none"). env: the variables (getenv in the launcher).
std::string binding_asked_for(const std::function<const char*(const char*)>& env);

// Sets this process's affinity to cgroup_cpus() where it is narrower — unless a binding was asked for
// (binding_asked_for). Returns "" when nothing changed, else what changed ("CPUs 0 → 0-1"), for the log.
std::string reset_affinity_to_cgroup();

}  // namespace rcac::tools
