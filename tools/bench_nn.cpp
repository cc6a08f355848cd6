// bench_nn.cpp — times SAC-AE/RCAC network work on random data. The update schedule is DESIGN.md §1's:
// RAE, task critic, task actor (every 2nd), curious critic, curious actor (every 2nd), soft updates (every 2nd).
// Loss gradients are stand-ins of the right shape (the learner computes the real ones); every network pass,
// backward pass and optimiser step of an update is performed. Prints tables or JSON; never asserts timings.
#include "tools/bench_nn.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "common/config.h"
#include "common/nn/adam.h"
#include "common/nn/networks.h"
#include "common/nn/parallel.h"
#include "common/project_paths.h"
#include "ipc/replay.h"
#include "learner/rcac_update.h"
#include "tools/bench_common.h"

namespace rcac::bench {
namespace {

using namespace rcac::nn;

struct Options {
  int batch = 128, size = 84, threads = 2, action = 2, cycles = 5;
  bool json = false, learner = true;
  std::string kernel = "winograd";  // the stride-1 3×3 kernel: winograd, direct or both
};

// Best of `reps` runs after a warm-up: the least disturbed run on a shared machine.
template <class F>
double time_ms(int reps, F&& f) {
  f();  // warm-up (first-touch of buffers)
  double best = 1e300;
  for (int i = 0; i < reps; ++i) {
    const double t0 = now_s();
    f();
    best = std::min(best, (now_s() - t0) * 1e3);
  }
  return best;
}

struct Models {
  NetConfig c;
  Encoder<float> enc, enc_target;
  Decoder<float> dec;
  Critic<float> task_q, task_q_target, cure_q, cure_q_target;
  Actor<float> task_pi, cure_pi;
  Adam<float> enc_critic_opt, enc_rae_opt, dec_opt, task_q_opt, cure_q_opt, task_pi_opt, cure_pi_opt;
  std::vector<float> x, x_next, eps, act, dq, dz, dz2, drec, da, dlp;
  const float* z_target = nullptr;
  explicit Models(const NetConfig& cfg)
      : c(cfg), enc(c), enc_target(c), dec(c, enc.trunk.shapes()), task_q(c), task_q_target(c), cure_q(c),
        cure_q_target(c), task_pi(c, enc.conv_out_size()), cure_pi(c, enc.conv_out_size()),
        enc_critic_opt(enc.arena.size(), {1e-3}), enc_rae_opt(enc.arena.size(), {1e-3}),
        dec_opt(dec.arena.size(), {1e-3, 0.9, 0.999, 1e-8, 1e-7}), task_q_opt(task_q.arena.size(), {1e-3}),
        cure_q_opt(cure_q.arena.size(), {1e-3}), task_pi_opt(task_pi.arena.size(), {1e-3}),
        cure_pi_opt(cure_pi.arena.size(), {1e-3}) {
    NumpyRandomState rng(1);
    enc.init(rng), dec.init(rng), task_q.init(rng), cure_q.init(rng), task_pi.init(rng), cure_pi.init(rng);
    enc_target.arena.copy_params_from(enc.arena);
    task_q_target.arena.copy_params_from(task_q.arena);
    cure_q_target.arena.copy_params_from(cure_q.arena);
    const int B = c.max_batch, A = c.action_dim;
    std::vector<uint8_t> obs(c.image().size() * B);
    for (auto& o : obs) o = static_cast<uint8_t>(rng.random_sample() * 256);
    x.resize(obs.size()), x_next.resize(obs.size()), drec.resize(obs.size());
    pixels_to_input(x.data(), obs.data(), obs.size());
    pixels_to_input(x_next.data(), obs.data(), obs.size());
    eps.resize(static_cast<size_t>(B) * A), act.resize(eps.size()), da.resize(eps.size());
    for (auto& e : eps) e = static_cast<float>(rng.randn());
    for (auto& a : act) a = static_cast<float>(rng.uniform(-1, 1));
    dq.assign(B, 1.0f / B), dlp.assign(B, 0.1f / B);
    dz.resize(static_cast<size_t>(B) * c.feature_dim), dz2.resize(dz.size());
  }

  void rae(int B) {
    const float* z = enc.forward(x.data(), B);
    const float* rec = dec.forward(z, B);
    const float scale = 2.0f / static_cast<float>(drec.size());
    for (size_t i = 0; i < drec.size(); ++i) drec[i] = scale * (rec[i] - x[i]);
    dec.backward(drec.data(), dz.data(), B);
    enc.backward(dz.data(), B);
    enc_rae_opt.step(enc.arena.params(), enc.arena.grads());
    dec_opt.step(dec.arena.params(), dec.arena.grads());
    enc.arena.zero_grad(), dec.arena.zero_grad();
  }
  // Target: a′ ~ π(o′) on the current conv features, Q̄ on the target encoder; then Q(g_φ(o), a) and backward.
  // encoder_current: the encoder's kept forward state is already g_φ(o) with the current φ (the actor update
  // just ran it and changes no encoder weight), so the critic reuses it instead of running it again.
  void critic(Critic<float>& q, Critic<float>& q_target, Actor<float>& pi, Adam<float>& q_opt, bool target_fresh,
              bool encoder_current, int B) {
    pi.forward(enc.forward_conv_detached(x_next.data(), B), eps.data(), B);
    if (target_fresh) z_target = enc_target.forward(x_next.data(), B);  // ḡ(o′) is unchanged between the critics
    q_target.forward(z_target, pi.action(), B);
    const float* z = encoder_current ? enc.head_out() : enc.forward(x.data(), B);
    q.forward(z, act.data(), B);
    q.backward(dq.data(), dq.data(), dz.data(), nullptr, B);
    enc.backward(dz.data(), B);
    enc_critic_opt.step(enc.arena.params(), enc.arena.grads());
    q_opt.step(q.arena.params(), q.arena.grads());
    enc.arena.zero_grad(), q.arena.zero_grad();
  }
  void actor(Critic<float>& q, Actor<float>& pi, Adam<float>& pi_opt, int B) {
    const float* z = enc.forward(x.data(), B);  // critic input and conv features, both detached
    pi.forward(enc.conv_out(), eps.data(), B);
    q.forward(z, pi.action(), B);
    q.backward(dq.data(), nullptr, nullptr, da.data(), B);
    pi.backward(da.data(), dlp.data(), B);
    pi_opt.step(pi.arena.params(), pi.arena.grads());
    pi.arena.zero_grad(), q.arena.zero_grad();
  }
  void soft_updates() {
    soft_update<float>(task_q_target.arena.params(), task_q.arena.params(), 0.01);
    soft_update<float>(cure_q_target.arena.params(), cure_q.arena.params(), 0.01);
    soft_update<float>(enc_target.arena.params(), enc.arena.params(), 0.05);
  }
  void update(bool even, int B) {
    rae(B);
    critic(task_q, task_q_target, task_pi, task_q_opt, true, false, B);
    if (even) actor(task_q, task_pi, task_pi_opt, B);
    critic(cure_q, cure_q_target, cure_pi, cure_q_opt, false, even, B);
    if (even) actor(cure_q, cure_pi, cure_pi_opt, B);
    if (even) soft_updates();
  }
};

// FLOPs of the schedule above, counted from the shapes (2 per multiply-add; backward = 2× forward, except the
// first conv, which needs no input gradient).
struct FlopCount {
  double conv_fwd = 0, conv_bwd = 0, head = 0, dec_fwd = 0, dec_bwd = 0, q = 0, pi_mlp = 0, pi_head = 0;
  double odd = 0, even = 0;
};
FlopCount count_flops(Models& m, int B) {
  FlopCount f;
  const auto& sh = m.enc.trunk.shapes();
  for (size_t i = 0; i + 1 < sh.size(); ++i) {
    const double fl = m.enc.trunk.conv_shape(static_cast<int>(i), B).flops_forward();
    f.conv_fwd += fl;
    f.conv_bwd += i == 0 ? fl : 2 * fl;
  }
  f.head = 2.0 * B * m.enc.conv_out_size() * m.c.feature_dim;
  f.dec_fwd = 2.0 * B * m.c.feature_dim * m.enc.conv_out_size();
  for (int j = 0; j < m.dec.stack.layers(); ++j) f.dec_fwd += m.dec.stack.deconv_shape(j, B).flops_forward();
  f.dec_bwd = 2 * f.dec_fwd;
  f.q = m.task_q.head1.flops_forward(B) * 2;
  f.pi_mlp = m.task_pi.mlp.flops_forward(B);
  f.pi_head = f.head;
  const double enc_fwd = f.conv_fwd + f.head, enc_bwd = f.conv_bwd + 2 * f.head;
  const double rae = enc_fwd + f.dec_fwd + f.dec_bwd + enc_bwd;
  const double crit_target = f.conv_fwd + f.pi_head + f.pi_mlp + f.q;  // a′ and Q̄
  const double crit = crit_target + enc_fwd + f.q + 2 * f.q + enc_bwd;
  const double target_enc = enc_fwd;
  const double actor = enc_fwd + f.pi_head + f.pi_mlp + f.q + 2 * f.q + 2 * (f.pi_mlp + f.pi_head);
  f.odd = rae + 2 * crit + target_enc;
  f.even = f.odd + 2 * actor - enc_fwd;  // the curious critic reuses the task actor's g_φ(o) (same φ, same o)
  return f;
}

// One stride-1 kernel's whole-update and inference figures.
struct KernelRun {
  Conv3x3Kernel kernel;
  std::vector<double> odds, evens, cycles, learner;
  double infer_1 = 0, infer_mt = 0, zero_share = 0;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// Per-layer timings on the encoder, decoder and an MLP, with the activations the update uses.
void layer_table(Models& m, const Options& o, const std::string& kernel, nlohmann::json& layers) {
  const int B = o.batch, reps = 5;
  auto report = [&](const std::string& name, double flops_fwd, double flops_bwd, double fwd_ms, double bwd_ms) {
    layers.push_back({{"layer", name}, {"conv3x3_kernel", kernel}, {"forward_ms", fwd_ms}, {"backward_ms", bwd_ms},
                      {"forward_gflop_per_s", flops_fwd / fwd_ms * 1e-6},
                      {"backward_gflop_per_s", flops_bwd / bwd_ms * 1e-6}});
    if (!o.json)
      std::printf("%-22s %10.2f %10.2f %12.1f %12.1f\n", name.c_str(), fwd_ms, bwd_ms, flops_fwd / fwd_ms * 1e-6,
                  flops_bwd / bwd_ms * 1e-6);
  };
  if (!o.json)
    std::printf("%-22s %10s %10s %12s %12s   (stride-1 conv kernel: %s)\n", "layer", "fwd ms", "bwd ms",
                "fwd GFLOP/s", "bwd GFLOP/s", kernel.c_str());
  Scratch<float> ws;
  const auto& sh = m.enc.trunk.shapes();
  std::vector<float> out, dout, din, w, b, dw, db;
  for (size_t i = 0; i + 1 < sh.size(); ++i) {
    const Conv2dShape s = m.enc.trunk.conv_shape(static_cast<int>(i), B);
    std::vector<float> x(sh[i].size() * B, 0.3f);
    out.resize(sh[i + 1].size() * B), dout.assign(out.size(), 0.01f), din.resize(x.size());
    w.assign(static_cast<size_t>(s.out_c) * s.in_c * 9, 0.01f), b.assign(s.out_c, 0.f);
    dw.assign(w.size(), 0.f), db.assign(b.size(), 0.f);
    const double f = time_ms(reps, [&] { conv2d_forward(out.data(), x.data(), w.data(), b.data(), s, ws); });
    const double g = time_ms(reps, [&] {
      conv2d_backward(i == 0 ? nullptr : din.data(), dw.data(), db.data(), dout.data(), x.data(), w.data(), s, ws);
    });
    report("conv" + std::to_string(i) + " " + std::to_string(s.in_c) + "->" + std::to_string(s.out_c) + " " +
               std::to_string(s.out_h()),
           s.flops_forward(), (i == 0 ? 1 : 2) * s.flops_forward(), f, g);
  }
  for (int j = 0; j < m.dec.stack.layers(); ++j) {
    const ConvTranspose2dShape s = m.dec.stack.deconv_shape(j, B);
    std::vector<float> x(static_cast<size_t>(s.in_c) * s.in_h * s.in_w * B, 0.3f);
    out.resize(static_cast<size_t>(s.out_c) * s.out_h() * s.out_w() * B), dout.assign(out.size(), 0.01f);
    din.resize(x.size());
    w.assign(static_cast<size_t>(s.out_c) * s.in_c * 9, 0.01f), b.assign(s.out_c, 0.f);
    dw.assign(w.size(), 0.f), db.assign(b.size(), 0.f);
    const double f = time_ms(reps, [&] { conv_transpose2d_forward(out.data(), x.data(), w.data(), b.data(), s, ws); });
    const double g = time_ms(reps, [&] {
      conv_transpose2d_backward(din.data(), dw.data(), db.data(), dout.data(), x.data(), w.data(), s, ws);
    });
    report("deconv" + std::to_string(j) + " " + std::to_string(s.in_c) + "->" + std::to_string(s.out_c) + " " +
               std::to_string(s.out_h()),
           s.flops_forward(), 2 * s.flops_forward(), f, g);
  }
  for (auto [name, I, O] : {std::tuple{"linear 39200->50", static_cast<int>(m.enc.conv_out_size()), 50},
                            std::tuple{"linear 50->39200", 50, static_cast<int>(m.enc.conv_out_size())},
                            std::tuple{"linear 1024->1024", 1024, 1024}}) {
    std::vector<float> x(static_cast<size_t>(I) * B, 0.1f), y(static_cast<size_t>(O) * B), dy(y.size(), 0.01f),
        dx(x.size()), W(static_cast<size_t>(I) * O, 0.01f), bb(O, 0.f), dW(W.size()), dbb(O);
    const LinearShape s{B, I, O};
    const double f = time_ms(reps, [&] { linear_forward(y.data(), x.data(), W.data(), bb.data(), s); });
    const double g =
        time_ms(reps, [&] { linear_backward(dx.data(), dW.data(), dbb.data(), dy.data(), x.data(), W.data(), s); });
    const double fl = 2.0 * B * I * O;
    report(name, fl, 2 * fl, f, g);
  }
}

// The learner's own update (the defaults' rcac settings at this batch and size) and one random batch for it.
std::unique_ptr<learner::RcacLearner> make_learner(const Options& o, const NetConfig& c, ipc::SampleBatch& batch) {
  ConfigSources src;
  src.configs_dir = configs_dir();
  src.sets = {"mode=rcac", "batch_size=" + std::to_string(o.batch), "image_size=" + std::to_string(o.size),
              "threads=" + std::to_string(o.threads)};
  auto real = std::make_unique<learner::RcacLearner>(load_config(src), 0, o.action);
  NumpyRandomState rng(3);
  const int B = o.batch;
  batch.size = B;
  batch.obs.resize(c.image().size() * B), batch.next_obs.resize(batch.obs.size());
  for (auto& v : batch.obs) v = static_cast<uint8_t>(rng.random_sample() * 256);
  for (auto& v : batch.next_obs) v = static_cast<uint8_t>(rng.random_sample() * 256);
  batch.action.resize(static_cast<size_t>(B) * o.action), batch.reward.resize(B);
  for (auto& v : batch.action) v = static_cast<float>(rng.uniform(-1, 1));
  for (auto& v : batch.reward) v = static_cast<float>(rng.random_sample());
  return real;
}

// Batch-1 inference in an actor process: conv trunk + actor head, with 1 thread and with --threads.
void time_inference(const Options& o, const NetConfig& c, KernelRun& r) {
  set_threads(1);
  NetConfig c1 = c;
  c1.max_batch = 1;
  Encoder<float> e1(c1);
  Actor<float> a1(c1, e1.conv_out_size());
  NumpyRandomState rng(2);
  e1.init(rng), a1.init(rng);
  e1.trunk.freeze_weights();  // an actor repacks / transposes its weights only when it refreshes them
  a1.freeze_weights();
  std::vector<uint8_t> obs(c1.image().size());
  for (auto& v : obs) v = static_cast<uint8_t>(rng.random_sample() * 256);  // frozen inference skips ReLU zeros:
                                                                           // its time depends on their share
  std::vector<float> x1(obs.size()), eps1(o.action, 0.5f);
  const float* features = nullptr;
  auto infer_once = [&] {
    pixels_to_input(x1.data(), obs.data(), obs.size());
    features = e1.forward_conv(x1.data(), 1);
    a1.forward(features, eps1.data(), 1);
  };
  r.infer_1 = time_ms(50, infer_once);
  size_t zeros = 0;
  for (size_t i = 0; i < e1.conv_out_size(); ++i) zeros += features[i] == 0.0f;
  r.zero_share = static_cast<double>(zeros) / e1.conv_out_size();
  set_threads(o.threads);
  r.infer_mt = time_ms(50, infer_once);
}

void run(const Options& o) {
  set_threads(o.threads);
  std::vector<KernelRun> runs;
  if (o.kernel != "winograd") runs.push_back({Conv3x3Kernel::kDirect});
  if (o.kernel != "direct") runs.push_back({Conv3x3Kernel::kWinograd});
  NetConfig c;
  c.image_size = o.size;
  c.action_dim = o.action;
  c.max_batch = o.batch;
  Models m(c);
  const int B = o.batch;
  if (!o.json)
    std::printf("rcac-bench nn — %s; batch %d, %dx%d, %d threads, action %d\n", machine_line().c_str(), B, o.size,
                o.size, threads(), o.action);
  nlohmann::json layers = nlohmann::json::array();
  for (const auto& r : runs) {
    set_conv3x3_kernel(r.kernel);
    layer_table(m, o, conv3x3_kernel_name(r.kernel), layers);
  }

  // Whole updates: odd (critics and RAE only) and even (everything), as a 2-update cycle; each cycle's odd and
  // even update are timed and the median cycle is reported (robust to a disturbed cycle). Alternating with each
  // cycle: the learner's own RcacLearner::update, two updates on one random batch — the same network work plus
  // its losses, targets and finite checks — and, with --conv-kernel both, each kernel in turn, so that what is
  // compared ran in the same minutes.
  // Batch-1 inference first, before the update's workspaces and the learner exist: an actor process holds only
  // its policy.
  for (auto& r : runs) {
    set_conv3x3_kernel(r.kernel);
    time_inference(o, c, r);
  }
  ipc::SampleBatch batch;
  auto real = o.learner ? make_learner(o, c, batch) : nullptr;
  for (const auto& r : runs) {  // warm-up (workspaces, first touch)
    set_conv3x3_kernel(r.kernel);
    m.update(false, B), m.update(true, B);
    if (real) real->update(batch), real->update(batch);
  }
  for (int k = 0; k < o.cycles; ++k)
    for (auto& r : runs) {
      set_conv3x3_kernel(r.kernel);
      double t0 = now_s();
      m.update(false, B);
      r.odds.push_back((now_s() - t0) * 1e3);
      t0 = now_s();
      m.update(true, B);
      r.evens.push_back((now_s() - t0) * 1e3);
      r.cycles.push_back(0.5 * (r.odds.back() + r.evens.back()));
      if (real) {
        t0 = now_s();
        real->update(batch), real->update(batch);
        r.learner.push_back((now_s() - t0) * 1e3 / 2);
      }
    }
  const FlopCount fl = count_flops(m, B);
  const double gflop = 0.5 * (fl.odd + fl.even) * 1e-9;

  auto summary = [&](const KernelRun& r) {
    const double full = median(r.cycles);
    return nlohmann::json{{"conv3x3_kernel", conv3x3_kernel_name(r.kernel)},
                          {"full_update_ms", full},
                          {"full_update_min_ms", *std::min_element(r.cycles.begin(), r.cycles.end())},
                          {"critic_only_update_ms", median(r.odds)},
                          {"even_update_ms", median(r.evens)},
                          {"learner_update_ms", real ? nlohmann::json(median(r.learner)) : nlohmann::json(nullptr)},
                          {"infer_b1_ms", r.infer_1},
                          {"infer_b1_1thread_ms", r.infer_1},
                          {"infer_b1_threads_ms", r.infer_mt},
                          {"infer_conv_zero_share", r.zero_share},
                          {"gflop_per_s", gflop / full * 1e3}};
  };
  const KernelRun& main_run = runs.back();  // the default kernel when both were run
  if (o.json) {
    nlohmann::json j = summary(main_run);
    j.update({{"cycles", o.cycles}, {"gflop_per_update", gflop}, {"threads", o.threads}, {"batch", B},
              {"size", o.size}, {"action_dim", o.action}, {"layers", layers}, {"machine", machine_line()}});
    if (runs.size() > 1) {
      j["kernels"] = nlohmann::json::array();
      for (const auto& r : runs) j["kernels"].push_back(summary(r));
      j["direct_over_winograd_full_update"] = median(runs[0].cycles) / median(runs[1].cycles);
    }
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("\nFLOP per update (mean): %.1f GFLOP (odd %.1f, even %.1f)\n", gflop, fl.odd * 1e-9, fl.even * 1e-9);
  for (const auto& r : runs) {
    const double full = median(r.cycles);
    std::printf("\n[stride-1 conv kernel: %s]\n", conv3x3_kernel_name(r.kernel));
    std::printf("full RCAC update (median over %d 2-update cycles): %.1f ms (best cycle %.1f)  [odd: %.1f ms, even: "
                "%.1f ms] -> %.1f GFLOP/s\n",
                o.cycles, full, *std::min_element(r.cycles.begin(), r.cycles.end()), median(r.odds),
                median(r.evens), gflop / full * 1e3);
    if (real)
      std::printf("the learner's own update (RcacLearner::update, alternating with those cycles): %.1f ms (%.2fx "
                  "the network work)\n",
                  median(r.learner), median(r.learner) / full);
    std::printf("batch-1 inference (conv trunk + actor, frozen weights): %.3f ms with 1 thread, %.3f ms with %d "
                "threads (%.0f %% of the conv features are ReLU zeros)\n",
                r.infer_1, r.infer_mt, o.threads, 100 * r.zero_share);
  }
  if (runs.size() > 1) {
    std::printf("\ndirect / winograd, same cycles: full update %.2fx", median(runs[0].cycles) / median(runs[1].cycles));
    if (real) std::printf(", learner update %.2fx", median(runs[0].learner) / median(runs[1].learner));
    std::printf(", batch-1 inference (%d threads) %.2fx\n", o.threads, runs[0].infer_mt / runs[1].infer_mt);
  }
}

}  // namespace

void add_nn_command(CLI::App& app) {
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("nn", "per-layer and whole-update times of the networks, and batch-1 inference");
  cmd->add_option("--batch", o->batch, "batch size")->check(CLI::Range(1, 4096));
  cmd->add_option("--size", o->size, "image size")->check(CLI::Range(15, 512));
  cmd->add_option("--threads", o->threads, "OpenMP threads")->check(CLI::Range(1, 256));
  cmd->add_option("--action-dim", o->action, "action size")->check(CLI::Range(1, 64));
  cmd->add_option("--cycles", o->cycles, "2-update cycles to time")->check(CLI::Range(1, 1000));
  cmd->add_option("--conv-kernel", o->kernel, "stride-1 3x3 kernel: winograd (default), direct, or both (alternated)")
      ->check(CLI::IsMember({"winograd", "direct", "both"}));
  cmd->add_flag("!--no-learner", o->learner, "do not time the learner's own update alongside");
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o] { run(*o); });
}

}  // namespace rcac::bench
