// gallery_test.cpp — the gallery block's layout: pack → unpack gives the items back; a block of another size or
// with an inconsistent header is refused.
#include <gtest/gtest.h>

#include "ipc/gallery.h"

namespace rcac::ipc {
namespace {

TEST(Gallery, PackedItemsUnpackUnchanged) {
  Gallery g;
  g.height = 4, g.width = 6, g.update = 1234;
  for (int k = 0; k < 3; ++k) {
    GalleryItem it;
    it.r_cure = 0.25f * k, it.lane = k, it.index = 1000 + k, it.rank = k;
    for (int i = 0; i < 3 * 4 * 6; ++i) {
      it.frame.push_back(static_cast<uint8_t>(i * 7 + k));
      it.reconstruction.push_back(static_cast<uint8_t>(255 - i - k));
    }
    g.items.push_back(it);
  }
  std::vector<float> block(gallery_floats(4, 6));
  pack_gallery(g, block);
  const Gallery back = unpack_gallery(block);
  EXPECT_EQ(back.height, 4);
  EXPECT_EQ(back.width, 6);
  EXPECT_EQ(back.update, 1234u);
  ASSERT_EQ(back.items.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(back.items[k].r_cure, g.items[k].r_cure);
    EXPECT_EQ(back.items[k].lane, g.items[k].lane);
    EXPECT_EQ(back.items[k].index, g.items[k].index);
    EXPECT_EQ(back.items[k].rank, g.items[k].rank);
    EXPECT_EQ(back.items[k].frame, g.items[k].frame);
    EXPECT_EQ(back.items[k].reconstruction, g.items[k].reconstruction);
  }
}

TEST(Gallery, MismatchedBlocksAreRefused) {
  Gallery g;
  g.height = g.width = 4;
  std::vector<float> wrong(gallery_floats(4, 4) + 1);
  EXPECT_THROW(pack_gallery(g, wrong), std::invalid_argument);
  std::vector<float> block(gallery_floats(4, 4));
  pack_gallery(g, block);
  block[1] = 5;  // the header now claims another size
  EXPECT_THROW(unpack_gallery(block), std::invalid_argument);
}

}  // namespace
}  // namespace rcac::ipc
