// cpu_check_test.cpp — rcac-cpu-check as rcac-sweep's Slurm tasks run it: this build's own cpu-needs.txt passes on
// the machine that built it; a name the CPU lacks or the table does not know fails, named; its cpuid table agrees
// with every flag the kernel reports; and the tool itself holds no AVX instruction (it must run where they are absent).
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "tests/tools/run_command.h"

namespace rcac {
namespace {

const std::string kBin = RCAC_CPU_CHECK_BIN;

std::string temp_file(const std::string& name, const std::string& text) {
  const std::string p = ::testing::TempDir() + "/" + name + "-" + std::to_string(::getpid());
  std::ofstream(p) << text;
  return p;
}

TEST(CpuCheck, TheBuildsOwnNeedsPassOnTheMachineThatBuiltIt) {
  const std::string needs = std::filesystem::path(kBin).parent_path().string() + "/cpu-needs.txt";
  ASSERT_TRUE(std::filesystem::exists(needs));
  const auto r = testing::run_command(kBin + " " + needs + " 2>&1");
  EXPECT_EQ(r.status, 0) << r.out;
}

TEST(CpuCheck, AMissingOrUnknownInstructionSetIsNamed) {
  const auto r = testing::run_command(kBin + " " + temp_file("needs", "build: x\nneeds: sse4_2 avx512_imaginary\n"));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.out, "avx512_imaginary (a name rcac-cpu-check does not know)\n");
  EXPECT_EQ(testing::run_command(kBin + " /nonexistent/cpu-needs.txt 2>&1").status, 2);
}

TEST(CpuCheck, ItsTableAgreesWithEveryFlagTheKernelReports) {
  std::ifstream in("/proc/cpuinfo");
  std::string line, flags;
  while (std::getline(in, line))
    if (line.rfind("flags", 0) == 0) {
      flags = " " + line.substr(line.find(':') + 1) + " ";
      break;
    }
  ASSERT_FALSE(flags.empty());
  const auto r = testing::run_command(kBin + " --list");
  ASSERT_EQ(r.status, 0);
  std::istringstream list(r.out);
  std::string name;
  int has = 0, known = 0;
  while (list >> name >> has) {
    ++known;
    // The kernel may leave a flag out (a VM's LZCNT without `abm`), never report one the CPU lacks.
    if (flags.find(" " + name + " ") != std::string::npos) EXPECT_EQ(has, 1) << name;
  }
  EXPECT_GE(known, 30);
}

TEST(CpuCheck, TheToolHoldsNoAvxInstruction) {
  const auto r = testing::run_command("objdump -d " + kBin + " | grep -cE '%(y|z)mm' 2>&1");
  EXPECT_EQ(r.out, "0\n") << "rcac-cpu-check must run on CPUs without AVX";
}

}  // namespace
}  // namespace rcac
