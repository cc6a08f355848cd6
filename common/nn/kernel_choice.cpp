// kernel_choice.cpp — parses, resolves and applies the config's kernel names (kernel_choice.h). Never changes what
// a name means once a run has written it: a new kernel gets a new name.
#include "common/nn/kernel_choice.h"

#include "common/nn/kernels/conv3x3_avx512.h"

#include <fstream>
#include <stdexcept>
#include <vector>

namespace rcac::nn {

namespace {
std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts(1);
  for (char ch : s) {
    if (ch == sep)
      parts.emplace_back();
    else
      parts.back().push_back(ch);
  }
  return parts;
}
bool parse_impl(const std::string& s, bf16::Impl* i) {
  for (bf16::Impl c : {bf16::Impl::kAmx, bf16::Impl::kNative, bf16::Impl::kEmulated})
    if (s == bf16::impl_name(c)) return *i = c, true;
  return false;
}
}  // namespace

std::string KernelChoice::conv_name() const { return conv3x3_kernel_name(conv); }
std::string KernelChoice::bf16_name() const {
  if (precision != Precision::kBf16) return "none";
  return std::string(bf16::impl_name(impl)) + "/" + bf16::variant_name(variant) + "/" + bf16_layers_name(layers);
}

std::string cpu_model_name() {
  std::ifstream f("/proc/cpuinfo");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("model name", 0) == 0 && line.find(':') != std::string::npos) return line.substr(line.find(':') + 2);
  return "an unnamed CPU";
}

KernelChoice choose_kernels(const std::string& conv_kernel, const std::string& bf16_kernel, Precision p) {
  KernelChoice k;
  k.precision = p;
  if (conv_kernel == "direct")
    k.conv = Conv3x3Kernel::kDirect;
  else if (conv_kernel == "gemm" || (conv_kernel == "auto" && !avx512::available()))
    k.conv = Conv3x3Kernel::kGemm;
  else if (conv_kernel != "auto" && conv_kernel != "winograd")
    throw std::invalid_argument("key 'conv_kernel': '" + conv_kernel + "' is none of auto, winograd, direct, gemm");
  if (k.conv != Conv3x3Kernel::kGemm && !avx512::available())
    throw std::invalid_argument("key 'conv_kernel': " + conv_kernel + " is an AVX-512 kernel, and this CPU (" +
                                cpu_model_name() + ") lacks AVX-512 F, BW, DQ or VL: a run started on it resumes on "
                                "an AVX-512 CPU, or here with --set conv_kernel=gemm (its bits will differ)");
  if (p == Precision::kBf16 && k.conv == Conv3x3Kernel::kGemm && avx512::available())
    throw std::invalid_argument("key 'conv_kernel': gemm is the fp32 portable path; precision bf16 runs the bf16 "
                                "kernels (use auto, winograd or direct)");
  if (p != Precision::kBf16) {
    if (bf16_kernel != "auto" && bf16_kernel != "none")
      throw std::invalid_argument("key 'bf16_kernel': '" + bf16_kernel +
                                  "' names a bf16 kernel, but precision is fp32 (use none or auto)");
    return k;
  }
  if (bf16_kernel == "auto") {
    k.impl = bf16::default_impl();
    k.variant = bf16::auto_variant(k.impl);
    k.layers = auto_bf16_layers();
  } else {
    const std::vector<std::string> parts = split(bf16_kernel, '/');
    if (bf16_kernel == "none")
      throw std::invalid_argument("key 'bf16_kernel': none, but precision is bf16 (name a bf16 kernel, or auto)");
    if (parts.size() != 3 || !parse_impl(parts[0], &k.impl) || !bf16::parse_variant(parts[1], &k.variant) ||
        !parse_bf16_layers(parts[2], &k.layers))
      throw std::invalid_argument("key 'bf16_kernel': '" + bf16_kernel +
                                  "' is not family/variant/layers (family amx, avx512-bf16 or emulated; variant "
                                  "direct or winograd; layers convs or all), none or auto");
    if (k.variant == bf16::Variant::kWinograd)
      throw std::invalid_argument("key 'bf16_kernel': " + bf16_kernel +
                                  ": the bf16 Winograd variant is a measured experiment, not for runs — a whole update "
                                  "on it fails the bf16 mode's accuracy bound (docs/nn.md); name the direct variant, "
                                  "e.g. " + parts[0] + "/direct/" + parts[2] + " (rcac-bench nn --bf16-variant times it)");
    if (k.impl != bf16::Impl::kEmulated && !bf16::missing_isa().empty())
      throw std::invalid_argument("key 'bf16_kernel': " + bf16_kernel + " needs " + bf16::missing_isa());
    if (k.impl == bf16::Impl::kAmx && !bf16::cpu_has_amx())
      throw std::invalid_argument("key 'bf16_kernel': " + bf16_kernel +
                                  " needs AMX-BF16 tiles, which this CPU (or kernel) does not give; a run started "
                                  "on AMX resumes on AMX, or on this machine with --set bf16_kernel=" +
                                  bf16::impl_name(bf16::default_impl()) + "/" + parts[1] + "/" + parts[2] +
                                  " (its bits will differ from the AMX run's)");
  }
  return k;
}

void use_kernels(const KernelChoice& k) {
  set_conv3x3_kernel(k.conv);
  if (k.precision == Precision::kBf16) bf16::set_impl(k.impl), bf16::set_variant(k.variant);
}

}  // namespace rcac::nn
