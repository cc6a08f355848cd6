// cpu_check_main.cpp — rcac-cpu-check NEEDS_FILE: does this CPU (and its OS) have every instruction set a build's
// cpu-needs.txt names? Asks the CPU itself (cpuid, and xgetbv for the register state the OS saves), not
// /proc/cpuinfo, which a virtual machine may leave incomplete (LZCNT without its `abm` flag, for one).
// Exit status: 0 all present; 1 something missing (each missing name on stdout, one per line; a name this table
// does not know counts as missing); 2 the file cannot be read. Built for the plain x86-64 baseline, whatever the
// rest of the build's -march, so that it runs on the very CPUs it has to refuse; it must never link rcac's libraries.
#include <cpuid.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Bit {
  const char* name;  // as /proc/cpuinfo spells it
  unsigned leaf, sub;
  int reg;           // 0 EAX, 1 EBX, 2 ECX, 3 EDX
  int bit;
  int state;         // register state the OS must save: 0 none, 1 AVX (XCR0 1,2), 2 AVX-512 (5,6,7), 3 AMX (17,18)
};

constexpr Bit kBits[] = {
    {"pni", 1, 0, 2, 0, 0},          {"pclmulqdq", 1, 0, 2, 1, 0},    {"ssse3", 1, 0, 2, 9, 0},
    {"fma", 1, 0, 2, 12, 1},         {"sse4_1", 1, 0, 2, 19, 0},      {"sse4_2", 1, 0, 2, 20, 0},
    {"movbe", 1, 0, 2, 22, 0},       {"popcnt", 1, 0, 2, 23, 0},      {"aes", 1, 0, 2, 25, 0},
    {"avx", 1, 0, 2, 28, 1},         {"f16c", 1, 0, 2, 29, 1},        {"bmi1", 7, 0, 1, 3, 0},
    {"avx2", 7, 0, 1, 5, 1},         {"bmi2", 7, 0, 1, 8, 0},         {"avx512f", 7, 0, 1, 16, 2},
    {"avx512dq", 7, 0, 1, 17, 2},    {"adx", 7, 0, 1, 19, 0},         {"avx512ifma", 7, 0, 1, 21, 2},
    {"avx512cd", 7, 0, 1, 28, 2},    {"sha_ni", 7, 0, 1, 29, 0},      {"avx512bw", 7, 0, 1, 30, 2},
    {"avx512vl", 7, 0, 1, 31, 2},    {"avx512vbmi", 7, 0, 2, 1, 2},   {"avx512_vbmi2", 7, 0, 2, 6, 2},
    {"gfni", 7, 0, 2, 8, 0},         {"vaes", 7, 0, 2, 9, 1},         {"vpclmulqdq", 7, 0, 2, 10, 1},
    {"avx512_vnni", 7, 0, 2, 11, 2}, {"avx512_bitalg", 7, 0, 2, 12, 2}, {"avx512_vpopcntdq", 7, 0, 2, 14, 2},
    {"amx_bf16", 7, 0, 3, 22, 3},    {"avx512_fp16", 7, 0, 3, 23, 2}, {"amx_tile", 7, 0, 3, 24, 3},
    {"amx_int8", 7, 0, 3, 25, 3},    {"avx_vnni", 7, 1, 0, 4, 1},     {"avx512_bf16", 7, 1, 0, 5, 2},
    {"abm", 0x80000001u, 0, 2, 5, 0},
};

uint64_t xcr0() {
  unsigned a, b, c, d;
  if (!__get_cpuid(1, &a, &b, &c, &d) || !(c & (1u << 27))) return 0;  // no OSXSAVE: no extended state
  uint32_t lo, hi;
  __asm__ volatile("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
  return (static_cast<uint64_t>(hi) << 32) | lo;
}

bool os_saves(int state, uint64_t x) {
  switch (state) {
    case 1: return (x & 0x6) == 0x6;
    case 2: return (x & 0xe6) == 0xe6;
    case 3: return (x & 0x60006) == 0x60006;
    default: return true;
  }
}

// -1 unknown name, 0 absent, 1 present.
int has(const std::string& name, uint64_t x) {
  for (const Bit& b : kBits) {
    if (name != b.name) continue;
    unsigned r[4] = {0, 0, 0, 0};
    if (!__get_cpuid_count(b.leaf, b.sub, &r[0], &r[1], &r[2], &r[3])) return 0;
    return ((r[b.reg] >> b.bit) & 1u) && os_saves(b.state, x) ? 1 : 0;
  }
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && std::string(argv[1]) == "--list") {  // every name this check knows, and whether this CPU has it
    const uint64_t x = xcr0();
    for (const Bit& b : kBits) std::printf("%s %d\n", b.name, has(b.name, x));
    return 0;
  }
  if (argc != 2) {
    std::fprintf(stderr, "usage: rcac-cpu-check NEEDS_FILE (a build's cpu-needs.txt) | --list\n");
    return 2;
  }
  std::ifstream in(argv[1]);
  if (!in) {
    std::fprintf(stderr, "rcac-cpu-check: cannot read %s\n", argv[1]);
    return 2;
  }
  std::vector<std::string> missing;
  const uint64_t x = xcr0();
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("needs:", 0) != 0) continue;
    std::istringstream names(line.substr(6));
    std::string n;
    while (names >> n)
      if (const int h = has(n, x); h != 1) missing.push_back(h < 0 ? n + " (a name rcac-cpu-check does not know)" : n);
  }
  for (const auto& m : missing) std::printf("%s\n", m.c_str());
  return missing.empty() ? 0 : 1;
}
