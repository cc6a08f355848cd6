// bench_common.h — helpers shared by the rcac-bench subcommands: a monotonic clock, the machine's name for
// report headers. Benchmarks only: nothing here may be used on a training path.
#pragma once

#include <chrono>
#include <fstream>
#include <string>
#include <thread>

namespace rcac::bench {

inline double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Runs body() repeatedly for about `seconds` (after one warm-up call); returns calls per second.
template <class F>
double rate(double seconds, F&& body) {
  body();
  long n = 0;
  const double t0 = now_s();
  double t = t0;
  while (t - t0 < seconds) {
    for (int i = 0; i < 16; ++i) body();
    n += 16;
    t = now_s();
  }
  return static_cast<double>(n) / (t - t0);
}

inline std::string cpu_name() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

inline std::string machine_line() {
  return cpu_name() + ", " + std::to_string(std::thread::hardware_concurrency()) + " hardware threads";
}

}  // namespace rcac::bench
