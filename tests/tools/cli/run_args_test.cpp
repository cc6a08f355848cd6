// run_args_test.cpp — how --resume resolves the kernels of a saved run (tools/cli/run_args.h): the saved kernels
// are kept, a switch of precision picks the new precision's default kernels, and a config.yaml saved before the
// kernel keys existed resumes on the kernels that ran it. On the real configs/ folder and real run directories.
#include "tools/cli/run_args.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/nn/bf16.h"

namespace rcac::tools {
namespace {

namespace fs = std::filesystem;

// A run directory holding config.yaml as a fresh run with these --set values would save it; without_kernel_keys
// drops the two kernel lines, as an rcac older than the keys wrote the file.
std::string run_dir_with(const std::string& name, const std::vector<std::string>& sets, bool without_kernel_keys) {
  setenv("RCAC_HOME", RCAC_SOURCE_DIR, 1);
  const fs::path dir = fs::path(::testing::TempDir()) / ("run_args_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  RunArgs fresh;
  fresh.sets = sets;
  std::istringstream yaml(to_yaml(fresh.resolve()));
  std::ofstream out(dir / "config.yaml");
  for (std::string line; std::getline(yaml, line);)
    if (!without_kernel_keys || (line.rfind("conv_kernel:", 0) != 0 && line.rfind("bf16_kernel:", 0) != 0))
      out << line << "\n";
  return dir.string();
}
TrainConfig resume(const std::string& dir, const std::vector<std::string>& sets = {}) {
  RunArgs r;
  r.resume = dir;
  r.sets = sets;
  return r.resolve();
}

TEST(RunArgs, ResumeKeepsTheSavedKernelsAndASwitchOfPrecisionPicksTheNewOnes) {
  if (!nn::bf16::missing_isa().empty()) GTEST_SKIP() << "no bf16 here: " << nn::bf16::missing_isa();
  const std::string family = nn::bf16::cpu_has_amx() ? "amx" : "avx512-bf16";
  const std::string fp32 = run_dir_with("fp32", {}, false);
  EXPECT_EQ(resume(fp32).bf16_kernel, "none");
  const TrainConfig to_bf16 = resume(fp32, {"precision=bf16"});
  EXPECT_EQ(to_bf16.precision, "bf16");
  EXPECT_EQ(to_bf16.bf16_kernel, family + "/direct/convs") << "the switch runs bf16's default kernels";
  EXPECT_EQ(resume(fp32, {"precision=bf16", "bf16_kernel=emulated/direct/convs"}).bf16_kernel,
            "emulated/direct/convs")
      << "a switch that names its kernels gets them";
  const std::string bf16 = run_dir_with("bf16", {"precision=bf16", "bf16_kernel=emulated/direct/convs"}, false);
  EXPECT_EQ(resume(bf16).bf16_kernel, "emulated/direct/convs") << "a resume runs the kernels that ran the run";
  const TrainConfig to_fp32 = resume(bf16, {"precision=fp32"});
  EXPECT_EQ(to_fp32.bf16_kernel, "none");
}

TEST(RunArgs, AConfigSavedBeforeTheKernelKeysResumesOnTheKernelsThatRanIt) {
  if (!nn::bf16::missing_isa().empty()) GTEST_SKIP() << "no bf16 here: " << nn::bf16::missing_isa();
  const std::string family = nn::bf16::cpu_has_amx() ? "amx" : "avx512-bf16";
  const std::string old = run_dir_with("old_bf16", {"precision=bf16"}, true);
  std::ifstream in(old + "/config.yaml");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(text.find("bf16_kernel"), std::string::npos) << "the old file has no kernel keys";
  EXPECT_EQ(resume(old).bf16_kernel, family + "/direct/convs") << "the first bf16 mode: convs, direct";
  EXPECT_EQ(resume(old).conv_kernel, "winograd");
  EXPECT_EQ(resume(old, {"bf16_kernel=auto"}).bf16_kernel, family + "/direct/convs")
      << "asking for auto on resume gets today's default";
  EXPECT_EQ(resume(old, {"bf16_kernel=" + family + "/direct/all"}).bf16_kernel, family + "/direct/all")
      << "a resume that names other kernels gets them";
  const std::string old_fp32 = run_dir_with("old_fp32", {}, true);
  EXPECT_EQ(resume(old_fp32, {"precision=bf16"}).bf16_kernel, family + "/direct/convs");
}

}  // namespace
}  // namespace rcac::tools
