// rcac-rollout — steps a task and prints CSV (episode, step, reward, state observation) to stdout; optionally
// writes the rendered frames as PNG and one contact sheet. Exit 2 on bad usage (unknown task, bad actions).
// Never writes anything but CSV to stdout: messages go to stderr.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "actor/pixel_env.h"
#include "actor/task_defaults.h"
#include "actor/tasks/registry.h"
#include "common/numpy_random.h"
#include "common/png_image.h"
#include "tools/cli/cli_parse.h"

namespace {

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// One action per line, comma-separated; every line must have `size` finite numbers.
std::vector<std::vector<double>> read_actions(const std::string& path, int size) {
  std::ifstream in(path);
  if (!in) throw UsageError("cannot read actions file " + path);
  std::vector<std::vector<double>> actions;
  std::string line;
  for (int lineno = 1; std::getline(in, line); ++lineno) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::vector<double> a;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      size_t used = 0;
      double v;
      try {
        v = std::stod(cell, &used);
      } catch (const std::exception&) {
        throw UsageError(path + ":" + std::to_string(lineno) + ": '" + cell + "' is not a number");
      }
      if (cell.find_first_not_of(" \t\r", used) != std::string::npos)
        throw UsageError(path + ":" + std::to_string(lineno) + ": '" + cell + "' is not a number");
      if (!std::isfinite(v)) throw UsageError(path + ":" + std::to_string(lineno) + ": action is not finite");
      a.push_back(v);
    }
    if (static_cast<int>(a.size()) != size)
      throw UsageError(path + ":" + std::to_string(lineno) + ": expected " + std::to_string(size) +
                       " comma-separated values, got " + std::to_string(a.size()));
    actions.push_back(std::move(a));
  }
  if (actions.empty()) throw UsageError("actions file " + path + " holds no action");
  return actions;
}

void print_row(int episode, int step, double reward, std::span<const double> obs) {
  std::printf("%d,%d,%.17g", episode, step, reward);
  for (double v : obs) std::printf(",%.17g", v);
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rcac-rollout: step a DMC task and print its trajectory as CSV"};
  std::string task, actions_file, policy = "zero", frames_dir, quality = "dmc";
  uint32_t seed = 0;
  int episodes = 1, steps = 0, action_repeat = 0, size = 84;
  app.add_option("--task", task, "task name")->required();
  app.add_option("--seed", seed, "environment seed (dm_control's task random seed)")->required();
  app.add_option("--episodes", episodes, "episodes to run")->check(CLI::Range(1, 1000000));
  app.add_option("--steps", steps, "agent steps per episode (default: the whole episode)")->check(CLI::NonNegativeNumber);
  app.add_option("--action-repeat", action_repeat, "physics control steps per agent step (default: configs/tasks)")
      ->check(CLI::Range(1, 1000));
  auto* actions_opt = app.add_option("--actions", actions_file, "file with one comma-separated action per line");
  app.add_option("--policy", policy, "random | zero")->check(CLI::IsMember({"random", "zero"}))->excludes(actions_opt);
  app.add_option("--frames", frames_dir, "write rendered frames (PNG) and a contact sheet here");
  app.add_option("--quality", quality, "render quality")->check(CLI::IsMember({"dmc", "fast"}));
  app.add_option("--size", size, "frame size in pixels")->check(CLI::Range(16, 1024));
  RCAC_PARSE(app, argc, argv);

  try {
    try {
      rcac::make_task(task);
    } catch (const rcac::UnknownTask& e) {
      throw UsageError(e.what());
    }
    rcac::PixelEnvOptions opt;
    opt.action_repeat = action_repeat > 0 ? action_repeat : rcac::load_task_defaults(task).action_repeat;
    opt.size = size;
    opt.quality = rcac::parse_render_quality(quality);
    opt.pixels = !frames_dir.empty();
    opt.frame_stack = 1;
    rcac::PixelEnv env(task, seed, opt);
    const int nu = env.env().action_size();

    std::vector<std::vector<double>> actions;
    if (!actions_file.empty()) actions = read_actions(actions_file, nu);
    rcac::NumpyRandomState policy_rng(seed ^ 0x5eed5eedU);  // the random policy's own stream, apart from the task's
    if (opt.pixels) std::filesystem::create_directories(frames_dir);

    std::printf("episode,step,reward");
    for (const auto& name : env.env().info().observation_names) std::printf(",%s", name.c_str());
    std::printf("\n");

    std::vector<std::vector<uint8_t>> sheet_frames;
    constexpr size_t kSheetFrames = 64;
    auto save_frame = [&](int e, int s) {
      if (!opt.pixels) return;
      auto hwc = rcac::chw_to_hwc(env.frame(), size, size);
      char name[64];
      std::snprintf(name, sizeof(name), "/ep%03d_step%04d.png", e, s);
      rcac::write_png_rgb(frames_dir + name, hwc, size, size);
      if (sheet_frames.size() < kSheetFrames) sheet_frames.push_back(std::move(hwc));
    };

    const int per_episode = steps > 0 ? std::min(steps, env.agent_steps_per_episode()) : env.agent_steps_per_episode();
    std::vector<double> a(nu, 0.0);
    for (int e = 0; e < episodes; ++e) {
      env.reset();
      print_row(e, 0, 0.0, env.state());
      save_frame(e, 0);
      for (int s = 1; s <= per_episode; ++s) {
        if (!actions.empty()) {
          a = actions[std::min<size_t>(s - 1, actions.size() - 1)];  // restarts each episode; last line repeats
        } else if (policy == "random") {
          for (auto& v : a) v = policy_rng.uniform(-1.0, 1.0);
        }
        const rcac::AgentStep st = env.step(a);
        print_row(e, s, st.reward, env.state());
        save_frame(e, s);
        if (st.last) break;
      }
    }
    if (opt.pixels && !sheet_frames.empty()) {
      int w = 0, h = 0;
      auto sheet = rcac::contact_sheet(sheet_frames, size, size, 8, 2, &w, &h);
      rcac::write_png_rgb(frames_dir + "/contact_sheet.png", sheet, w, h);
      std::fprintf(stderr, "rcac-rollout: frames and contact_sheet.png written to %s\n", frames_dir.c_str());
    }
  } catch (const UsageError& e) {
    std::fprintf(stderr, "rcac-rollout: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "rcac-rollout: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rcac-rollout: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
