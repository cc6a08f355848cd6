// inspect_frames.h — rcac-inspect --frames DIR: the newest stacked frames of every lane (actor-<lane>.png, oldest
// frame left) and the learner's gallery (gallery.png: one row per item, the observed frame left and the decoder's
// reconstruction right; item-<row>-frame.png / -reconstruction.png one by one; gallery.csv: rank, lane, index and
// r_cure of each row — `rcac-plot --gallery DIR` draws them labelled). Reads segments only.
#pragma once

#include <string>
#include <vector>

#include "tools/inspect/inspect_view.h"

namespace rcac::tools {

// Returns the files written. Lanes without a complete transition yet are skipped.
std::vector<std::string> save_frames(RunView& view, const std::string& dir);

}  // namespace rcac::tools
