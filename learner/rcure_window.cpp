// rcure_window.cpp — the per-state bookkeeping of r_cure by source and its standard errors.
#include "learner/rcure_window.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

namespace rcac::learner {

void RcureWindow::add(const RcacLearner& learner, const ipc::SampleBatch& b) {
  const RcureBySource& batch = learner.last_rcure_by_source();
  totals_.add(batch);
  const auto J = learner.last_rae_objective();
  const auto Jn = learner.last_rae_objective_newest();
  const int B = b.size;
  if (J.size() < static_cast<size_t>(B) || Jn.size() < static_cast<size_t>(B) || b.obs_source.size() != static_cast<size_t>(B))
    return;  // state mode: no r_cure
  const double scale = learner.config().cure_reward_scale;
  for (int i = 0; i < B; ++i) {
    // o's newest frame is the slot before o′'s (SampleBatch::index): one key per transition of the ring.
    const uint64_t key = (static_cast<uint64_t>(b.lane[i]) << 40) | (b.index[i] - 1);
    State& s = states_[key];
    s.sum += scale * J[i], s.sum_new += scale * Jn[i], ++s.n;
    s.source = static_cast<int32_t>(b.obs_source[i]);
  }
}

RcureWindow::Source RcureWindow::of(ActionSource src) const {
  Source out;
  const int want = static_cast<int>(src);
  // In key order: the sums do not depend on the map's layout (a resumed window gives the uninterrupted one's bits).
  std::vector<std::pair<uint64_t, const State*>> mine;
  for (const auto& [key, s] : states_)
    if (s.source == want) mine.emplace_back(key, &s);
  std::sort(mine.begin(), mine.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  double S = 0, Sn = 0;
  int64_t N = 0;
  for (const auto& [key, s] : mine) S += s->sum, Sn += s->sum_new, N += s->n;
  out.states = static_cast<int64_t>(mine.size());
  if (out.states < 2) {
    out.se = out.se_new = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  const double m = S / static_cast<double>(N), mn = Sn / static_cast<double>(N);
  double q = 0, qn = 0;
  for (const auto& [key, s] : mine) {
    const double d = s->sum - static_cast<double>(s->n) * m, dn = s->sum_new - static_cast<double>(s->n) * mn;
    q += d * d, qn += dn * dn;
  }
  const double k = static_cast<double>(out.states);
  out.se = std::sqrt(k / (k - 1) * q) / static_cast<double>(N);
  out.se_new = std::sqrt(k / (k - 1) * qn) / static_cast<double>(N);
  return out;
}

void RcureWindow::clear() {
  totals_ = {};
  states_.clear();
  complete_ = true;
}

std::string RcureWindow::save() const {
  std::vector<std::pair<uint64_t, State>> sorted(states_.begin(), states_.end());
  std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::string out(1 + sorted.size() * (8 + sizeof(State)), '\0');
  out[0] = complete_ ? 1 : 0;
  char* p = out.data() + 1;
  for (const auto& [key, s] : sorted) {
    std::memcpy(p, &key, 8), std::memcpy(p + 8, &s, sizeof(State));
    p += 8 + sizeof(State);
  }
  return out;
}

void RcureWindow::load(const std::string& bytes) {
  constexpr size_t kEntry = 8 + sizeof(State);
  if (bytes.empty() || (bytes.size() - 1) % kEntry != 0)
    throw std::runtime_error("checkpoint entry 'loop.rcure_states' has the wrong size (" + std::to_string(bytes.size()) +
                             " bytes)");
  states_.clear();
  complete_ = bytes[0] != 0;
  for (size_t off = 1; off < bytes.size(); off += kEntry) {
    uint64_t key;
    State s;
    std::memcpy(&key, bytes.data() + off, 8), std::memcpy(&s, bytes.data() + off + 8, sizeof(State));
    if (s.source < 0 || s.source >= kActionSources)
      throw std::runtime_error("checkpoint entry 'loop.rcure_states' holds a source out of range");
    states_[key] = s;
  }
}

}  // namespace rcac::learner
