# rcac-bench: the throughput benchmarks (env, nn, ipc, system, peak), the Winograd tiles' bf16 error; bench_torch.py times the same update in PyTorch.
add_executable(rcac-bench bench_main.cpp bench_env.cpp bench_nn.cpp bench_ipc.cpp bench_system.cpp bench_peak.cpp
               peak_loops.cpp bench_winograd_error.cpp winograd_tiles.cpp
               ${PROJECT_SOURCE_DIR}/tools/launch/child_process.cpp)
target_link_libraries(rcac-bench PRIVATE rcac_actor rcac_ipc rcac_learner rcac_mpi CLI11::CLI11 nlohmann_json::nlohmann_json)
add_dependencies(rcac-bench rcac-launch)
# The bf16 peak loops in a file of their own, in an AVX-512 + AVX512-BF16 region (run only where cpuid says the CPU
# has it), where the compiler knows the instruction.
if(RCAC_HAVE_MAVX512BF16)
  target_sources(rcac-bench PRIVATE peak_loops_bf16.cpp)
  target_compile_definitions(rcac-bench PRIVATE RCAC_BENCH_BF16_LOOPS)
endif()
