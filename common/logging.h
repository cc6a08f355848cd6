// logging.h — spdlog set-up for every rcac process: one logger writing to the console and to one log file per
// process in the run directory (<run_dir>/<process>.log). Never writes logs anywhere else.
#pragma once

#include <spdlog/spdlog.h>

#include <memory>
#include <string>

namespace rcac {

// file empty: console only. console false: file only. Registered as spdlog's default logger.
std::shared_ptr<spdlog::logger> make_logger(const std::string& process, const std::string& file, bool console = true);

}  // namespace rcac
