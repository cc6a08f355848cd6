# rcac-cpu-check: whether this CPU runs a build (its cpu-needs.txt), for rcac-sweep's Slurm tasks. Compiled for the
# plain x86-64 baseline (the last -march wins) so that it runs on the CPUs it refuses; links nothing of rcac.
add_executable(rcac-cpu-check cpu_check_main.cpp)
target_compile_options(rcac-cpu-check PRIVATE -march=x86-64 -mtune=generic)
