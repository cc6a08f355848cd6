# tools: the rcac-* executables (and the set-up script beside them).
add_executable(rcac-rollout rollout_main.cpp)
target_link_libraries(rcac-rollout PRIVATE rcac_actor CLI11::CLI11)

add_executable(rcac-bench bench_main.cpp bench_env.cpp bench_nn.cpp bench_ipc.cpp bench_system.cpp child_process.cpp)
target_link_libraries(rcac-bench PRIVATE rcac_actor rcac_ipc rcac_learner rcac_mpi CLI11::CLI11 nlohmann_json::nlohmann_json)

add_executable(rcac-train train_main.cpp train_loop.cpp)
target_link_libraries(rcac-train PRIVATE rcac_actor rcac_learner rcac_mpi rcac_ipc CLI11::CLI11)

add_executable(rcac-learner learner_main.cpp)
target_link_libraries(rcac-learner PRIVATE rcac_actor rcac_learner rcac_mpi CLI11::CLI11)

add_executable(rcac-actor actor_main.cpp)
target_link_libraries(rcac-actor PRIVATE rcac_actor CLI11::CLI11)

add_executable(rcac-launch launch_main.cpp launcher.cpp child_process.cpp segment_guard.cpp)
target_link_libraries(rcac-launch PRIVATE rcac_actor rcac_learner rcac_ipc CLI11::CLI11)
add_dependencies(rcac-launch rcac-learner rcac-actor rcac-inspect)

add_executable(rcac-inspect inspect_main.cpp inspect_view.cpp inspect_frames.cpp)
target_link_libraries(rcac-inspect PRIVATE rcac_ipc rcac_common CLI11::CLI11 nlohmann_json::nlohmann_json)
add_dependencies(rcac-bench rcac-launch)
