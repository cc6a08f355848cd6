// im2col.h — unfolds 3×3 patches of a C×H×W image on an OH×OW grid with stride s (no padding) into a
// (C·9)×(OH·OW) matrix, and folds such a matrix back (adding). Shared by Conv2d and ConvTranspose2d, which are
// each other's adjoints. Never reads or writes outside the image: callers guarantee (OH−1)s+3 ≤ H.
#pragma once

#include <cstddef>
#include <cstring>

namespace rcac::nn {

template <class T>
inline void im2col3x3(T* cols, const T* img, int C, int H, int W, int OH, int OW, int s) {
  const size_t grid = static_cast<size_t>(OH) * OW;
  for (int c = 0; c < C; ++c)
    for (int ky = 0; ky < 3; ++ky)
      for (int kx = 0; kx < 3; ++kx) {
        T* row = cols + (static_cast<size_t>(c) * 9 + ky * 3 + kx) * grid;
        const T* src = img + static_cast<size_t>(c) * H * W + static_cast<size_t>(ky) * W + kx;
        for (int oy = 0; oy < OH; ++oy) {
          const T* line = src + static_cast<size_t>(oy) * s * W;
          T* dst = row + static_cast<size_t>(oy) * OW;
          if (s == 1) {
            std::memcpy(dst, line, sizeof(T) * OW);
          } else {
            for (int ox = 0; ox < OW; ++ox) dst[ox] = line[ox * s];
          }
        }
      }
}

template <class T>
inline void col2im3x3_add(T* img, const T* cols, int C, int H, int W, int OH, int OW, int s) {
  const size_t grid = static_cast<size_t>(OH) * OW;
  for (int c = 0; c < C; ++c)
    for (int ky = 0; ky < 3; ++ky)
      for (int kx = 0; kx < 3; ++kx) {
        const T* row = cols + (static_cast<size_t>(c) * 9 + ky * 3 + kx) * grid;
        T* dst = img + static_cast<size_t>(c) * H * W + static_cast<size_t>(ky) * W + kx;
        for (int oy = 0; oy < OH; ++oy) {
          T* line = dst + static_cast<size_t>(oy) * s * W;
          const T* src = row + static_cast<size_t>(oy) * OW;
          for (int ox = 0; ox < OW; ++ox) line[ox * s] += src[ox];
        }
      }
}

}  // namespace rcac::nn
