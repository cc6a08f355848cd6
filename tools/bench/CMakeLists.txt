# rcac-bench: the throughput benchmarks (env, nn, ipc, system); bench_torch.py times the same update in PyTorch.
add_executable(rcac-bench bench_main.cpp bench_env.cpp bench_nn.cpp bench_ipc.cpp bench_system.cpp
               ${PROJECT_SOURCE_DIR}/tools/launch/child_process.cpp)
target_link_libraries(rcac-bench PRIVATE rcac_actor rcac_ipc rcac_learner rcac_mpi CLI11::CLI11 nlohmann_json::nlohmann_json)
add_dependencies(rcac-bench rcac-launch)
