# cpu_check.py — whether this machine's CPU has the instructions the rcac binaries in a folder were compiled for.
"""The build writes cpu-needs.txt beside its binaries (tools/CMakeLists.txt: the -march it used and the instruction
sets that lets the compiler use anywhere; an installed prefix keeps it in share/rcac) and builds rcac-cpu-check,
compiled for the plain x86-64 baseline, which asks the CPU itself (cpuid, xgetbv) whether it has each of them —
/proc/cpuinfo is not enough: a virtual machine may leave flags out (LZCNT without `abm`). A binary built with
-march=native on a login node dies with SIGILL on a compute node without those instructions, at no predictable
point; rcac-sweep's Slurm task asks here first and refuses with a message that names what is missing. Runs only
rcac-cpu-check; never an rcac binary."""

import os
import socket
import subprocess

from grid_cells import GridError


class CpuMismatch(GridError):
    """This node's CPU lacks instructions the binaries need."""


def needs_file(bin_dir):
    for path in (os.path.join(bin_dir, "cpu-needs.txt"), os.path.join(bin_dir, "..", "share", "rcac", "cpu-needs.txt")):
        if os.path.exists(path):
            return os.path.normpath(path)
    return None


def the_check(bin_dir):
    """(cpu-needs.txt, rcac-cpu-check) of a build, or (None, None) for a build older than the check."""
    path, check = needs_file(bin_dir), os.path.join(bin_dir, "rcac-cpu-check")
    return (path, check) if path and os.access(check, os.X_OK) else (None, None)


def build_line(path):
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.startswith("build:"):
                return line.split(":", 1)[1].strip()
    return "?"


def cpu_model(cpuinfo="/proc/cpuinfo"):
    try:
        with open(cpuinfo, encoding="utf-8", errors="replace") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "?"


def missing_instructions(bin_dir):
    """"" where this CPU runs the binaries of bin_dir (or the build predates the check: no cpu-needs.txt or no
    rcac-cpu-check beside it); else the message saying which instruction sets are missing and what to do."""
    path, check = the_check(bin_dir)
    if not path:
        return ""
    r = subprocess.run([check, path], capture_output=True, text=True)
    if r.returncode == 0:
        return ""
    if r.returncode != 1:
        return f"rcac-cpu-check could not check {path}: {r.stderr.strip() or f'exit {r.returncode}'}"
    missing = [m for m in r.stdout.splitlines() if m.strip()]
    return (f"this node ({socket.gethostname()}, {cpu_model()}) lacks {', '.join(missing)}, which the binaries in "
            f"{bin_dir} were built to use ({build_line(path)}; {path}): they would die with SIGILL here. Build for "
            "the nodes' baseline instead (cmake --preset cluster: any node with AVX2, the AVX-512 kernels where "
            "a node has them) and point rcac-sweep at it (RCAC_BIN_DIR=<tree>/build/cluster/tools: without it "
            "build/release's binaries are taken; docs/cluster.md), or submit to nodes that have them "
            "(--sbatch-arg=--constraint=...)")


def missing_on_ranks(bin_dir, ranks, threads):
    """missing_instructions on every rank's node of a cell over several ranks (srun, one check per rank), "" where
    all pass."""
    path, check = the_check(bin_dir)
    if not path:
        return ""
    r = subprocess.run(["srun", f"--ntasks={ranks}", f"--cpus-per-task={threads}", "--kill-on-bad-exit=0", "--label",
                        check, path], capture_output=True, text=True)
    if r.returncode == 0:
        return ""
    found = sorted({line.split(":", 1)[1].strip() for line in r.stdout.splitlines() if ":" in line})
    return (f"a rank's node lacks {', '.join(found) or '(see the task log)'}, which the binaries in {bin_dir} were "
            f"built to use ({build_line(path)}; {path}; srun exit {r.returncode}: {r.stderr.strip()[:300]}): they "
            "would die with SIGILL there. Build for the nodes' baseline (cmake --preset cluster, docs/cluster.md) or "
            "submit to nodes that have them (--sbatch-arg=--constraint=...)")
