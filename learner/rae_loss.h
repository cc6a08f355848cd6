// rae_loss.h — the regularised autoencoder's objective (SAC-AE's update_decoder, docs/design.md §1 step 1):
//   target(o) = ⌊o / 2^(8−bits)⌋ / 2^bits + U[0,1) / 2^bits − 0.5
//   J_i = mean_pixels (ô_i − target_i)² + λ_z·½‖z_i‖²,   loss = mean_i J_i,   r_cure,i = J_i (detached)
// The noise is counter-based (seed, update, pixel index), so it is the same for any thread count and needs no
// state in checkpoints. Never allocates.
#pragma once

#include <cstddef>
#include <cstdint>

namespace rcac::learner {

// obs: n uint8 pixels → target: n floats. first: the index of obs[0] in the global batch's pixels (even; a
// data-parallel rank's rows start there), so the ranks' targets are the single learner's.
void rae_target(float* target, const uint8_t* obs, size_t n, int bits, uint64_t seed, uint64_t update,
                size_t first = 0);

// The least mean-pixel error any reconstruction can reach on dithered targets: the variance of U[0,1) / 2^bits,
// 1 / (12 · 4^bits) (8.1e-5 at the paper's 5 bits): the expected J and the probe error never go below it.
inline double rae_dither_floor(int bits) { return 1.0 / (12.0 * static_cast<double>(1ull << (2 * bits))); }

// rec, target: B×P; z: B×F. Writes J (B), drec = ∂loss/∂rec (B×P) and dz = ∂loss/∂z from the latent term (B×F).
// Returns mean_i J_i. J_newest (B, optional, a measurement only): the same objective over each sample's pixels from
// newest_from to P alone (the newest frame of a stack: mean over those pixels + the same latent term); it changes
// no other output, and equals J where newest_from is 0.
double rae_loss(float* J, float* drec, float* dz, const float* rec, const float* target, const float* z, int B,
                size_t P, int F, double lambda_z, float* J_newest = nullptr, size_t newest_from = 0);

}  // namespace rcac::learner
