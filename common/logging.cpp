// logging.cpp — console + file sinks; the file sink flushes on every info line so a crash loses nothing logged.
#include "common/logging.h"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include <vector>

namespace rcac {

std::shared_ptr<spdlog::logger> make_logger(const std::string& process, const std::string& file, bool console) {
  std::vector<spdlog::sink_ptr> sinks;
  if (console) {
    auto c = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
    c->set_pattern("%^[%H:%M:%S %n]%$ %v");
    sinks.push_back(c);
  }
  if (!file.empty()) {
    auto f = std::make_shared<spdlog::sinks::basic_file_sink_mt>(file, false);
    f->set_pattern("[%Y-%m-%d %H:%M:%S.%e %n %l] %v");
    sinks.push_back(f);
  }
  auto log = std::make_shared<spdlog::logger>(process, sinks.begin(), sinks.end());
  log->set_level(spdlog::level::info);
  log->flush_on(spdlog::level::info);
  spdlog::set_default_logger(log);
  return log;
}

}  // namespace rcac
