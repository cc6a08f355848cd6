// inspect_main.cpp — rcac-inspect: live runs, read-only.
//   rcac-inspect --list
//   rcac-inspect --clean [RUN]      remove the stale segments of RUN (or of every run whose creator is gone)
//   rcac-inspect RUN [--interval S] [--once] [--json] [--frames DIR]
// Exit status: 0 shown, 1 the run is not live / not attachable (the message says why), 2 bad command line.
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <thread>

#include "ipc/run_id.h"
#include "ipc/segment.h"
#include "tools/cli/cli_parse.h"
#include "tools/inspect/inspect_frames.h"
#include "tools/inspect/inspect_view.h"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rcac-inspect: watch a live run (read-only)"};
  std::string run, frames;
  bool list = false, json = false, once = false, clean = false;
  double interval = 1.0;
  app.add_option("run", run, "the run id (rcac-launch prints it; --list shows the live ones) or the run's folder");
  app.add_flag("--list", list, "list the runs that have segments in /dev/shm");
  app.add_flag("--clean", clean, "remove stale segments (creator gone) of RUN, or of every run when no RUN is named");
  app.add_flag("--json", json, "print one snapshot as JSON (rates over --interval) and exit");
  app.add_flag("--once", once, "print one text snapshot and exit");
  app.add_option("--interval", interval, "seconds between refreshes (and the window of the rates)")
      ->check(CLI::Range(0.05, 3600.0))
      ->capture_default_str();
  app.add_option("--frames", frames, "save the newest frames of each actor and the learner's reconstructions as PNG");
  RCAC_PARSE(app, argc, argv);
  if (list) {
    const auto runs = rcac::tools::describe_runs();
    if (runs.empty()) std::printf("no runs\n");
    for (const auto& r : runs) std::printf("%s\n", r.c_str());
    return 0;
  }
  if (clean) {
    // A run folder names its run's segments (a crashed launch's folder is the natural thing to clean), its ranks'
    // too (<id>-r<k>).
    const bool folder = run.find('/') != std::string::npos || std::filesystem::is_directory(run);
    if (folder) run = rcac::ipc::run_id_for(run);
    auto removed = rcac::ipc::remove_stale_segments(run, !run.empty());
    if (folder)
      for (const auto& s : rcac::ipc::remove_stale_segments(run + "-r")) removed.push_back(s);
    for (const auto& s : removed)
      std::printf("removed %s (stale %s segment; creator pid %lld is gone)\n",
                  rcac::ipc::Segment::name(s.run_id, s.kind).c_str(), rcac::ipc::to_string(s.kind),
                  static_cast<long long>(s.creator_pid));
    if (removed.empty()) std::printf("no stale segments%s\n", run.empty() ? "" : (" of run " + run).c_str());
    return 0;
  }
  if (run.empty()) {
    std::fprintf(stderr, "rcac-inspect: name a run (rcac-inspect --list shows them)\n");
    return 2;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    // A run folder (the natural first try) names the live run whose directory it is.
    if (run.find('/') != std::string::npos || std::filesystem::is_directory(run))
      run = rcac::tools::run_id_of_directory(run);
    rcac::tools::RunView view(run);
    if (!frames.empty()) {
      for (const auto& f : rcac::tools::save_frames(view, frames)) std::printf("wrote %s\n", f.c_str());
      if (!json && !once) return 0;
    }
    view.snapshot();
    if (json) {
      std::this_thread::sleep_for(std::chrono::duration<double>(interval));
      std::cout << view.snapshot().dump(2) << "\n";
      return 0;
    }
    const bool tty = isatty(STDOUT_FILENO);
    for (;;) {
      std::this_thread::sleep_for(std::chrono::duration<double>(interval));
      const auto snap = view.snapshot();
      if (tty && !once) std::printf("\033[H\033[2J");
      std::printf("%s", rcac::tools::render_text(snap).c_str());
      std::fflush(stdout);
      if (once || g_stop.load()) return 0;
      if (snap["state"] == "stopped" || snap["state"] == "failed") return 0;
      if (!view.replay().segment().creator_alive()) {
        std::printf("the run ended\n");
        return 0;
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rcac-inspect: %s\n", e.what());
    return 1;
  }
}
