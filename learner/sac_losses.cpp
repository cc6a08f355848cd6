// sac_losses.cpp — the loss formulas of sac_ae.py (update_critic, update_actor_and_alpha) in float with double
// accumulators. Never reorders a sum with the thread count: everything here is serial and deterministic.
#include "learner/sac_losses.h"

#include <algorithm>

namespace rcac::learner {

void critic_targets(float* y, const float* reward, const float* q1_target, const float* q2_target,
                    const float* log_pi_next, double alpha, double gamma, int B) {
  for (int i = 0; i < B; ++i) {
    const float v = std::min(q1_target[i], q2_target[i]) - static_cast<float>(alpha) * log_pi_next[i];
    y[i] = reward[i] + static_cast<float>(gamma) * v;
  }
}

double critic_loss(float* dq1, float* dq2, const float* q1, const float* q2, const float* y, int B) {
  double l1 = 0, l2 = 0;
  const float g = 2.0f / static_cast<float>(B);
  for (int i = 0; i < B; ++i) {
    const float e1 = q1[i] - y[i], e2 = q2[i] - y[i];
    l1 += static_cast<double>(e1) * e1;
    l2 += static_cast<double>(e2) * e2;
    dq1[i] = g * e1;
    dq2[i] = g * e2;
  }
  return (l1 + l2) / B;
}

double actor_loss(float* dq1, float* dq2, float* d_log_pi, const float* q1, const float* q2, const float* log_pi,
                  double alpha, int B) {
  double loss = 0;
  const float inv = 1.0f / static_cast<float>(B);
  for (int i = 0; i < B; ++i) {
    const float m = std::min(q1[i], q2[i]);
    loss += alpha * log_pi[i] - m;
    if (q1[i] < q2[i]) {
      dq1[i] = -inv, dq2[i] = 0;
    } else if (q2[i] < q1[i]) {
      dq1[i] = 0, dq2[i] = -inv;
    } else {
      dq1[i] = dq2[i] = -0.5f * inv;
    }
    d_log_pi[i] = static_cast<float>(alpha) * inv;
  }
  return loss / B;
}

double alpha_loss(double* d_log_alpha, const float* log_pi, double alpha, double target_entropy, int B) {
  double s = 0;
  for (int i = 0; i < B; ++i) s += -static_cast<double>(log_pi[i]) - target_entropy;
  s /= B;
  *d_log_alpha = alpha * s;  // d(α·s)/d log α = α·s
  return alpha * s;
}

double mean_min_q(const float* q1, const float* q2, int B) {
  double s = 0;
  for (int i = 0; i < B; ++i) s += std::min(q1[i], q2[i]);
  return s / B;
}

}  // namespace rcac::learner
