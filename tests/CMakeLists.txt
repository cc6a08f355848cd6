# tests: GoogleTest suites mirroring the source folders, run through ctest. Each test binary gets the
# MuJoCo-warning guard of test_main.cpp. Labels: "unit", "render" (needs OSMesa), "cli" (runs tools), "tsan"
# (threads sharing one mapping: also run under ThreadSanitizer by tools/test.sh --tsan).
include(GoogleTest)

add_library(rcac_test_main STATIC test_main.cpp)
target_link_libraries(rcac_test_main PUBLIC rcac_actor GTest::gtest)

function(rcac_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE rcac_test_main ${T_LIBS})
  target_compile_definitions(${name} PRIVATE RCAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABEL}")  # one label per test
endfunction()

rcac_test(common_numpy_random_test SOURCES common/numpy_random_test.cpp LABEL unit)
rcac_test(common_png_image_test SOURCES common/png_image_test.cpp LABEL unit)
rcac_test(actor_tolerance_test SOURCES actor/tasks/tolerance_test.cpp LABEL unit)
rcac_test(actor_rewards_test SOURCES actor/tasks/rewards_test.cpp LABEL unit)
rcac_test(actor_initial_state_test SOURCES actor/tasks/initial_state_test.cpp LABEL unit)
rcac_test(actor_environment_test SOURCES actor/environment_test.cpp LABEL unit)
rcac_test(actor_reference_models_test SOURCES actor/reference_models_test.cpp LABEL unit)
rcac_test(actor_task_defaults_test SOURCES actor/task_defaults_test.cpp LABEL unit)
rcac_test(actor_renderer_test SOURCES actor/renderer_test.cpp LABEL render)
rcac_test(actor_pixel_env_test SOURCES actor/pixel_env_test.cpp LABEL render)
rcac_test(actor_probe_set_test SOURCES actor/probe_set_test.cpp LABEL render)
rcac_test(tools_rollout_test SOURCES tools/rollout/rollout_test.cpp LABEL cli)
target_compile_definitions(tools_rollout_test PRIVATE RCAC_ROLLOUT_BIN="$<TARGET_FILE:rcac-rollout>")
add_dependencies(tools_rollout_test rcac-rollout)

rcac_test(common_nn_layers_test SOURCES common/nn/layers_test.cpp LABEL unit)
rcac_test(common_nn_networks_test SOURCES common/nn/networks_test.cpp LABEL unit)
rcac_test(common_nn_adam_init_test SOURCES common/nn/adam_init_test.cpp LABEL unit)
rcac_test(common_nn_serialize_test SOURCES common/nn/serialize_test.cpp LABEL unit)
rcac_test(common_nn_determinism_test SOURCES common/nn/determinism_test.cpp LABEL unit)
rcac_test(common_nn_conv_direct_test SOURCES common/nn/kernels/conv_direct_test.cpp LABEL unit)
rcac_test(common_nn_bf16_test SOURCES common/nn/kernels/bf16_test.cpp LABEL unit)
rcac_test(common_nn_gemm_bf16_test SOURCES common/nn/kernels/gemm_bf16_test.cpp LABEL unit)
if(RCAC_HAVE_MAVX512BF16)  # the native family's conversions in a unit of their own, as in the library
  rcac_test(common_nn_bf16_dot_test SOURCES common/nn/kernels/bf16_dot_test.cpp common/nn/kernels/bf16_dot_native.cpp
            LABEL unit)
  target_compile_definitions(common_nn_bf16_dot_test PRIVATE RCAC_BF16_DOT_NATIVE)
else()
  rcac_test(common_nn_bf16_dot_test SOURCES common/nn/kernels/bf16_dot_test.cpp LABEL unit)
endif()

rcac_test(ipc_segment_test SOURCES ipc/segment_test.cpp LABEL unit LIBS rcac_ipc)
rcac_test(ipc_replay_test SOURCES ipc/replay_test.cpp LABEL unit LIBS rcac_ipc)
rcac_test(ipc_fuzz_threads_test SOURCES ipc/fuzz_threads_test.cpp LABEL tsan LIBS rcac_ipc)
rcac_test(ipc_processes_test SOURCES ipc/processes_test.cpp LABEL unit LIBS rcac_ipc)
rcac_test(ipc_weight_board_test SOURCES ipc/weight_board_test.cpp LABEL unit LIBS rcac_ipc)
rcac_test(ipc_limiter_test SOURCES ipc/limiter_test.cpp LABEL unit LIBS rcac_ipc)
rcac_test(ipc_gallery_test SOURCES ipc/gallery_test.cpp LABEL unit LIBS rcac_ipc)
rcac_test(learner_update_no_alloc_test SOURCES learner/update_no_alloc_test.cpp LABEL unit LIBS rcac_learner)

rcac_test(common_config_test SOURCES common/config_test.cpp LABEL unit)
rcac_test(common_coverage_test SOURCES common/coverage_test.cpp LABEL unit)
rcac_test(common_run_folder_lock_test SOURCES common/run_folder_lock_test.cpp LABEL unit)
rcac_test(learner_sac_losses_test SOURCES learner/sac_losses_test.cpp LABEL unit LIBS rcac_learner)
rcac_test(learner_rae_loss_test SOURCES learner/rae_loss_test.cpp LABEL unit LIBS rcac_learner)
rcac_test(learner_rcac_update_test SOURCES learner/rcac_update_test.cpp LABEL unit LIBS rcac_learner)
rcac_test(learner_diagnostics_test SOURCES learner/diagnostics_test.cpp LABEL unit LIBS rcac_learner)
rcac_test(learner_checkpoint_test SOURCES learner/checkpoint_test.cpp LABEL unit LIBS rcac_learner)
rcac_test(tools_train_test SOURCES tools/train/train_test.cpp LABEL cli LIBS rcac_learner)
target_compile_definitions(tools_train_test PRIVATE RCAC_TRAIN_BIN="$<TARGET_FILE:rcac-train>"
                                                   RCAC_MPIEXEC="${MPIEXEC_EXECUTABLE}")
add_dependencies(tools_train_test rcac-train)
rcac_test(learner_process_test SOURCES learner/learner_process_test.cpp LABEL cli LIBS rcac_learner)
target_compile_definitions(learner_process_test PRIVATE RCAC_LEARNER_BIN="$<TARGET_FILE:rcac-learner>")
add_dependencies(learner_process_test rcac-learner)
rcac_test(tools_launch_test SOURCES tools/launch/launch_test.cpp LABEL cli LIBS rcac_learner nlohmann_json::nlohmann_json)
target_compile_definitions(tools_launch_test PRIVATE RCAC_LAUNCH_BIN="$<TARGET_FILE:rcac-launch>"
                                                    RCAC_INSPECT_BIN="$<TARGET_FILE:rcac-inspect>")
add_dependencies(tools_launch_test rcac-launch rcac-inspect rcac-learner rcac-actor)
rcac_test(tools_rank_env_test SOURCES tools/launch/rank_env_test.cpp LABEL unit)
rcac_test(tools_cpu_binding_test SOURCES tools/launch/cpu_binding_test.cpp ${PROJECT_SOURCE_DIR}/tools/launch/cpu_binding.cpp LABEL unit)
rcac_test(tools_launch_resume_test SOURCES tools/launch/launch_resume_test.cpp ${PROJECT_SOURCE_DIR}/tools/launch/launch_resume.cpp LABEL unit LIBS rcac_learner)
rcac_test(tools_resume_agreement_test SOURCES tools/launch/resume_agreement_test.cpp
          ${PROJECT_SOURCE_DIR}/tools/launch/resume_agreement.cpp LABEL unit LIBS rcac_learner)
rcac_test(tools_early_learner_test SOURCES tools/launch/early_learner_test.cpp
          ${PROJECT_SOURCE_DIR}/tools/launch/early_learner.cpp ${PROJECT_SOURCE_DIR}/tools/launch/resume_agreement.cpp
          ${PROJECT_SOURCE_DIR}/tools/launch/child_process.cpp LABEL unit LIBS rcac_learner)
rcac_test(tools_format_test SOURCES tools/cli/format_test.cpp LABEL unit)
rcac_test(tools_winograd_tiles_test SOURCES tools/bench/winograd_tiles_test.cpp
          ${PROJECT_SOURCE_DIR}/tools/bench/winograd_tiles.cpp LABEL unit)
rcac_test(tools_winograd_error_test SOURCES tools/bench/winograd_error_test.cpp LABEL cli LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(tools_winograd_error_test PRIVATE RCAC_BENCH_BIN="$<TARGET_FILE:rcac-bench>")
add_dependencies(tools_winograd_error_test rcac-bench)
rcac_test(tools_run_args_test SOURCES tools/cli/run_args_test.cpp LABEL unit LIBS CLI11::CLI11)
rcac_test(tools_inspect_view_test SOURCES tools/inspect/inspect_view_test.cpp ${PROJECT_SOURCE_DIR}/tools/inspect/inspect_view.cpp LABEL unit
          LIBS rcac_ipc nlohmann_json::nlohmann_json)
# mpirun -np 2 rcac-launch on loopback (the test sets OpenMPI's allow-run-as-root variables for its children).
rcac_test(tools_launch_ranks_test SOURCES tools/launch/launch_ranks_test.cpp LABEL mpi LIBS rcac_learner nlohmann_json::nlohmann_json)
target_compile_definitions(tools_launch_ranks_test PRIVATE RCAC_LAUNCH_BIN="$<TARGET_FILE:rcac-launch>"
                                                          RCAC_INSPECT_BIN="$<TARGET_FILE:rcac-inspect>"
                                                          RCAC_MPIEXEC="${MPIEXEC_EXECUTABLE}")
add_dependencies(tools_launch_ranks_test rcac-launch rcac-inspect rcac-learner rcac-actor)

# The plotting tools (Python + Debian's python3-matplotlib), on runs the test generates and one rcac-train makes.
add_test(NAME tools_plot_test COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/analysis/plot_test.py)
set_tests_properties(tools_plot_test PROPERTIES LABELS cli
  ENVIRONMENT "RCAC_TOOLS_DIR=${PROJECT_SOURCE_DIR}/tools;RCAC_TRAIN_BIN=$<TARGET_FILE:rcac-train>")
# rcac-sweep (Python + Debian's python3-yaml) on a grid of tiny runs of the real rcac-train.
add_test(NAME tools_sweep_test COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/analysis/sweep_test.py)
set_tests_properties(tools_sweep_test PROPERTIES LABELS cli
  ENVIRONMENT "RCAC_TOOLS_DIR=${PROJECT_SOURCE_DIR}/tools;RCAC_BIN_DIR=$<TARGET_FILE_DIR:rcac-train>")

# cmake --install into a temporary prefix and the tools run from there (PATH = the prefix's bin only).
add_test(NAME tools_install_test COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/install_test.py
         ${CMAKE_COMMAND} ${CMAKE_BINARY_DIR})
set_tests_properties(tools_install_test PROPERTIES LABELS cli)

# rcac-sweep --slurm against a real one-node Slurm the test starts itself (tools/slurm-local.sh); label "slurm",
# which tools/test.sh --asan leaves out (it tests the Python runner and the scheduler, not sanitised code).
add_test(NAME tools_slurm_test COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/analysis/slurm_test.py)
set_tests_properties(tools_slurm_test PROPERTIES LABELS slurm TIMEOUT 1500 SKIP_RETURN_CODE 77
  ENVIRONMENT "RCAC_TOOLS_DIR=${PROJECT_SOURCE_DIR}/tools;RCAC_BIN_DIR=$<TARGET_FILE_DIR:rcac-train>")

# A build for an older baseline (the cluster preset): AVX-512 only in the kernels' regions, and the build run on a
# CPU without AVX-512 under qemu-user (label "portable"; skipped where the build's own -march has AVX-512).
add_test(NAME tools_portable_build_test
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/portable_build_test.py
                 $<TARGET_FILE_DIR:rcac-train> $<TARGET_FILE_DIR:common_nn_conv_direct_test>
                 "$<TARGET_OBJECTS:rcac_common>"
         COMMAND_EXPAND_LISTS)
set_tests_properties(tools_portable_build_test PROPERTIES LABELS portable SKIP_RETURN_CODE 77 TIMEOUT 1800)

# The data-parallel learner over two real MPI ranks on loopback. OpenMPI refuses to start as root unless these two
# variables are set: set here, for this test only, never in a user's environment.
add_executable(learner_data_parallel_test learner/data_parallel_test.cpp)
target_link_libraries(learner_data_parallel_test PRIVATE rcac_mpi GTest::gtest)
add_test(NAME learner_data_parallel_test
         COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe -np 2 $<TARGET_FILE:learner_data_parallel_test>)
add_test(NAME learner_data_parallel_3_ranks_test
         COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe -np 3 $<TARGET_FILE:learner_data_parallel_test>
                 --gtest_filter=-*DoesNotSplit*)
set_tests_properties(learner_data_parallel_test learner_data_parallel_3_ranks_test PROPERTIES LABELS mpi TIMEOUT 300
  ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMP_NUM_THREADS=1;ASAN_OPTIONS=detect_leaks=0")

# rcac-cpu-check (the Slurm tasks' CPU check) against this machine's CPU and kernel.
rcac_test(tools_cpu_check_test SOURCES tools/cpu/cpu_check_test.cpp LABEL cli)
target_compile_definitions(tools_cpu_check_test PRIVATE RCAC_CPU_CHECK_BIN="$<TARGET_FILE:rcac-cpu-check>")
add_dependencies(tools_cpu_check_test rcac-cpu-check)
