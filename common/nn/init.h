// init.h — SAC-AE's weight_init: orthogonal Linear weights (torch.nn.init.orthogonal_), zero biases, and
// delta-orthogonal 3×3 kernels (only the centre tap non-zero, an orthogonal matrix with gain √2). Draws from
// NumpyRandomState so a seed gives the same networks on every machine. Never touches gradients.
#pragma once

#include "common/numpy_random.h"

namespace rcac::nn {

// w: rows×cols, row-major. Rows are orthonormal (rows ≤ cols) or columns are (rows > cols), times gain.
template <class T>
void orthogonal_init(T* w, int rows, int cols, double gain, NumpyRandomState& rng);
// w: [a, b, 3, 3]; zero except w[:, :, 1, 1] = orthogonal(a×b)·gain. For Conv2d a = out, b = in; for
// ConvTranspose2d a = in, b = out (PyTorch's layouts).
template <class T>
void delta_orthogonal_init(T* w, int a, int b, double gain, NumpyRandomState& rng);

inline constexpr double kReluGain = 1.4142135623730951;  // calculate_gain('relu') = √2

}  // namespace rcac::nn
