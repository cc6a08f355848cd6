// kernel_choice.h — the names a run's config gives its kernels, so that config.yaml says which kernels ran it and a
// config that names a kernel runs that one: `conv_kernel` (the fp32 stride-1 3×3 kernel: winograd or direct) and
// `bf16_kernel` (none for fp32 runs, else family/variant/layers — amx, avx512-bf16 or emulated; direct or winograd;
// convs or all, bf16.h's Bf16Layers). "auto" stands for this machine's default and is resolved once, at start. Never picks
// a kernel the CPU lacks: a name this machine cannot run is an error that says why.
#pragma once

#include <string>

#include "common/nn/bf16.h"
#include "common/nn/conv2d.h"

namespace rcac::nn {

struct KernelChoice {
  Conv3x3Kernel conv = Conv3x3Kernel::kWinograd;
  Precision precision = Precision::kFp32;
  bf16::Impl impl = bf16::Impl::kEmulated;  // with kBf16
  Bf16Layers layers = Bf16Layers::kAll;     // with kBf16
  bf16::Variant variant = bf16::Variant::kDirect;  // with kBf16: the stride-1 3×3 kernel
  std::string conv_name() const;             // "winograd"
  std::string bf16_name() const;             // "none", or e.g. "avx512-bf16/direct/all"
};

// The choice the names give (either may be "auto"), for a learner of precision p on this machine. Throws
// std::invalid_argument naming the key and the reason (an unknown name, a bf16 kernel for fp32 or none for bf16,
// a family this CPU lacks).
// /proc/cpuinfo's model name (for messages).
std::string cpu_model_name();
KernelChoice choose_kernels(const std::string& conv_kernel, const std::string& bf16_kernel, Precision p);

// Makes the choice the process's: the fp32 stride-1 kernel and the bf16 implementation (both process-wide).
void use_kernels(const KernelChoice& k);

}  // namespace rcac::nn
