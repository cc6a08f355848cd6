# cpu_check.py — whether this machine's CPU has the instructions the rcac binaries in a folder were compiled for.
"""The build writes cpu-needs.txt beside its binaries (tools/CMakeLists.txt: the -march it used and the instructions
that lets the compiler use anywhere, as /proc/cpuinfo names them; an installed prefix keeps it in share/rcac). A
binary built with -march=native on a login node dies with SIGILL on a compute node without those instructions, at
no predictable point; rcac-sweep's Slurm task asks here first and refuses with a message that names what is
missing. Reads files only; never runs a binary."""

import os
import socket

from grid_cells import GridError


class CpuMismatch(GridError):
    """This node's CPU lacks instructions the binaries need."""


def needs_file(bin_dir):
    for path in (os.path.join(bin_dir, "cpu-needs.txt"), os.path.join(bin_dir, "..", "share", "rcac", "cpu-needs.txt")):
        if os.path.exists(path):
            return os.path.normpath(path)
    return None


def read_needs(path):
    """(the build line, [instructions]) of a cpu-needs.txt."""
    build, needs = "?", []
    with open(path, encoding="utf-8") as f:
        for line in f:
            key, _, value = line.partition(":")
            if key == "build":
                build = value.strip()
            elif key == "needs":
                needs = value.split()
    return build, needs


def cpu_flags(cpuinfo="/proc/cpuinfo"):
    """This CPU's instruction flags and model name, from /proc/cpuinfo."""
    flags, model = set(), "?"
    with open(cpuinfo, encoding="utf-8", errors="replace") as f:
        for line in f:
            key, _, value = line.partition(":")
            key = key.strip()
            if key == "flags" and not flags:
                flags = set(value.split())
            elif key == "model name" and model == "?":
                model = value.strip()
    return flags, model


def missing_instructions(bin_dir, cpuinfo="/proc/cpuinfo"):
    """"" where this CPU runs the binaries of bin_dir (or no cpu-needs.txt says what they need: a build older than the
    check); else the message saying which instructions are missing and what to do."""
    path = needs_file(bin_dir)
    if not path:
        return ""
    build, needs = read_needs(path)
    have, model = cpu_flags(cpuinfo)
    missing = [n for n in needs if n not in have]
    if not missing:
        return ""
    return (f"this node ({socket.gethostname()}, {model}) lacks {', '.join(missing)}, which the binaries in {bin_dir} "
            f"were built to use ({build}; {path}): they would die with SIGILL here. Build for the nodes' baseline "
            "instead (cmake --preset cluster: any AVX-512 node; -DRCAC_MARCH=x86-64-v3 for AVX2-only nodes; "
            "docs/cluster.md) or submit to nodes that have them (--sbatch-arg=--constraint=...)")
