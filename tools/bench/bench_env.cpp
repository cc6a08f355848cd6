// bench_env.cpp — measures, per task: raw mj_step rate, 84×84 render rate in both qualities, and agent steps/s
// through PixelEnv with the task's action repeat. Prints a table (or JSON); never asserts timings.
#include "tools/bench/bench_env.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <vector>

#include "actor/environment.h"
#include "actor/pixel_env.h"
#include "actor/renderer.h"
#include "actor/task_defaults.h"
#include "actor/tasks/registry.h"
#include "common/numpy_random.h"
#include "tools/bench/bench_common.h"

namespace rcac::bench {

double physics_rate(const std::string& task, double seconds) {
  Environment env(task, 1);
  env.reset();
  NumpyRandomState rng(7);
  mjModel* m = env.model();
  mjData* d = env.data();
  const double limit = env.info().time_limit;
  return rate(seconds, [&] {
    for (int i = 0; i < m->nu; ++i) d->ctrl[i] = rng.uniform(-1, 1);
    mj_step(m, d);
    if (d->time > limit) env.reset();
  });
}

double render_rate(const std::string& task, int size, RenderQuality q, double seconds) {
  Environment env(task, 1);
  env.reset();
  Renderer r(env.model(), size, size, q);
  std::vector<uint8_t> frame(3 * size * size);
  std::vector<double> a(env.action_size(), 0.3);
  return rate(seconds, [&] {
    if (env.episode_over()) env.reset();
    env.step(a);  // move the scene a little so no frame repeats exactly
    r.render(env.model(), env.data(), frame.data());
  });
}

namespace {

struct Options {
  double seconds = 1.0;
  int size = 84;
  bool json = false;
  std::vector<std::string> tasks;
};

double agent_rate(const std::string& task, int size, RenderQuality q, double seconds) {
  PixelEnvOptions opt;
  opt.action_repeat = load_task_defaults(task).action_repeat;
  opt.size = size;
  opt.quality = q;
  PixelEnv env(task, 1, opt);
  env.reset();
  NumpyRandomState rng(3);
  std::vector<double> a(env.env().action_size());
  return rate(seconds, [&] {
    for (auto& v : a) v = rng.uniform(-1, 1);
    if (env.step(a).last) env.reset();
  });
}

void run(const Options& o) {
  nlohmann::json out = nlohmann::json::array();
  if (!o.json) {
    std::printf("rcac-bench env — %s; %dx%d frames, %.1f s per measurement, LP_NUM_THREADS=0\n",
                machine_line().c_str(), o.size, o.size, o.seconds);
    std::printf("%-18s %6s %14s %12s %12s %12s %12s\n", "task", "repeat", "physics st/s", "render dmc",
                "render fast", "agent dmc", "agent fast");
  }
  for (const auto& task : o.tasks.empty() ? task_names() : o.tasks) {
    const int repeat = load_task_defaults(task).action_repeat;
    const double phys = physics_rate(task, o.seconds);
    const double rd = render_rate(task, o.size, RenderQuality::kDmc, o.seconds);
    const double rf = render_rate(task, o.size, RenderQuality::kFast, o.seconds);
    const double ad = agent_rate(task, o.size, RenderQuality::kDmc, o.seconds);
    const double af = agent_rate(task, o.size, RenderQuality::kFast, o.seconds);
    if (o.json) {
      out.push_back({{"task", task}, {"action_repeat", repeat}, {"size", o.size},
                     {"physics_steps_per_s", phys}, {"render_fps_dmc", rd}, {"render_fps_fast", rf},
                     {"agent_steps_per_s", ad}, {"agent_steps_per_s_fast", af}, {"machine", machine_line()}});
    } else {
      std::printf("%-18s %6d %14.0f %12.0f %12.0f %12.0f %12.0f\n", task.c_str(), repeat, phys, rd, rf, ad, af);
      std::fflush(stdout);
    }
  }
  if (o.json) std::cout << out.dump(2) << "\n";
}

}  // namespace

void add_env_command(CLI::App& app) {
  auto opts = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("env", "physics steps/s, render frames/s (dmc and fast) and agent steps/s per task");
  cmd->add_option("--seconds", opts->seconds, "seconds per measurement")->check(CLI::Range(0.05, 600.0));
  cmd->add_option("--size", opts->size, "frame size")->check(CLI::Range(16, 1024));
  cmd->add_option("--task", opts->tasks, "only these tasks (repeatable)");
  cmd->add_flag("--json", opts->json, "print a JSON list, one object per task");
  cmd->callback([opts] { run(*opts); });
}

}  // namespace rcac::bench
