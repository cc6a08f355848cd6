// cpu_binding.cpp — reading the cgroup's cpuset from /proc and /sys, and sched_setaffinity. Never changes a binding
// the user asked for (Slurm's --cpu-bind, mpirun's --bind-to) or one wider than the cpuset it can read.
#include "tools/launch/cpu_binding.h"

#include <cstdlib>
#include <functional>
#include <fstream>
#include <sstream>
#include <vector>

namespace rcac::tools {

namespace {
std::string first_line(const std::string& path) {
  std::ifstream in(path);
  std::string s;
  std::getline(in, s);
  return s;
}

// This process's cgroup path under hierarchy `controller` ("" for the v2 unified line "0::/path").
std::string cgroup_path(const std::string& controller) {
  std::ifstream in("/proc/self/cgroup");
  for (std::string line; std::getline(in, line);) {
    const size_t a = line.find(':'), b = line.find(':', a + 1);
    if (a == std::string::npos || b == std::string::npos) continue;
    const std::string names = line.substr(a + 1, b - a - 1);
    if (controller.empty() ? (line.substr(0, a) == "0" && names.empty())
                           : ("," + names + ",").find("," + controller + ",") != std::string::npos)
      return line.substr(b + 1);
  }
  return "";
}

// The first readable, parseable file of `names` in `dir` and its parents up to `root`.
bool read_up(std::string root, std::string rel, const std::vector<std::string>& names, cpu_set_t* out) {
  for (;;) {
    for (const auto& n : names) {
      const std::string v = first_line(root + rel + "/" + n);
      if (!v.empty() && parse_cpu_list(v, out)) return true;
    }
    if (rel.empty() || rel == "/") return false;
    rel = rel.substr(0, rel.find_last_of('/'));
  }
}
}  // namespace

bool parse_cpu_list(const std::string& list, cpu_set_t* out) {
  CPU_ZERO(out);
  std::stringstream in(list);
  bool any = false;
  for (std::string part; std::getline(in, part, ',');) {
    if (part.empty()) continue;
    const size_t dash = part.find('-');
    try {
      const int lo = std::stoi(part.substr(0, dash)), hi = dash == std::string::npos ? lo : std::stoi(part.substr(dash + 1));
      if (lo < 0 || hi < lo || hi >= CPU_SETSIZE) return false;
      for (int c = lo; c <= hi; ++c) CPU_SET(c, out);
      any = true;
    } catch (const std::exception&) {
      return false;
    }
  }
  return any;
}

std::string cpu_list(const cpu_set_t& s) {
  std::string out;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (!CPU_ISSET(c, &s)) continue;
    int e = c;
    while (e + 1 < CPU_SETSIZE && CPU_ISSET(e + 1, &s)) ++e;
    out += (out.empty() ? "" : ",") + std::to_string(c) + (e > c ? "-" + std::to_string(e) : "");
    c = e;
  }
  return out;
}

cpu_set_t cgroup_cpus() {
  cpu_set_t s;
  const std::string v2 = cgroup_path("");
  if (read_up("/sys/fs/cgroup", v2 == "/" ? "" : v2, {"cpuset.cpus.effective"}, &s)) return s;
  const std::string v1 = cgroup_path("cpuset");
  if (read_up("/sys/fs/cgroup/cpuset", v1 == "/" ? "" : v1, {"cpuset.effective_cpus", "cpuset.cpus"}, &s)) return s;
  sched_getaffinity(0, sizeof s, &s);  // no cpuset to read: the mask as it is (never the online CPUs)
  return s;
}

std::string binding_asked_for(const std::function<const char*(const char*)>& env) {
  const auto asked = [&](const char* name) -> std::string {
    const char* v = env(name);
    if (!v || !*v) return "";
    const std::string s = v;
    // "none" in any of its spellings ("none", "quiet,none", "none:…"): no binding asked for.
    if (s == "none" || s.rfind("none", 0) == 0 || s.find(",none") != std::string::npos) return "";
    return std::string(name) + "=" + s;
  };
  // Started by mpirun: its variables say what was asked. --bind-to; --map-by …:PE=n and --cpus-per-proc n (cores per
  // rank: a binding too); a plain --map-by sets only the mapping, the binding under it is mpirun's default. A
  // SLURM_CPU_BIND seen here was inherited from the shell mpirun runs in (srun --pty, an interactive step), not asked
  // of this job. (A --rankfile exports nothing: docs/cluster.md says to add --bind-to with it.)
  if (const char* n = env("OMPI_COMM_WORLD_SIZE"); n && *n) {
    if (std::string why = asked("OMPI_MCA_hwloc_base_binding_policy"); !why.empty()) return why;
    if (const char* m = env("OMPI_MCA_rmaps_base_mapping_policy"); m && std::string(m).find("PE=") != std::string::npos)
      return std::string("OMPI_MCA_rmaps_base_mapping_policy=") + m;
    if (const char* c = env("OMPI_MCA_rmaps_base_cpus_per_rank"); c && *c)
      return std::string("OMPI_MCA_rmaps_base_cpus_per_rank=") + c;
    return "";
  }
  // Started by srun: its binding (--cpu-bind, or the task/affinity plugin's own) holds unless it is none.
  return asked("SLURM_CPU_BIND");
}

std::string reset_affinity_to_cgroup() {
  // A binding someone asked for is kept: only mpirun's default one is widened.
  if (!binding_asked_for([](const char* n) { return std::getenv(n); }).empty()) return "";
  cpu_set_t now, want = cgroup_cpus();
  if (sched_getaffinity(0, sizeof now, &now) != 0) return "";
  if (CPU_EQUAL(&now, &want)) return "";
  cpu_set_t wider;
  CPU_OR(&wider, &now, &want);
  if (!CPU_EQUAL(&wider, &want)) return "";  // the mask holds CPUs outside the cpuset: not ours to change
  if (sched_setaffinity(0, sizeof want, &want) != 0) return "";
  return "CPUs " + cpu_list(now) + " → " + cpu_list(want);
}

}  // namespace rcac::tools
