// sac_losses.h — SAC-AE's loss functions as free functions on explicit shapes (B = batch), each returning the loss
// and writing the gradient the networks' backward passes take. No network, no state: the update composes them.
// Must never change a formula without the matching test in tests/learner/sac_losses_test.cpp.
#pragma once

namespace rcac::learner {

// y_i = r_i + γ·(min(Q̄1_i, Q̄2_i) − α·log π(a′_i|o′_i)); DMC never terminates early, so not_done = 1 (SAC-AE).
void critic_targets(float* y, const float* reward, const float* q1_target, const float* q2_target,
                    const float* log_pi_next, double alpha, double gamma, int B);

// mean_i (Q1_i − y_i)² + mean_i (Q2_i − y_i)² (SAC-AE's two F.mse_loss); dq_j = 2(Q_j − y)/B.
double critic_loss(float* dq1, float* dq2, const float* q1, const float* q2, const float* y, int B);

// mean_i (α·log π_i − min(Q1_i, Q2_i)); dQ goes to the smaller head (split evenly on a tie, as torch.min does),
// d log π = α/B.
double actor_loss(float* dq1, float* dq2, float* d_log_pi, const float* q1, const float* q2, const float* log_pi,
                  double alpha, int B);

// mean_i α·(−log π_i − H̄) with log π detached; returns the loss, writes d loss / d log α = α·mean(−log π − H̄).
double alpha_loss(double* d_log_alpha, const float* log_pi, double alpha, double target_entropy, int B);

// Mean of min(Q1, Q2) over the batch (reported as mean Q).
double mean_min_q(const float* q1, const float* q2, int B);

}  // namespace rcac::learner
