// config.h — the run configuration: one typed struct, a schema (key, type, range, help) that every source goes
// through, and the layering defaults.yaml < tasks/<task>.yaml < --config FILE < --set key=value.
// Must never accept a key it does not know or a value out of range: it throws ConfigError naming the key (and
// the nearest valid key for a typo). Pure data: no process, file-system or network side effects except reading.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace rcac {

struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Every hyperparameter of docs/design.md §1 (paper Table 1 and SAC-AE's defaults) plus the run's plumbing. The values
// here are only the struct's zero state: configs/defaults.yaml must set every key (load_config checks it).
struct TrainConfig {
  // run
  std::string task = "cartpole_swingup";
  std::string mode = "rcac";  // rcac | sac_ae | state
  int64_t seed = 1;
  int64_t num_env_steps = 500000;
  int64_t action_repeat = 1;
  int64_t init_steps = 1000;  // agent steps of uniform random actions; then this many updates at once
  int64_t eval_every = 10000;  // env steps
  int64_t eval_episodes = 10;
  int64_t threads = 0;  // 0: OMP_NUM_THREADS, else all cores
  // observation
  int64_t image_size = 84;
  int64_t frame_stack = 3;
  std::string render_quality = "dmc";  // dmc | fast
  // replay
  int64_t replay_capacity = 80000;
  int64_t batch_size = 128;
  double replay_ratio = 1.0;  // updates per agent step (multi-process runs); 0 = unlimited
  int64_t replay_slack = 8;
  // networks
  int64_t num_filters = 32;
  int64_t num_conv_layers = 4;
  int64_t feature_dim = 50;
  int64_t hidden_dim = 1024;
  double actor_log_std_min = -10;
  double actor_log_std_max = 2;
  // SAC
  double discount = 0.99;
  double init_temperature = 0.1;
  double alpha_lr = 1e-4;
  double alpha_beta = 0.5;
  double actor_lr = 1e-3;
  double actor_beta = 0.9;
  int64_t actor_update_every = 2;
  double critic_lr = 1e-3;
  double critic_beta = 0.9;
  double critic_tau = 0.01;
  double encoder_tau = 0.05;
  int64_t critic_target_update_every = 2;
  // RAE
  double encoder_lr = 1e-3;
  double decoder_lr = 1e-3;
  double decoder_weight_lambda = 1e-7;
  double decoder_latent_lambda = 1e-6;
  int64_t rae_bits = 5;
  // curiosity
  double p_curious = 0.2;
  double cure_reward_scale = 1.0;
  bool cure_reward_normalize = false;
  bool cure_critic_encoder_grad = true;  // false: the curious critic's step leaves the encoder alone
  // output
  int64_t train_log_every = 100;  // updates per train.csv row (means over the window)
  int64_t checkpoint_every = 10000;  // updates; 0 = only at stop
  int64_t checkpoint_keep = 2;
  bool checkpoint_replay = true;
  int64_t publish_every = 1;  // updates between weight publications (multi-process runs)
  int64_t sync_check_every = 100;  // updates between the ranks' state-hash comparisons (mpirun rcac-launch)
  int64_t actors = 2;         // rcac-launch
  int64_t actor_restarts = 5;  // per lane, with back-off
  bool eval_video = false;
  bool replay_checksums = false;
  std::string precision = "fp32";  // fp32 | bf16: the learner's conv and deconv products
  // The kernels that run it (common/nn/kernel_choice.h): "auto" until resolve_kernels() names this machine's.
  std::string conv_kernel = "auto";
  std::string bf16_kernel = "auto";

  bool pixels() const { return mode != "state"; }
  bool curious() const { return mode == "rcac"; }
};

using ConfigMember = std::variant<int64_t TrainConfig::*, double TrainConfig::*, bool TrainConfig::*,
                                  std::string TrainConfig::*>;

struct ConfigField {
  const char* key;
  ConfigMember member;
  double lo, hi;                     // inclusive range for numbers
  std::vector<std::string> choices;  // for strings; empty = any non-empty string
  bool resumable;                    // may differ between a checkpoint and the run that resumes it
  const char* help;
};

const std::vector<ConfigField>& config_fields();
// Why `precision` cannot run where the bf16 kernels lack `missing_isa` (bf16::missing_isa(); "" = they have all
// they need): the message validate() throws, or "" when the configuration can run.
std::string precision_error(const TrainConfig& c, const std::string& missing_isa);
const ConfigField* find_field(const std::string& key);
std::string nearest_key(const std::string& key);  // the schema key with the smallest edit distance

// Sets one key from text as YAML would read it ("1e-3", "true", "dmc"); `source` names where it came from.
void set_value(TrainConfig& c, const std::string& key, const std::string& value, const std::string& source);
// Applies every key of a YAML mapping file. require_all: every schema key must appear (defaults.yaml).
void apply_file(TrainConfig& c, const std::string& path, bool require_all = false);
void apply_yaml_text(TrainConfig& c, const std::string& text, const std::string& source, bool require_all = false);
// "key=value"
void apply_set(TrainConfig& c, const std::string& assignment);

struct ConfigSources {
  std::string configs_dir;         // holds defaults.yaml and tasks/
  std::string file;                // --config (optional)
  std::vector<std::string> sets;   // --set key=value, in order
  std::string task_override;       // --task (optional; wins over files)
};
// defaults.yaml < tasks/<task>.yaml < file < sets (task from the last of these that names it).
TrainConfig load_config(const ConfigSources& s);

// Cross-key checks (after all layers): throws ConfigError.
void validate(const TrainConfig& c);
// conv_kernel / bf16_kernel "auto" → the names of this machine's default kernels (load_config and a resume call
// it, so that config.yaml says what ran). saved_without_kernel_keys: the config was saved by an rcac older than
// those keys, whose bf16 learner rounded the convolutions only — "auto" then names that kernel (…/direct/convs).
void resolve_kernels(TrainConfig& c, bool saved_without_kernel_keys = false);
// Whether the YAML mapping in `path` sets `key` (false for a file that is not one).
bool saved_sets_key(const std::string& path, const std::string& key);

std::string to_yaml(const TrainConfig& c);  // every key, schema order, with help comments
std::string value_text(const TrainConfig& c, const ConfigField& f);
// Hash of the keys that define the run (everything not resumable): segment headers and checkpoints carry it.
uint64_t config_hash(const TrainConfig& c);
// Keys that differ and may not: "key: saved → now".
std::vector<std::string> resume_conflicts(const TrainConfig& saved, const TrainConfig& now);

}  // namespace rcac
