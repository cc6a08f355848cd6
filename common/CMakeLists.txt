# rcac_common: code shared by every process that depends on nothing else of ours.
add_library(rcac_common
  config.cpp
  coverage.cpp
  eval_csv.cpp
  logging.cpp
  numpy_random.cpp
  policy.cpp
  png_image.cpp
  project_paths.cpp
  run_folder_lock.cpp
  nn/arena.cpp
  nn/linear.cpp
  nn/conv2d.cpp
  nn/conv_transpose2d.cpp
  nn/kernels/conv3x3_avx512.cpp
  nn/kernels/conv3x3_bf16.cpp
  nn/kernels/gemm_bf16.cpp
  nn/kernels/winograd_bf16.cpp
  nn/kernel_choice.cpp
  nn/kernels/winograd_avx512.cpp
  nn/layer_norm.cpp
  nn/tanh_gaussian.cpp
  nn/init.cpp
  nn/adam.cpp
  nn/serialize.cpp
  nn/modules.cpp
  nn/networks.cpp
)
target_include_directories(rcac_common PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(rcac_common PRIVATE RCAC_HOME_DEFAULT="${RCAC_HOME_DEFAULT}")
target_link_libraries(rcac_common PUBLIC PNG::PNG OpenMP::OpenMP_CXX Eigen3::Eigen yaml-cpp spdlog::spdlog)
# EIGEN_STACK_ALLOCATION_LIMIT: Eigen's temporaries up to 1 MB go on the stack (well inside 8 MB thread stacks);
# GEMM panels of any size live in nn/kernels/gemm.h's per-thread buffers (tests/learner/update_no_alloc_test.cpp).
target_compile_definitions(rcac_common PUBLIC EIGEN_DONT_PARALLELIZE EIGEN_STACK_ALLOCATION_LIMIT=1048576)
target_compile_options(rcac_common PUBLIC -Wno-maybe-uninitialized)  # GCC 12 false positives inside Eigen AVX-512 (also in users of its headers)
# The AVX-512 kernels (nn/kernels/) are compiled for AVX-512 inside regions of their files (avx512_target.h), whatever
# -march the build uses, and run only where cpuid says the CPU has it; the bf16 ones on the CPU's own dot product and
# the AMX ones live in files of their own whose regions add those extensions, where the compiler knows them.
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-mavx512bf16 RCAC_HAVE_MAVX512BF16)
if(RCAC_HAVE_MAVX512BF16)
  target_sources(rcac_common PRIVATE nn/kernels/conv3x3_bf16_native.cpp nn/kernels/gemm_bf16_native.cpp
                                         nn/kernels/winograd_bf16_native.cpp)
  target_compile_definitions(rcac_common PRIVATE RCAC_BF16_NATIVE_TU)
endif()
check_cxx_compiler_flag("-mamx-tile -mamx-bf16" RCAC_HAVE_MAMX)
if(RCAC_HAVE_MAVX512BF16 AND RCAC_HAVE_MAMX)
  target_sources(rcac_common PRIVATE nn/kernels/conv3x3_amx.cpp)
  target_compile_definitions(rcac_common PRIVATE RCAC_BF16_AMX_TU)
endif()
