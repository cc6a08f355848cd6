// pixel_env.cpp — action repeat and frame stacking over Environment. Stops repeating early at an episode's last
// physics step, as dmc2gym does. Must keep the stack layout identical to what replay sampling rebuilds.
#include "actor/pixel_env.h"

#include <cstring>
#include <stdexcept>

namespace rcac {

PixelEnv::PixelEnv(std::string_view task, uint32_t seed, const PixelEnvOptions& options)
    : env_(task, seed), options_(options) {
  if (options.action_repeat < 1) throw std::invalid_argument("action_repeat must be >= 1");
  if (options.frame_stack < 1) throw std::invalid_argument("frame_stack must be >= 1");
  if (options.pixels) {
    renderer_ = std::make_unique<Renderer>(env_.model(), options.size, options.size, options.quality,
                                           options.camera_id);
    stacked_.assign(static_cast<size_t>(options.frame_stack) * frame_bytes(), 0);
  }
}

int PixelEnv::agent_steps_per_episode() const {
  return (env_.episode_steps() + options_.action_repeat - 1) / options_.action_repeat;
}

std::span<const uint8_t> PixelEnv::frame() const {
  if (stacked_.empty()) return {};
  return std::span<const uint8_t>(stacked_).last(frame_bytes());
}

void PixelEnv::render_into_stack(bool fill_all) {
  if (!renderer_) return;
  const size_t fb = frame_bytes();
  uint8_t* newest = stacked_.data() + (options_.frame_stack - 1) * fb;
  if (!fill_all)  // drop the oldest frame: shift the others one slot towards the front
    std::memmove(stacked_.data(), stacked_.data() + fb, (options_.frame_stack - 1) * fb);
  renderer_->render(env_.model(), env_.data(), newest);
  if (fill_all)
    for (int k = 0; k < options_.frame_stack - 1; ++k) std::memcpy(stacked_.data() + k * fb, newest, fb);
}

AgentStep PixelEnv::reset() {
  env_.reset();
  render_into_stack(/*fill_all=*/true);
  return AgentStep{0.0, true, false};
}

AgentStep PixelEnv::step(std::span<const double> action) {
  AgentStep out;
  for (int r = 0; r < options_.action_repeat; ++r) {
    const TimeStep ts = env_.step(action);
    out.reward += ts.reward;
    if (ts.last) {
      out.last = true;
      break;
    }
  }
  render_into_stack(/*fill_all=*/false);
  return out;
}

std::string PixelEnv::snapshot() const {
  const std::string sim = env_.snapshot();
  const uint64_t n = sim.size();
  std::string out(sizeof n, '\0');
  std::memcpy(out.data(), &n, sizeof n);
  out += sim;
  if (!stacked_.empty()) out.append(reinterpret_cast<const char*>(stacked_.data()), stacked_.size());
  return out;
}

void PixelEnv::restore(std::string_view bytes) {
  uint64_t n = 0;
  if (bytes.size() >= sizeof n) std::memcpy(&n, bytes.data(), sizeof n);
  if (bytes.size() < sizeof n || n > bytes.size() - sizeof n || bytes.size() - sizeof n - n != stacked_.size())
    throw std::invalid_argument("an episode snapshot for " + env_.info().name +
                                " does not fit this environment's frame stack (another frame_stack or image_size?)");
  env_.restore(bytes.substr(sizeof n, n));  // checks the task; throws before anything changed
  if (!stacked_.empty()) std::memcpy(stacked_.data(), bytes.data() + sizeof n + n, stacked_.size());  // none: state
}

const uint8_t* replay_payload(const PixelEnv& env, std::vector<uint8_t>& scratch) {
  if (env.options().pixels) return env.frame().data();
  const auto st = env.state();
  scratch.resize(4 * st.size());
  for (size_t i = 0; i < st.size(); ++i) {
    const float f = static_cast<float>(st[i]);
    std::memcpy(scratch.data() + 4 * i, &f, 4);
  }
  return scratch.data();
}

const float* replay_positions(const PixelEnv& env, std::vector<float>& scratch) {
  if (!env.options().pixels) return nullptr;
  const mjModel* m = env.env().model();
  scratch.resize(static_cast<size_t>(m->nq));
  for (int i = 0; i < m->nq; ++i) scratch[i] = static_cast<float>(env.env().data()->qpos[i]);
  return scratch.data();
}

}  // namespace rcac
