// png_image.cpp — libpng writer and the contact-sheet tiler. No global state; no partial files left behind
// on success paths (the file is written whole or an exception names the path).
#include "common/png_image.h"

#include <png.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <stdexcept>

namespace rcac {

void write_png_rgb(const std::string& path, std::span<const uint8_t> rgb, int width, int height) {
  if (width <= 0 || height <= 0 || rgb.size() != static_cast<size_t>(width) * height * 3)
    throw std::runtime_error("write_png_rgb: buffer size does not match " + std::to_string(width) + "x" +
                             std::to_string(height) + "x3 for " + path);
  std::unique_ptr<FILE, int (*)(FILE*)> file(std::fopen(path.c_str(), "wb"), &std::fclose);
  if (!file) throw std::runtime_error("cannot open " + path + " for writing");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error("libpng could not allocate its structures");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error("libpng failed while writing " + path);
  }
  png_init_io(png, file.get());
  png_set_IHDR(png, info, width, height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < height; ++y)
    png_write_row(png, const_cast<png_bytep>(rgb.data() + static_cast<size_t>(y) * width * 3));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
}

std::vector<uint8_t> chw_to_hwc(std::span<const uint8_t> chw, int width, int height) {
  const size_t plane = static_cast<size_t>(width) * height;
  if (chw.size() != plane * 3) throw std::runtime_error("chw_to_hwc: expected a 3-channel frame");
  std::vector<uint8_t> hwc(plane * 3);
  for (size_t p = 0; p < plane; ++p)
    for (size_t c = 0; c < 3; ++c) hwc[p * 3 + c] = chw[c * plane + p];
  return hwc;
}

std::vector<uint8_t> contact_sheet(const std::vector<std::vector<uint8_t>>& frames, int width, int height,
                                   int columns, int gap, int* sheet_width, int* sheet_height) {
  const int n = static_cast<int>(frames.size());
  const int cols = std::max(1, std::min(columns, n));
  const int rows = (n + cols - 1) / cols;
  const int sw = cols * width + (cols + 1) * gap;
  const int sh = rows * height + (rows + 1) * gap;
  std::vector<uint8_t> sheet(static_cast<size_t>(sw) * sh * 3, 32);
  for (int i = 0; i < n; ++i) {
    const int x0 = gap + (i % cols) * (width + gap);
    const int y0 = gap + (i / cols) * (height + gap);
    for (int y = 0; y < height; ++y)
      std::copy_n(frames[i].data() + static_cast<size_t>(y) * width * 3, width * 3,
                  sheet.data() + (static_cast<size_t>(y0 + y) * sw + x0) * 3);
  }
  *sheet_width = sw;
  *sheet_height = sh;
  return sheet;
}

}  // namespace rcac
