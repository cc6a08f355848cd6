// cli_parse.h — how every rcac command line is parsed: CLI11's message on a bad flag, then the documented exit
// status 2 (CLI11's own codes, 105–114, are not ours); --help and --version still exit 0. Never exits by itself.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>

namespace rcac::tools {

// Parses argv into app. Empty when the program should go on; otherwise the status main() returns.
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return std::nullopt;
}

}  // namespace rcac::tools

// CLI11_PARSE's drop-in: return from main() when the command line says so.
#define RCAC_PARSE(app, argc, argv)                                                       \
  if (const auto rcac_parse_status = ::rcac::tools::parse_command_line(app, argc, argv)) \
  return *rcac_parse_status
