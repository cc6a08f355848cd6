// renderer.cpp — dm_control's render path (mjv_updateScene with a fixed camera, mjr_render off-screen,
// mjr_readPixels, vertical flip) on OSMesa. Must never allocate per frame.
#include "actor/renderer.h"

#include <stdexcept>
#include <string>

#include "actor/mujoco_runtime.h"
#include "actor/osmesa_context.h"

namespace rcac {

RenderQuality parse_render_quality(std::string_view name) {
  if (name == "dmc") return RenderQuality::kDmc;
  if (name == "fast") return RenderQuality::kFast;
  throw std::invalid_argument("unknown render quality '" + std::string(name) + "' (valid: dmc, fast)");
}
const char* to_string(RenderQuality q) { return q == RenderQuality::kDmc ? "dmc" : "fast"; }

Renderer::Renderer(mjModel* m, int width, int height, RenderQuality quality, int camera_id)
    : width_(width), height_(height), quality_(quality) {
  install_mujoco_handlers();
  if (width <= 0 || height <= 0 || width > 4096 || height > 4096)
    throw std::invalid_argument("render size must be 1..4096 pixels, got " + std::to_string(width) + "x" +
                                std::to_string(height));
  if (camera_id < 0 || camera_id >= m->ncam)
    throw std::invalid_argument("model has no camera " + std::to_string(camera_id));
  osmesa_make_current(width, height);

  m->vis.global.offwidth = width;  // the off-screen buffer is sized to the image
  m->vis.global.offheight = height;
  m->vis.quality.offsamples = quality == RenderQuality::kDmc ? 4 : 0;

  mjv_defaultScene(&scene_);
  mjv_defaultCamera(&camera_);
  mjv_defaultOption(&option_);
  mjr_defaultContext(&context_);
  option_.flags[mjVIS_RANGEFINDER] = 0;  // dm_control switches the rangefinder rays off
  camera_.type = mjCAMERA_FIXED;
  camera_.fixedcamid = camera_id;

  mjv_makeScene(m, &scene_, 1000);  // dm_control's max_geom
  mjr_makeContext(m, &context_, mjFONTSCALE_50);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  if (context_.currentBuffer != mjFB_OFFSCREEN) throw std::runtime_error("off-screen rendering is not supported");
  if (quality == RenderQuality::kFast) {
    scene_.flags[mjRND_SHADOW] = 0;
    scene_.flags[mjRND_REFLECTION] = 0;
  }
  rgb_ = new unsigned char[static_cast<size_t>(width) * height * 3];
}

Renderer::~Renderer() {
  delete[] rgb_;
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
}

void Renderer::render(const mjModel* m, mjData* d, uint8_t* out_chw) {
  osmesa_make_current(width_, height_);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  const mjrRect viewport = {0, 0, width_, height_};
  mjv_updateScene(m, d, &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
  mjr_render(viewport, &scene_, &context_);
  mjr_readPixels(rgb_, nullptr, viewport, &context_);
  // GL rows run bottom to top: flip while splitting into channel planes.
  const size_t plane = static_cast<size_t>(width_) * height_;
  for (int y = 0; y < height_; ++y) {
    const unsigned char* src = rgb_ + static_cast<size_t>(height_ - 1 - y) * width_ * 3;
    const size_t row = static_cast<size_t>(y) * width_;
    for (int x = 0; x < width_; ++x) {
      out_chw[row + x] = src[3 * x + 0];
      out_chw[plane + row + x] = src[3 * x + 1];
      out_chw[2 * plane + row + x] = src[3 * x + 2];
    }
  }
}

}  // namespace rcac
