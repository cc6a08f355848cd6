# tools: the rcac-* executables, one folder per program family (launch/, train/, rollout/, inspect/, bench/), the
# shared CLI helpers (cli/), the Python analysis modules (analysis/) behind the rcac-sweep / rcac-plot /
# rcac-compare entry points, and the user scripts (setup.sh, test.sh, quickstart.sh, rcac-mpirun, slurm-local.sh). Every executable lands in this folder's build directory
# (build/<preset>/tools/rcac-*): rcac-launch starts rcac-learner and rcac-actor from beside itself, and rcac-sweep
# looks for rcac-train there.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_subdirectory(rollout)
add_subdirectory(train)
add_subdirectory(launch)
add_subdirectory(inspect)
add_subdirectory(bench)
