// pixel_env.h — the agent's view of a task (dmc2gym + FrameStack): action repeat with summed rewards, one
// frame rendered after the last sub-step, and a stack of the last K frames (K×3×H×W uint8, oldest first,
// the first frame repeated after a reset). Pipeline: action → env.step × R → render → push → stacked obs.
// Never renders more than once per agent step.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "actor/environment.h"
#include "actor/renderer.h"

namespace rcac {

struct PixelEnvOptions {
  int action_repeat = 1;
  int frame_stack = 3;
  int size = 84;  // square frames, size×size
  RenderQuality quality = RenderQuality::kDmc;
  bool pixels = true;  // false: state observations only, no renderer (no GL context is made)
  int camera_id = 0;
};

struct AgentStep {
  double reward = 0.0;  // summed over the action repeat
  bool first = false;
  bool last = false;
};

class PixelEnv {
 public:
  PixelEnv(std::string_view task, uint32_t seed, const PixelEnvOptions& options);

  AgentStep reset();
  AgentStep step(std::span<const double> action);

  std::span<const uint8_t> stacked() const { return stacked_; }   // K×3×H×W
  std::span<const uint8_t> frame() const;                         // newest 3×H×W
  std::span<const double> state() const { return env_.observation(); }
  int agent_steps_per_episode() const;  // ceil(episode_steps / action_repeat), dmc2gym's max_episode_steps
  int frame_bytes() const { return 3 * options_.size * options_.size; }
  const PixelEnvOptions& options() const { return options_; }
  Environment& env() { return env_; }
  // Environment::snapshot() and the frame stack: restore() continues the episode bit-identically, frames
  // included (the next frame renders from the restored state). Throws std::invalid_argument on a snapshot made
  // with other options or another task, leaving this object as it was.
  std::string snapshot() const;
  void restore(std::string_view bytes);
  const Environment& env() const { return env_; }

 private:
  void render_into_stack(bool fill_all);
  Environment env_;
  PixelEnvOptions options_;
  std::unique_ptr<Renderer> renderer_;
  std::vector<uint8_t> stacked_;
};

// What a replay slot stores for the current step: the newest frame (pixel runs), or the state vector as float32
// bytes written into `scratch` (state runs, options().pixels false).
const uint8_t* replay_payload(const PixelEnv& env, std::vector<uint8_t>& scratch);
// The physics positions (qpos as floats, written into `scratch`) that a pixel run's replay slot keeps beside its
// frame; null for state runs (their slot's state vector is the state).
const float* replay_positions(const PixelEnv& env, std::vector<float>& scratch);

}  // namespace rcac
