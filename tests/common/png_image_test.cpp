// png_image_test.cpp — the PNG writer produces a valid file of the right size, the CHW→HWC conversion keeps
// each channel, and the contact sheet places frame i at its grid cell.
#include <gtest/gtest.h>
#include <png.h>

#include <cstdio>
#include <filesystem>

#include "common/png_image.h"

namespace rcac {
namespace {

TEST(PngImage, WritesAFileLibpngReadsBackPixelForPixel) {
  const int w = 5, h = 3;
  std::vector<uint8_t> rgb(w * h * 3);
  for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<uint8_t>(i * 7);
  const auto path = (std::filesystem::temp_directory_path() / "rcac_png_test.png").string();
  write_png_rgb(path, rgb, w, h);

  png_image img{};
  img.version = PNG_IMAGE_VERSION;
  ASSERT_TRUE(png_image_begin_read_from_file(&img, path.c_str()));
  img.format = PNG_FORMAT_RGB;
  std::vector<uint8_t> back(PNG_IMAGE_SIZE(img));
  ASSERT_TRUE(png_image_finish_read(&img, nullptr, back.data(), 0, nullptr));
  EXPECT_EQ(img.width, static_cast<unsigned>(w));
  EXPECT_EQ(img.height, static_cast<unsigned>(h));
  EXPECT_EQ(back, rgb);
  std::filesystem::remove(path);
}

TEST(PngImage, RejectsABufferOfTheWrongSize) {
  std::vector<uint8_t> rgb(10);
  EXPECT_THROW(write_png_rgb("/tmp/never_written.png", rgb, 4, 4), std::runtime_error);
}

TEST(PngImage, ChwToHwcInterleavesThePlanes) {
  // 2×1 image: R plane {1,2}, G plane {3,4}, B plane {5,6}
  const std::vector<uint8_t> chw = {1, 2, 3, 4, 5, 6};
  EXPECT_EQ(chw_to_hwc(chw, 2, 1), (std::vector<uint8_t>{1, 3, 5, 2, 4, 6}));
}

TEST(PngImage, ContactSheetPutsEachFrameInItsCell) {
  std::vector<std::vector<uint8_t>> frames;
  for (int i = 0; i < 3; ++i) frames.emplace_back(2 * 2 * 3, static_cast<uint8_t>(100 + i));
  int sw = 0, sh = 0;
  const auto sheet = contact_sheet(frames, 2, 2, 2, 1, &sw, &sh);
  EXPECT_EQ(sw, 2 * 2 + 3);
  EXPECT_EQ(sh, 2 * 2 + 3);
  auto px = [&](int x, int y) { return sheet[(y * sw + x) * 3]; };
  EXPECT_EQ(px(1, 1), 100);  // frame 0 at column 0, row 0
  EXPECT_EQ(px(4, 1), 101);  // frame 1 at column 1
  EXPECT_EQ(px(1, 4), 102);  // frame 2 at row 1
  EXPECT_EQ(px(4, 4), 32);   // empty cell stays background
}

}  // namespace
}  // namespace rcac
