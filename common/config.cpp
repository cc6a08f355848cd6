// config.cpp — the schema table and the yaml-cpp readers behind config.h. Every value goes through set_value, so
// the type and range checks live in one place. Must never fall back to a default for a key it could not read.
#include "common/config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "common/nn/bf16.h"
#include "common/nn/kernel_choice.h"
#include "common/nn/serialize.h"

namespace rcac {

namespace {
using C = TrainConfig;
constexpr double kBig = 1e15;

std::vector<ConfigField> make_fields() {
  // key, member, lo, hi, choices, resumable, help
  return {
      {"task", &C::task, 0, 0, {}, false, "DMC task (configs/tasks/<task>.yaml must exist)"},
      {"mode", &C::mode, 0, 0, {"rcac", "sac_ae", "state"}, false,
       "rcac: SAC-AE + curious agent; sac_ae: the paper's baseline; state: SAC on state vectors"},
      {"seed", &C::seed, 0, 4294967295.0, {}, false, "seeds networks, replay sampling, noise and the environment"},
      {"num_env_steps", &C::num_env_steps, 1, kBig, {}, true, "run length in env steps (agent steps × action repeat)"},
      {"action_repeat", &C::action_repeat, 1, 1000, {}, false, "env steps per agent step (set per task)"},
      {"init_steps", &C::init_steps, 1, kBig, {}, false, "random agent steps before learning; then that many updates"},
      {"eval_every", &C::eval_every, 1, kBig, {}, true, "env steps between evaluations (and one at step 0)"},
      {"eval_episodes", &C::eval_episodes, 1, 10, {}, false, "episodes of tanh(mu) of the task policy per evaluation"},
      {"threads", &C::threads, 0, 256, {}, true, "OpenMP threads of the learner; 0 = OMP_NUM_THREADS or all cores"},
      {"image_size", &C::image_size, 16, 512, {}, false, "square frame size in pixels"},
      {"frame_stack", &C::frame_stack, 1, 16, {}, false, "frames per observation"},
      {"render_quality", &C::render_quality, 0, 0, {"dmc", "fast"}, false,
       "dmc: shadows, 4x MSAA, reflections; fast: none of them"},
      {"replay_capacity", &C::replay_capacity, 16, 1e9, {}, false, "transitions over all lanes"},
      {"batch_size", &C::batch_size, 1, 4096, {}, false, "transitions per update"},
      {"replay_ratio", &C::replay_ratio, 0, 1000, {}, true, "updates per agent step in multi-process runs; 0 = off"},
      {"replay_slack", &C::replay_slack, 0, 1e6, {}, true, "agent steps actors may run ahead of the ratio"},
      {"num_filters", &C::num_filters, 1, 512, {}, false, "channels of every conv layer"},
      {"num_conv_layers", &C::num_conv_layers, 1, 16, {}, false, "conv layers of the encoder (first has stride 2)"},
      {"feature_dim", &C::feature_dim, 1, 4096, {}, false, "size of the encoder's and the actor heads' features"},
      {"hidden_dim", &C::hidden_dim, 1, 16384, {}, false, "width of the actor and Q MLPs"},
      {"actor_log_std_min", &C::actor_log_std_min, -20, 0, {}, false, "lower end of log sigma"},
      {"actor_log_std_max", &C::actor_log_std_max, -5, 5, {}, false, "upper end of log sigma"},
      {"discount", &C::discount, 0, 1, {}, false, "gamma"},
      {"init_temperature", &C::init_temperature, 1e-8, 1e3, {}, false, "initial alpha (both agents)"},
      {"alpha_lr", &C::alpha_lr, 0, 1, {}, false, "Adam learning rate of log alpha"},
      {"alpha_beta", &C::alpha_beta, 0, 0.999999, {}, false, "Adam beta1 of log alpha"},
      {"actor_lr", &C::actor_lr, 0, 1, {}, false, "Adam learning rate of the actors"},
      {"actor_beta", &C::actor_beta, 0, 0.999999, {}, false, "Adam beta1 of the actors"},
      {"actor_update_every", &C::actor_update_every, 1, 1000, {}, false, "updates between actor and alpha steps"},
      {"critic_lr", &C::critic_lr, 0, 1, {}, false, "Adam learning rate of the critics (and the encoder through them)"},
      {"critic_beta", &C::critic_beta, 0, 0.999999, {}, false, "Adam beta1 of the critics"},
      {"critic_tau", &C::critic_tau, 0, 1, {}, false, "soft-update rate of the target Q heads"},
      {"encoder_tau", &C::encoder_tau, 0, 1, {}, false, "soft-update rate of the target encoder"},
      {"critic_target_update_every", &C::critic_target_update_every, 1, 1000, {}, false,
       "updates between soft target updates"},
      {"encoder_lr", &C::encoder_lr, 0, 1, {}, false, "Adam learning rate of the encoder in the RAE step"},
      {"decoder_lr", &C::decoder_lr, 0, 1, {}, false, "Adam learning rate of the decoder"},
      {"decoder_weight_lambda", &C::decoder_weight_lambda, 0, 1, {}, false, "L2 weight decay of the decoder"},
      {"decoder_latent_lambda", &C::decoder_latent_lambda, 0, 1, {}, false, "lambda_z of the RAE's latent penalty"},
      {"rae_bits", &C::rae_bits, 1, 8, {}, false, "bit depth of the RAE's reconstruction target"},
      {"p_curious", &C::p_curious, 0, 1, {}, false, "probability that an actor step follows the curious policy"},
      {"cure_reward_scale", &C::cure_reward_scale, 0, 1e6, {}, false, "r_cure multiplier (paper: 1)"},
      {"cure_reward_normalize", &C::cure_reward_normalize, 0, 0, {}, false,
       "divide r_cure by a running std (paper: off)"},
      {"cure_critic_encoder_grad", &C::cure_critic_encoder_grad, 0, 0, {}, false,
       "the curious critic's gradient also trains the encoder (paper: on; off detaches it)"},
      {"train_log_every", &C::train_log_every, 1, 1e9, {}, true, "updates per train.csv row"},
      {"checkpoint_every", &C::checkpoint_every, 0, 1e12, {}, true, "updates between checkpoints; 0 = only at stop"},
      {"checkpoint_keep", &C::checkpoint_keep, 1, 1000, {}, true, "checkpoints kept in the run directory"},
      {"checkpoint_replay", &C::checkpoint_replay, 0, 0, {}, true, "the replay saved beside the newest checkpoint"},
      {"publish_every", &C::publish_every, 1, 1e6, {}, true, "updates between weight publications"},
      {"sync_check_every", &C::sync_check_every, 0, 1e9, {}, true,
       "updates between the comparisons of the learner's state hash across MPI ranks (0: never)"},
      {"actors", &C::actors, 1, 60, {}, true, "actor processes of rcac-launch (the control block has 64 process slots)"},
      {"actor_restarts", &C::actor_restarts, 0, 1000, {}, true,
       "times rcac-launch restarts a dead actor (per lane) before it stops the run"},
      {"eval_video", &C::eval_video, 0, 0, {}, true,
       "save episode 0 of every evaluation as PNG frames (and mp4 when ffmpeg is installed)"},
      {"replay_checksums", &C::replay_checksums, 0, 0, {}, true,
       "every replay slot carries a checksum the learner verifies (tests, debugging)"},
      {"precision", &C::precision, 0, 0, {"fp32", "bf16"}, true,
       "the learner's conv/deconv products: fp32, or bf16 operands with fp32 sums (needs AVX512-BF16)"},
      {"conv_kernel", &C::conv_kernel, 0, 0, {"auto", "winograd", "direct", "gemm"}, true,
       "the fp32 stride-1 3x3 conv kernel (auto: winograd; gemm, the portable im2col path, on a CPU without "
       "AVX-512); a run's config.yaml names the one that ran it"},
      {"bf16_kernel", &C::bf16_kernel, 0, 0,
       {"auto", "none", "avx512-bf16/direct/all", "avx512-bf16/direct/convs", "avx512-bf16/winograd/all",
        "avx512-bf16/winograd/convs", "amx/direct/all", "amx/direct/convs", "amx/winograd/all", "amx/winograd/convs",
        "emulated/direct/all", "emulated/direct/convs", "emulated/winograd/all", "emulated/winograd/convs"},
       true,
       "the bf16 kernels, family/variant/layers (none for fp32; auto: this CPU's best family, direct, convs); a "
       "run's config.yaml names the one that ran it"},
  };
}

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string format_double(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  std::string t = s.str();
  if (t.find_first_of(".eEn") == std::string::npos) t += ".0";  // stays a float when read back
  return t;
}

[[noreturn]] void fail(const std::string& source, const std::string& key, const std::string& what) {
  throw ConfigError(source + ": key '" + key + "': " + what);
}
}  // namespace

const std::vector<ConfigField>& config_fields() {
  static const std::vector<ConfigField> fields = make_fields();
  return fields;
}

const ConfigField* find_field(const std::string& key) {
  for (const auto& f : config_fields())
    if (key == f.key) return &f;
  return nullptr;
}

std::string nearest_key(const std::string& key) {
  std::string best;
  size_t best_d = std::numeric_limits<size_t>::max();
  for (const auto& f : config_fields()) {
    const size_t d = edit_distance(key, f.key);
    if (d < best_d) best_d = d, best = f.key;
  }
  return best;
}

void set_value(TrainConfig& c, const std::string& key, const std::string& value, const std::string& source) {
  const ConfigField* f = find_field(key);
  if (!f) fail(source, key, "unknown key (did you mean '" + nearest_key(key) + "'?)");
  YAML::Node node;
  try {
    node = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    fail(source, key, "cannot parse '" + value + "'");
  }
  if (!node.IsScalar()) fail(source, key, "expected a single value, got '" + value + "'");
  const auto range_text = [&] { return "[" + format_double(f->lo) + ", " + format_double(f->hi) + "]"; };
  std::visit(
      [&](auto member) {
        using V = std::remove_cvref_t<decltype(c.*member)>;
        V v{};
        if (!YAML::convert<V>::decode(node, v)) {
          const char* type = std::is_same_v<V, int64_t> ? "an integer"
                             : std::is_same_v<V, double> ? "a number"
                             : std::is_same_v<V, bool>   ? "true or false"
                                                         : "a string";
          fail(source, key, "expected " + std::string(type) + ", got '" + value + "'");
        }
        if constexpr (std::is_same_v<V, int64_t> || std::is_same_v<V, double>) {
          const double d = static_cast<double>(v);
          if (!std::isfinite(d) || d < f->lo || d > f->hi)
            fail(source, key, "value " + value + " is outside " + range_text());
        }
        if constexpr (std::is_same_v<V, std::string>) {
          if (v.empty()) fail(source, key, "must not be empty");
          if (!f->choices.empty() && std::find(f->choices.begin(), f->choices.end(), v) == f->choices.end()) {
            std::string list;
            for (const auto& ch : f->choices) list += (list.empty() ? "" : ", ") + ch;
            fail(source, key, "'" + v + "' is not one of " + list);
          }
        }
        c.*member = v;
      },
      f->member);
}

void apply_yaml_text(TrainConfig& c, const std::string& text, const std::string& source, bool require_all) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source + ": not valid YAML (" + std::string(e.what()) + ")");
  }
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw ConfigError(source + ": expected a mapping of keys to values");
  std::set<std::string> seen;
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (!kv.second.IsScalar()) fail(source, key, "expected a single value");
    set_value(c, key, kv.second.Scalar(), source);
    seen.insert(key);
  }
  if (require_all)
    for (const auto& f : config_fields())
      if (!seen.count(f.key)) throw ConfigError(source + ": key '" + std::string(f.key) + "' is missing");
}

void apply_file(TrainConfig& c, const std::string& path, bool require_all) {
  if (!std::filesystem::exists(path)) throw ConfigError("config file not found: " + path);
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  apply_yaml_text(c, ss.str(), path, require_all);
}

void apply_set(TrainConfig& c, const std::string& assignment) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set '" + assignment + "': expected key=value");
  set_value(c, assignment.substr(0, eq), assignment.substr(eq + 1), "--set");
}

TrainConfig load_config(const ConfigSources& s) {
  // Which task? The last layer that names one decides; its file then sits between the defaults and the user's.
  TrainConfig probe;
  apply_file(probe, s.configs_dir + "/defaults.yaml", true);
  if (!s.file.empty()) apply_file(probe, s.file);
  for (const auto& a : s.sets) apply_set(probe, a);
  if (!s.task_override.empty()) set_value(probe, "task", s.task_override, "--task");
  const std::string task_file = s.configs_dir + "/tasks/" + probe.task + ".yaml";
  if (!std::filesystem::exists(task_file)) {
    std::string known;
    if (std::filesystem::is_directory(s.configs_dir + "/tasks"))
      for (const auto& e : std::filesystem::directory_iterator(s.configs_dir + "/tasks"))
        if (e.path().extension() == ".yaml") known += (known.empty() ? "" : ", ") + e.path().stem().string();
    throw ConfigError("unknown task '" + probe.task + "': no " + task_file + " (tasks: " + known + ")");
  }
  TrainConfig c;
  apply_file(c, s.configs_dir + "/defaults.yaml", true);
  apply_file(c, task_file);
  if (c.task != probe.task) throw ConfigError(task_file + ": key 'task': names '" + c.task + "'");
  if (!s.file.empty()) apply_file(c, s.file);
  for (const auto& a : s.sets) apply_set(c, a);
  c.task = probe.task;
  validate(c);
  resolve_kernels(c);
  return c;
}

std::string precision_error(const TrainConfig& c, const std::string& missing_isa) {
  if (c.precision != "bf16" || missing_isa.empty()) return "";
  return "key 'precision': bf16 needs " + missing_isa + "; use precision: fp32 on this machine";
}

namespace {
nn::KernelChoice kernels_of(const TrainConfig& c) {
  nn::Precision p = nn::Precision::kFp32;
  nn::parse_precision(c.precision, &p);
  try {
    return nn::choose_kernels(c.conv_kernel, c.bf16_kernel, p);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(e.what());
  }
}
}  // namespace

bool saved_sets_key(const std::string& path, const std::string& key) {
  try {
    const YAML::Node n = YAML::LoadFile(path);
    return n.IsMap() && n[key].IsDefined();
  } catch (const YAML::Exception&) {
    return false;
  }
}

void resolve_kernels(TrainConfig& c, bool saved_without_kernel_keys) {
  nn::KernelChoice k = kernels_of(c);
  if (saved_without_kernel_keys && c.bf16_kernel == "auto")  // the first bf16 mode: direct kernels, convs only
    k.layers = nn::Bf16Layers::kConvs, k.variant = nn::bf16::Variant::kDirect;
  c.conv_kernel = k.conv_name();
  c.bf16_kernel = k.bf16_name();
}

void validate(const TrainConfig& c) {
  if (const std::string e = precision_error(c, nn::bf16::missing_isa()); !e.empty()) throw ConfigError(e);
  kernels_of(c);
  if (c.actor_log_std_min >= c.actor_log_std_max)
    throw ConfigError("actor_log_std_min (" + format_double(c.actor_log_std_min) +
                      ") must be below actor_log_std_max (" + format_double(c.actor_log_std_max) + ")");
  if (c.batch_size > c.replay_capacity) throw ConfigError("batch_size must not exceed replay_capacity");
  // The warm-up (init_steps agent steps of random actions, no update before its end): a run no longer than it
  // would finish "done" having never trained.
  const int64_t warmup = c.init_steps * c.action_repeat;
  if (c.num_env_steps <= warmup)
    throw ConfigError("num_env_steps " + std::to_string(c.num_env_steps) + " does not pass the warm-up: init_steps " +
                      std::to_string(c.init_steps) + " agent steps × action_repeat " + std::to_string(c.action_repeat) +
                      " = " + std::to_string(warmup) + " env steps of random actions before the first update; " +
                      "raise num_env_steps above " + std::to_string(warmup) + " or lower init_steps");
  if (c.pixels()) {
    int s = static_cast<int>(c.image_size);
    s = (s - 3) / 2 + 1;
    for (int i = 1; i < c.num_conv_layers; ++i) s -= 2;
    if (s < 1)
      throw ConfigError("image_size " + std::to_string(c.image_size) + " is too small for " +
                        std::to_string(c.num_conv_layers) + " conv layers");
  }
}

std::string value_text(const TrainConfig& c, const ConfigField& f) {
  return std::visit(
      [&](auto member) -> std::string {
        using V = std::remove_cvref_t<decltype(c.*member)>;
        if constexpr (std::is_same_v<V, double>) return format_double(c.*member);
        else if constexpr (std::is_same_v<V, bool>) return c.*member ? "true" : "false";
        else if constexpr (std::is_same_v<V, int64_t>) return std::to_string(c.*member);
        else return c.*member;
      },
      f.member);
}

std::string to_yaml(const TrainConfig& c) {
  std::string out;
  for (const auto& f : config_fields()) out += std::string(f.key) + ": " + value_text(c, f) + "  # " + f.help + "\n";
  return out;
}

uint64_t config_hash(const TrainConfig& c) {
  std::string text;
  for (const auto& f : config_fields())
    if (!f.resumable) text += std::string(f.key) + "=" + value_text(c, f) + "\n";
  return nn::fnv1a(text.data(), text.size());
}

std::vector<std::string> resume_conflicts(const TrainConfig& saved, const TrainConfig& now) {
  std::vector<std::string> out;
  for (const auto& f : config_fields()) {
    if (f.resumable) continue;
    const std::string a = value_text(saved, f), b = value_text(now, f);
    if (a != b) out.push_back(std::string(f.key) + ": " + a + " (checkpoint) vs " + b + " (now)");
  }
  return out;
}

}  // namespace rcac
