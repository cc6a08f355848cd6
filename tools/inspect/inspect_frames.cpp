// inspect_frames.cpp — frames out of a live replay (copied under the sequence-word check) and the gallery board.
#include "tools/inspect/inspect_frames.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "common/png_image.h"
#include "ipc/gallery.h"

namespace rcac::tools {

std::vector<std::string> save_frames(RunView& view, const std::string& dir) {
  std::filesystem::create_directories(dir);
  std::vector<std::string> files;
  ipc::Replay& replay = view.replay();
  const ipc::ReplayHeader& h = replay.header();
  if (h.state_dim == 0) {
    const int H = static_cast<int>(h.height), W = static_cast<int>(h.width);
    const size_t fb = h.frame_bytes;
    ipc::ReplaySampler reader(replay, 1);
    ipc::SampleBatch b;
    reader.prepare(b, 1);
    for (uint32_t l = 0; l < h.lanes; ++l) {
      const uint64_t committed = replay.committed(l);
      bool got = false;
      for (uint64_t k = committed; k > 0 && k + 8 > committed && !got;) got = reader.read(l, --k, b, 0);
      if (!got) continue;
      std::vector<std::vector<uint8_t>> frames;
      for (uint32_t p = 0; p < h.frame_stack; ++p)
        frames.push_back(chw_to_hwc({b.next_obs.data() + p * fb, fb}, W, H));
      int sw = 0, sh = 0;
      const auto sheet = contact_sheet(frames, W, H, static_cast<int>(h.frame_stack), 2, &sw, &sh);
      const std::string path = dir + "/actor-" + std::to_string(l) + ".png";
      write_png_rgb(path, sheet, sw, sh);
      files.push_back(path);
    }
  }
  if (ipc::WeightBoard* g = view.gallery()) {
    ipc::WeightSnapshot snap(*g);
    if (snap.refresh()) {
      const ipc::Gallery gal = ipc::unpack_gallery(snap.weights());
      std::vector<std::vector<uint8_t>> tiles;
      const std::string csv_path = dir + "/gallery.csv";
      std::ofstream csv(csv_path);
      csv << "row,rank,lane,index,r_cure,update\n";
      int row = 0;
      for (const auto& it : gal.items) {
        tiles.push_back(chw_to_hwc(it.frame, gal.width, gal.height));
        tiles.push_back(chw_to_hwc(it.reconstruction, gal.width, gal.height));
        const std::string item = dir + "/item-" + std::to_string(row);
        write_png_rgb(item + "-frame.png", tiles[tiles.size() - 2], gal.width, gal.height);
        write_png_rgb(item + "-reconstruction.png", tiles.back(), gal.width, gal.height);
        csv << row++ << "," << it.rank << "," << it.lane << "," << it.index << "," << it.r_cure << "," << gal.update << "\n";
      }
      if (!tiles.empty()) {
        int sw = 0, sh = 0;
        const auto sheet = contact_sheet(tiles, gal.width, gal.height, 2, 2, &sw, &sh);
        write_png_rgb(dir + "/gallery.png", sheet, sw, sh);
        files.push_back(dir + "/gallery.png");
        files.push_back(csv_path);
      }
    }
  }
  return files;
}

}  // namespace rcac::tools
