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
