// bench_nn.cpp — times the learner's own RCAC update (RcacLearner::update on a random batch: RAE, task critic,
// task actor every 2nd, curious critic, curious actor every 2nd, soft updates every 2nd), each layer of its
// networks alone at the update's shapes, and batch-1 inference as an actor runs it. Never re-implements the
// update (a copy would drift from it). Prints tables or JSON; never asserts timings.
#include "tools/bench/bench_nn.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "common/config.h"
#include "common/nn/bf16.h"
#include "common/nn/networks.h"
#include "common/nn/parallel.h"
#include "common/project_paths.h"
#include "ipc/replay.h"
#include "learner/mpi_reducer.h"
#include "learner/rcac_update.h"
#include "tools/bench/bench_common.h"
#include "tools/bench/bench_peak.h"

namespace rcac::bench {
namespace {

using namespace rcac::nn;

struct Options {
  int batch = 128, size = 84, threads = 2, action = 2, cycles = 5;
  bool json = false, learner = true;
  std::string kernel = "winograd";  // the stride-1 3×3 kernel: winograd, direct or both
  std::string precision = "fp32";   // the conv/deconv products: fp32, bf16 or both
  std::string bf16_layers = "convs";  // the layers a bf16 run rounds: convs (as auto), all or both
  std::string bf16_variant = "direct";  // the bf16 stride-1 kernel: direct, winograd or both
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

// FLOPs of RcacLearner::update's schedule, counted from its networks' shapes (2 per multiply-add; backward = 2×
// forward, except the first conv, which needs no input gradient).
struct FlopCount {
  double conv_fwd = 0, conv_bwd = 0, head = 0, dec_fwd = 0, dec_bwd = 0, q = 0, pi_mlp = 0, pi_head = 0;
  double odd = 0, even = 0;
};
FlopCount count_flops(const learner::RcacLearner& L, int B) {
  FlopCount f;
  const nn::Encoder<float>& enc = *L.encoder();
  const nn::Decoder<float>& dec = *L.decoder();
  const int F = static_cast<int>(L.config().feature_dim);
  const auto& sh = enc.trunk.shapes();
  for (size_t i = 0; i + 1 < sh.size(); ++i) {
    const double fl = enc.trunk.conv_shape(static_cast<int>(i), B).flops_forward();
    f.conv_fwd += fl;
    f.conv_bwd += i == 0 ? fl : 2 * fl;
  }
  f.head = 2.0 * B * enc.conv_out_size() * F;
  f.dec_fwd = 2.0 * B * F * enc.conv_out_size();
  for (int j = 0; j < dec.stack.layers(); ++j) f.dec_fwd += dec.stack.deconv_shape(j, B).flops_forward();
  f.dec_bwd = 2 * f.dec_fwd;
  f.q = L.task().q.head1.flops_forward(B) * 2;
  f.pi_mlp = L.task().pi.mlp.flops_forward(B);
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

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// One configuration's whole-update and inference figures: the stride-1 kernel of fp32, or bf16 (whose stride-1
// passes use the bf16 kernel of its variant, direct or Winograd, whatever the fp32 kernel).
struct KernelRun {
  Conv3x3Kernel kernel;
  Precision precision = Precision::kFp32;
  Bf16Layers layers = Bf16Layers::kAll;
  bf16::Variant variant = bf16::Variant::kDirect;
  // The run's kernels as a config names them (kernel_choice.h): bf16_kernel, or conv_kernel for fp32.
  std::string label() const {
    return precision == Precision::kBf16 ? "bf16 " + std::string(bf16::impl_name(bf16::impl())) + "/" +
                                               bf16::variant_name(variant) + "/" + bf16_layers_name(layers)
                                         : std::string("fp32 ") + conv3x3_kernel_name(kernel);
  }
  void select(learner::RcacLearner* L) const {
    set_conv3x3_kernel(kernel);
    bf16::set_variant(variant);
    if (L) L->set_precision(precision, layers);
  }
  std::vector<double> odds = {}, evens = {}, cycles = {};
  double infer_1 = 0, infer_mt = 0, zero_share = 0;
};

// Per-layer timings at the shapes of the learner's encoder, decoder and MLPs, with the activations the update uses.
// peak: the machine's rates (bench_peak.h) — each row is shown as a share of the rate of the products it ran (the
// bf16 dot product for the layers this run rounds, the fp32 FMA for the rest).
void layer_table(const learner::RcacLearner& L, const Options& o, const KernelRun& run, const std::vector<PeakRate>& peak,
                 nlohmann::json& layers) {
  const std::string kernel = run.label();
  const nn::Encoder<float>& enc = *L.encoder();
  const nn::Decoder<float>& dec = *L.decoder();
  const int F = static_cast<int>(L.config().feature_dim), H = static_cast<int>(L.config().hidden_dim);
  const int B = o.batch, reps = 5;
  auto report = [&](const std::string& name, double flops_fwd, double flops_bwd, double fwd_ms, double bwd_ms,
                    bool in_bf16) {
    const double top = in_bf16 ? bf16_peak(peak) : fp32_peak(peak);  // GFLOP/s on o.threads threads
    const double f = flops_fwd / fwd_ms * 1e-6, g = flops_bwd / bwd_ms * 1e-6;
    layers.push_back({{"layer", name}, {"conv3x3_kernel", kernel}, {"forward_ms", fwd_ms}, {"backward_ms", bwd_ms},
                      {"forward_gflop_per_s", f}, {"backward_gflop_per_s", g}, {"products", in_bf16 ? "bf16" : "fp32"},
                      {"peak_gflop_per_s", top}, {"forward_share_of_peak", top > 0 ? f / top : 0.0},
                      {"backward_share_of_peak", top > 0 ? g / top : 0.0}});
    if (!o.json)
      std::printf("%-22s %10.2f %10.2f %12.1f %12.1f %6s %7.0f %%  %7.0f %%\n", name.c_str(), fwd_ms, bwd_ms, f, g,
                  in_bf16 ? "bf16" : "fp32", top > 0 ? 100 * f / top : 0.0, top > 0 ? 100 * g / top : 0.0);
  };
  if (!o.json)
    std::printf("%-22s %10s %10s %12s %12s %6s %9s %10s   (%s; peak: fp32 FMA %.0f, bf16 dot %.0f GFLOP/s on %d "
                "threads, rcac-bench peak)\n",
                "layer", "fwd ms", "bwd ms", "fwd GFLOP/s", "bwd GFLOP/s", "in", "fwd/peak", "bwd/peak",
                kernel.c_str(), fp32_peak(peak), bf16_peak(peak), o.threads);
  const bool b16 = run.precision == Precision::kBf16, wide = b16 && run.layers == Bf16Layers::kAll;
  Scratch<float> ws;
  const auto& sh = enc.trunk.shapes();
  std::vector<float> out, dout, din, w, b, dw, db;
  for (size_t i = 0; i + 1 < sh.size(); ++i) {
    const Conv2dShape s = enc.trunk.conv_shape(static_cast<int>(i), B);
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
           s.flops_forward(), (i == 0 ? 1 : 2) * s.flops_forward(), f, g, b16);
  }
  for (int j = 0; j < dec.stack.layers(); ++j) {
    const ConvTranspose2dShape s = dec.stack.deconv_shape(j, B);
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
           s.flops_forward(), 2 * s.flops_forward(), f, g, b16 && (s.stride == 1 || wide));
  }
  const int C = static_cast<int>(enc.conv_out_size());
  for (auto [I, O] : {std::pair{C, F}, std::pair{F, C}, std::pair{H, H}}) {
    const std::string name = "linear " + std::to_string(I) + "->" + std::to_string(O);
    std::vector<float> x(static_cast<size_t>(I) * B, 0.1f), y(static_cast<size_t>(O) * B), dy(y.size(), 0.01f),
        dx(x.size()), W(static_cast<size_t>(I) * O, 0.01f), bb(O, 0.f), dW(W.size()), dbb(O);
    // The conv-sized Linear layers are bf16 where the run rounds all layers; the MLPs' stay fp32.
    const LinearShape s{B, I, O, wide && (I == C || O == C)};
    const double f = time_ms(reps, [&] { linear_forward(y.data(), x.data(), W.data(), bb.data(), s); });
    const double g =
        time_ms(reps, [&] { linear_backward(dx.data(), dW.data(), dbb.data(), dy.data(), x.data(), W.data(), s); });
    const double fl = 2.0 * B * I * O;
    report(name, fl, 2 * fl, f, g, s.bf16);
  }
}

// The learner (the defaults' rcac settings at this batch and size) and one random batch for it.
std::unique_ptr<learner::RcacLearner> make_learner(const Options& o, ipc::SampleBatch& batch,
                                                   learner::DataParallel dp = {}) {
  ConfigSources src;
  src.configs_dir = configs_dir();
  src.sets = {"mode=rcac", "batch_size=" + std::to_string(o.batch), "image_size=" + std::to_string(o.size),
              "threads=" + std::to_string(o.threads)};
  const TrainConfig c = load_config(src);
  auto L = std::make_unique<learner::RcacLearner>(c, 0, o.action, dp);
  NumpyRandomState rng(3 + static_cast<uint32_t>(dp.rank));
  const int B = L->local_batch();
  batch.size = B;
  batch.obs.resize(3ull * c.frame_stack * c.image_size * c.image_size * B), batch.next_obs.resize(batch.obs.size());
  for (auto& v : batch.obs) v = static_cast<uint8_t>(rng.random_sample() * 256);
  for (auto& v : batch.next_obs) v = static_cast<uint8_t>(rng.random_sample() * 256);
  batch.action.resize(static_cast<size_t>(B) * o.action), batch.reward.resize(B);
  for (auto& v : batch.action) v = static_cast<float>(rng.uniform(-1, 1));
  for (auto& v : batch.reward) v = static_cast<float>(rng.random_sample());
  return L;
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

// Under mpirun with several ranks: the data-parallel update. The global batch --batch is split over the ranks,
// each with --threads; cycles start together (a barrier) and rank 0 reports the median cycle, the collectives' time
// and the gradient bytes averaged per update.
void run_data_parallel(const Options& o, int rank, int ranks) {
  set_threads(o.threads);
  if (o.precision == "both") throw std::runtime_error("--precision both is not run over MPI ranks: pick one");
  if (o.bf16_layers == "both") throw std::runtime_error("--bf16-layers both is not run over MPI ranks: pick one");
  Bf16Layers layers = auto_bf16_layers();
  parse_bf16_layers(o.bf16_layers, &layers);
  const std::string layers_label = o.precision == "bf16" ? bf16_layers_name(layers) : "none";
  if (o.batch % ranks != 0)
    throw std::runtime_error("--batch " + std::to_string(o.batch) + " does not split over " + std::to_string(ranks) +
                             " ranks");
  learner::MpiReducer reducer(MPI_COMM_WORLD);
  ipc::SampleBatch batch;
  const auto L = make_learner(o, batch, {rank, ranks, &reducer});
  L->set_precision(o.precision == "bf16" ? Precision::kBf16 : Precision::kFp32, layers);
  L->update(batch), L->update(batch);  // warm-up, ending on an odd update
  std::vector<double> cycles, odds, evens, comm_ms, bytes, calls;
  for (int k = 0; k < o.cycles; ++k) {
    MPI_Barrier(MPI_COMM_WORLD);
    reducer.reset_stats();
    const double t0 = now_s();
    const learner::UpdateStats first = L->update(batch);
    const learner::UpdateStats second = L->update(batch);
    double cycle = (now_s() - t0) * 1e3 / 2;
    MPI_Allreduce(MPI_IN_PLACE, &cycle, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);  // the slowest rank's
    cycles.push_back(cycle);
    evens.push_back(first.actor_updated ? first.update_ms : second.update_ms);
    odds.push_back(first.actor_updated ? second.update_ms : first.update_ms);
    comm_ms.push_back(reducer.seconds() * 1e3 / 2);
    bytes.push_back(static_cast<double>(reducer.bytes()) / 2);
    calls.push_back(static_cast<double>(reducer.calls()) / 2);
  }
  const std::string differ = learner::compare_across_ranks(MPI_COMM_WORLD, L->state_hash(), "the learner state");
  if (rank != 0) return;
  if (!differ.empty()) throw std::runtime_error(differ);
  const double full = median(cycles), comm = median(comm_ms);
  if (o.json) {
    const nlohmann::json j{{"full_update_ms", full},          {"full_update_min_ms", *std::min_element(cycles.begin(), cycles.end())},
                           {"critic_only_update_ms", median(odds)}, {"even_update_ms", median(evens)},
                           {"learner_update_ms", full},        {"precision", o.precision},
                           {"bf16_layers", layers_label},
                           {"ranks", ranks},                   {"allreduce_ms", comm},
                           {"allreduce_bytes", median(bytes)}, {"allreduce_share", comm / full},
                           {"allreduce_calls", median(calls)},
                           {"batch", o.batch},                 {"local_batch", L->local_batch()},
                           {"threads", o.threads},             {"cycles", o.cycles},
                           {"size", o.size},                   {"action_dim", o.action},
                           {"machine", machine_line()}};
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("rcac-bench nn — %s; data-parallel over %d ranks: global batch %d (%d per rank), %dx%d, %d threads per "
              "rank, %s%s\n", machine_line().c_str(), ranks, o.batch, L->local_batch(), o.size, o.size, o.threads,
              o.precision.c_str(), o.precision == "bf16" ? (", layers " + layers_label).c_str() : "");
  std::printf("full RCAC update (median over %d 2-update cycles, slowest rank): %.1f ms  [odd: %.1f ms, even: %.1f ms]\n"
              "gradient averaging: %.1f ms per update (%.1f %% of it), %.1f MB per update\n",
              o.cycles, full, median(odds), median(evens), comm, 100 * comm / full, median(bytes) / 1e6);
}

void run(const Options& o) {
  int mpi_on = 0, ranks = 1, rank = 0;
  MPI_Initialized(&mpi_on);
  if (mpi_on) MPI_Comm_size(MPI_COMM_WORLD, &ranks), MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (ranks > 1) return run_data_parallel(o, rank, ranks);
  set_threads(o.threads);
  std::vector<KernelRun> runs;
  if (o.precision != "bf16") {
    if (o.kernel != "winograd") runs.push_back({Conv3x3Kernel::kDirect});
    if (o.kernel != "direct") runs.push_back({Conv3x3Kernel::kWinograd});
  }
  if (o.precision != "fp32") {
    if (const std::string why = precision_error(TrainConfig{.precision = "bf16"}, bf16::missing_isa()); !why.empty())
      throw std::runtime_error(why);
    for (const bf16::Variant v : {bf16::Variant::kDirect, bf16::Variant::kWinograd}) {
      if (o.bf16_variant != "both" && o.bf16_variant != bf16::variant_name(v)) continue;
      if (o.bf16_layers != "all") runs.push_back({Conv3x3Kernel::kWinograd, Precision::kBf16, Bf16Layers::kConvs, v});
      if (o.bf16_layers != "convs") runs.push_back({Conv3x3Kernel::kWinograd, Precision::kBf16, Bf16Layers::kAll, v});
    }
  }
  NetConfig c;
  c.image_size = o.size;
  c.action_dim = o.action;
  c.max_batch = o.batch;
  const int B = o.batch;
  if (!o.json)
    std::printf("rcac-bench nn — %s; batch %d, %dx%d, %d threads, action %d\n", machine_line().c_str(), B, o.size,
                o.size, threads(), o.action);
  // Batch-1 inference first, before the learner and its workspaces exist: an actor process holds only its policy.
  for (auto& r : runs) {  // the actors' inference is fp32 in every configuration
    r.select(nullptr);
    time_inference(o, c, r);
  }
  ipc::SampleBatch batch;
  const auto L = make_learner(o, batch);
  // The shares' denominators, this minute (0.5 s a loop, as rcac-bench peak: shorter runs read up to 20 % low here).
  const std::vector<PeakRate> peak = measure_peaks(o.threads, 0.5);
  nlohmann::json layers = nlohmann::json::array();
  for (const auto& r : runs) {
    r.select(L.get());
    layer_table(*L, o, r, peak, layers);
  }

  // Whole updates: RcacLearner::update itself, odd (critics and RAE only) and even (everything) in turn, as a
  // 2-update cycle; the median cycle is reported (robust to a disturbed cycle). With --conv-kernel both, the
  // kernels alternate cycle by cycle, so that what is compared ran in the same minutes.
  if (o.learner) {
    for (const auto& r : runs) {  // warm-up (workspaces, first touch), ending on an odd update
      r.select(L.get());
      L->update(batch), L->update(batch);
    }
    for (int k = 0; k < o.cycles; ++k)
      for (auto& r : runs) {
        r.select(L.get());
        const learner::UpdateStats first = L->update(batch);
        const learner::UpdateStats second = L->update(batch);
        const double even = first.actor_updated ? first.update_ms : second.update_ms;
        const double odd = first.actor_updated ? second.update_ms : first.update_ms;
        r.odds.push_back(odd), r.evens.push_back(even), r.cycles.push_back(0.5 * (odd + even));
      }
  }
  // The ranks' state check (RcacLearner::state_hash: every sync_check_every updates of a run over MPI), per call.
  std::vector<double> hash_ms;
  uint64_t hash_value = 0;
  for (int k = 0; k < 5; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    hash_value ^= L->state_hash();
    hash_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  const FlopCount fl = count_flops(*L, B);
  const double gflop = 0.5 * (fl.odd + fl.even) * 1e-9;
  auto full = [](const KernelRun& r) { return r.cycles.empty() ? 0.0 : median(r.cycles); };

  auto summary = [&](const KernelRun& r) {
    auto or_null = [&](double v) { return o.learner ? nlohmann::json(v) : nlohmann::json(nullptr); };
    return nlohmann::json{
        {"conv3x3_kernel", r.precision == Precision::kBf16 ? std::string("bf16_") + bf16::variant_name(r.variant)
                                                           : std::string(conv3x3_kernel_name(r.kernel))},
        {"kernels", r.label()},
        {"bf16_layers", r.precision == Precision::kBf16 ? bf16_layers_name(r.layers) : "none"},
        {"precision", precision_name(r.precision)},
        {"full_update_ms", or_null(full(r))},
        {"full_update_min_ms", or_null(r.cycles.empty() ? 0 : *std::min_element(r.cycles.begin(), r.cycles.end()))},
        {"critic_only_update_ms", or_null(median(r.odds))},
        {"even_update_ms", or_null(median(r.evens))},
        {"learner_update_ms", or_null(full(r))},  // the same figure: the full update is the learner's own
        {"infer_b1_ms", r.infer_1},
        {"infer_b1_1thread_ms", r.infer_1},
        {"infer_b1_threads_ms", r.infer_mt},
        {"infer_conv_zero_share", r.zero_share},
        {"gflop_per_s", or_null(o.learner ? gflop / full(r) * 1e3 : 0)}};
  };
  // The last run: the default fp32 kernel of --conv-kernel both, or the last bf16 run (all, with --bf16-layers both).
  const KernelRun& main_run = runs.back();
  if (o.json) {
    nlohmann::json j = summary(main_run);
    j.update({{"cycles", o.cycles}, {"gflop_per_update", gflop}, {"state_hash_ms", median(hash_ms)}, {"threads", o.threads}, {"batch", B},
              {"size", o.size}, {"action_dim", o.action}, {"layers", layers}, {"machine", machine_line()},
              {"peak_fp32_fma_gflop_per_s", fp32_peak(peak)}, {"peak_bf16_dot_gflop_per_s", bf16_peak(peak)}});
    if (runs.size() > 1) {
      j["kernels"] = nlohmann::json::array();
      for (const auto& r : runs) j["kernels"].push_back(summary(r));
      if (o.learner && runs[0].kernel == Conv3x3Kernel::kDirect && runs[1].precision == Precision::kFp32)
        j["direct_over_winograd_full_update"] = full(runs[0]) / full(runs[1]);
      // The last fp32 run (the default fp32 kernel) over the bf16 run `bf16_kernel: auto` would choose (its
      // variant and layers) where it ran, else the last bf16 run; bf16_kernel_of_ratio names the one divided by.
      const KernelRun *fp32_main = nullptr, *bf16_main = nullptr;
      for (const auto& r : runs)
        if (r.precision == Precision::kFp32) fp32_main = &r;
      for (const auto& r : runs)
        if (r.precision == Precision::kBf16) bf16_main = &r;
      for (const auto& r : runs)
        if (r.precision == Precision::kBf16 && r.variant == bf16::auto_variant(bf16::impl()) &&
            r.layers == auto_bf16_layers())
          bf16_main = &r;
      if (o.learner && bf16_main && fp32_main) {
        j["fp32_over_bf16_full_update"] = full(*fp32_main) / full(*bf16_main);
        j["bf16_kernel_of_ratio"] = bf16_main->label();
      }
      if (o.learner && o.bf16_layers == "both" && o.bf16_variant != "both" && runs.size() > 1)
        j["bf16_convs_over_all_full_update"] = full(runs[runs.size() - 2]) / full(runs.back());
      if (o.learner && o.bf16_variant == "both") {  // each layers setting: direct over Winograd
        const size_t per = o.bf16_layers == "both" ? 2 : 1, n = runs.size();
        for (size_t i = 0; i < per; ++i)
          j[std::string("bf16_direct_over_winograd_") + bf16_layers_name(runs[n - per + i].layers) + "_full_update"] =
              full(runs[n - 2 * per + i]) / full(runs[n - per + i]);
      }
    }
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("\nFLOP per update (mean): %.1f GFLOP (odd %.1f, even %.1f)\n", gflop, fl.odd * 1e-9, fl.even * 1e-9);
  std::printf("state check (RcacLearner::state_hash, median of 5 calls): %.1f ms per call (hash %016llx)\n",
              median(hash_ms), static_cast<unsigned long long>(hash_value));
  for (const auto& r : runs) {
    std::printf("\n[%s]\n", r.label().c_str());
    if (o.learner)
      std::printf("full RCAC update, RcacLearner::update (median over %d 2-update cycles): %.1f ms (best cycle "
                  "%.1f)  [odd: %.1f ms, even: %.1f ms] -> %.1f GFLOP/s\n",
                  o.cycles, full(r), *std::min_element(r.cycles.begin(), r.cycles.end()), median(r.odds),
                  median(r.evens), gflop / full(r) * 1e3);
    std::printf("batch-1 inference (conv trunk + actor, frozen weights): %.3f ms with 1 thread, %.3f ms with %d "
                "threads (%.0f %% of the conv features are ReLU zeros)\n",
                r.infer_1, r.infer_mt, o.threads, 100 * r.zero_share);
  }
  if (runs.size() > 1 && o.learner) {
    std::printf("\nsame minutes, full update:");
    for (size_t i = 0; i + 1 < runs.size(); ++i)
      std::printf(" %s / %s %.2fx;", runs[i].label().c_str(), runs.back().label().c_str(),
                  full(runs[i]) / full(runs.back()));
    std::printf("\n");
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
  cmd->add_option("--precision", o->precision,
                  "the learner's conv/deconv products: fp32 (default), bf16, or both (alternated)")
      ->check(CLI::IsMember({"fp32", "bf16", "both"}));
  cmd->add_option("--bf16-layers", o->bf16_layers,
                  "the layers bf16 rounds: convs (default, as bf16_kernel: auto), all (also the 39200-wide Linear "
                  "layers and the last deconv), or both (alternated)")
      ->check(CLI::IsMember({"convs", "all", "both"}));
  cmd->add_option("--bf16-variant", o->bf16_variant,
                  "the bf16 stride-1 3x3 kernel: direct (default), winograd (F(2x2,3x3), transformed operands "
                  "rounded), or both (alternated)")
      ->check(CLI::IsMember({"direct", "winograd", "both"}));
  cmd->add_flag("!--no-learner", o->learner, "skip the whole-update timing (layers and inference only)");
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o] { run(*o); });
}

}  // namespace rcac::bench
