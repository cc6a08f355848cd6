// renderer.h — off-screen rendering of a model's camera with OSMesa (software GL), one GL context per process.
// Output is 3×H×W uint8, channels first, top row first. Never creates a window and never links libGL.
#pragma once

#include <mujoco/mujoco.h>

#include <cstdint>
#include <string>
#include <string_view>

namespace rcac {

enum class RenderQuality {
  kDmc,   // what the DMC models ask for: 2048 shadow map, 4× multisampling, reflective floor, skybox
  kFast,  // no shadows, no multisampling, no reflection (skybox and textures kept)
};
RenderQuality parse_render_quality(std::string_view name);  // "dmc" | "fast"; throws otherwise
const char* to_string(RenderQuality q);

class Renderer {
 public:
  // Sizes the off-screen buffer to width×height and sets the model's multisampling for `quality`
  // (both visual-only model fields). Throws std::runtime_error if no GL context can be made.
  Renderer(mjModel* m, int width, int height, RenderQuality quality, int camera_id = 0);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders the current state of d; out must hold 3*width*height bytes.
  void render(const mjModel* m, mjData* d, uint8_t* out_chw);

  int width() const { return width_; }
  int height() const { return height_; }

 private:
  int width_, height_;
  RenderQuality quality_;
  mjvScene scene_;
  mjvCamera camera_;
  mjvOption option_;
  mjrContext context_;
  unsigned char* rgb_ = nullptr;  // H×W×3 as GL reads it, bottom row first
};

}  // namespace rcac
