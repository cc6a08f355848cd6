// gallery.h — what the learner shows of its latest batch: a few observations (the newest frame of o) with the
// decoder's reconstruction and the sample's r_cure (the RAE objective J_i), published on a board of kind kGallery
// as one float block. Layout: [count, height, width, update] then per item [r_cure, lane, index, rank] followed by
// the frame and the reconstruction (3·H·W each, values 0..255). Pure data layout: no I/O, no shared memory here.
#pragma once

#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

namespace rcac::ipc {

inline constexpr int kGalleryItems = 8;

struct GalleryItem {
  float r_cure = 0;
  uint32_t lane = 0;
  uint64_t index = 0;
  int rank = 0;  // 0: a sample of the batch; k > 0: the k-th highest r_cure of the batch
  std::vector<uint8_t> frame, reconstruction;  // 3·H·W, channel-major, top row first
};

struct Gallery {
  int height = 0, width = 0;
  uint64_t update = 0;
  std::vector<GalleryItem> items;
};

inline size_t gallery_floats(int height, int width) {
  return 4 + static_cast<size_t>(kGalleryItems) * (4 + 2 * 3 * static_cast<size_t>(height) * width);
}

inline void pack_gallery(const Gallery& g, std::span<float> out) {
  if (out.size() != gallery_floats(g.height, g.width) || g.items.size() > kGalleryItems)
    throw std::invalid_argument("pack_gallery: wrong block size or too many items");
  const size_t px = 3 * static_cast<size_t>(g.height) * g.width;
  size_t at = 0;
  out[at++] = static_cast<float>(g.items.size());
  out[at++] = static_cast<float>(g.height), out[at++] = static_cast<float>(g.width);
  out[at++] = static_cast<float>(g.update);
  for (const GalleryItem& it : g.items) {
    out[at++] = it.r_cure, out[at++] = static_cast<float>(it.lane), out[at++] = static_cast<float>(it.index);
    out[at++] = static_cast<float>(it.rank);
    for (size_t i = 0; i < px; ++i) out[at + i] = it.frame[i];
    for (size_t i = 0; i < px; ++i) out[at + px + i] = it.reconstruction[i];
    at += 2 * px;
  }
}

inline Gallery unpack_gallery(std::span<const float> in) {
  if (in.size() < 4) throw std::invalid_argument("gallery block too small");
  Gallery g;
  const int n = static_cast<int>(in[0]);
  g.height = static_cast<int>(in[1]), g.width = static_cast<int>(in[2]);
  g.update = static_cast<uint64_t>(in[3]);
  if (n < 0 || n > kGalleryItems || g.height <= 0 || g.width <= 0 || in.size() != gallery_floats(g.height, g.width))
    throw std::invalid_argument("gallery block does not match its own header");
  const size_t px = 3 * static_cast<size_t>(g.height) * g.width;
  size_t at = 4;
  for (int k = 0; k < n; ++k) {
    GalleryItem it;
    it.r_cure = in[at], it.lane = static_cast<uint32_t>(in[at + 1]), it.index = static_cast<uint64_t>(in[at + 2]);
    it.rank = static_cast<int>(in[at + 3]);
    at += 4;
    it.frame.resize(px), it.reconstruction.resize(px);
    for (size_t i = 0; i < px; ++i) it.frame[i] = static_cast<uint8_t>(in[at + i]);
    for (size_t i = 0; i < px; ++i) it.reconstruction[i] = static_cast<uint8_t>(in[at + px + i]);
    at += 2 * px;
    g.items.push_back(std::move(it));
  }
  return g;
}

}  // namespace rcac::ipc
