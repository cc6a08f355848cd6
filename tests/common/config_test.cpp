// config_test.cpp — the configuration's layering, its errors (unknown key with the nearest one, wrong type, out of
// range, missing task) and the resolved file round trip, on the real configs/ folder.
#include "common/config.h"
#include "common/nn/bf16.h"
#include "common/nn/kernels/conv3x3_avx512.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace rcac {
namespace {

const std::string kConfigs = std::string(RCAC_SOURCE_DIR) + "/configs";

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, DefaultsFileSetsEveryKeyToThePapersValue) {
  TrainConfig c;
  apply_file(c, kConfigs + "/defaults.yaml", /*require_all=*/true);
  EXPECT_EQ(c.batch_size, 128);
  EXPECT_EQ(c.replay_capacity, 80000);
  EXPECT_DOUBLE_EQ(c.discount, 0.99);
  EXPECT_DOUBLE_EQ(c.p_curious, 0.2);
  EXPECT_DOUBLE_EQ(c.critic_tau, 0.01);
  EXPECT_DOUBLE_EQ(c.encoder_tau, 0.05);
  EXPECT_DOUBLE_EQ(c.alpha_lr, 1e-4);
  EXPECT_DOUBLE_EQ(c.alpha_beta, 0.5);
  EXPECT_DOUBLE_EQ(c.init_temperature, 0.1);
  EXPECT_DOUBLE_EQ(c.decoder_latent_lambda, 1e-6);
  EXPECT_DOUBLE_EQ(c.decoder_weight_lambda, 1e-7);
  EXPECT_EQ(c.hidden_dim, 1024);
  EXPECT_EQ(c.feature_dim, 50);
  EXPECT_EQ(c.init_steps, 1000);
  EXPECT_EQ(c.eval_every, 10000);
  EXPECT_FALSE(c.cure_reward_normalize);
  EXPECT_TRUE(c.cure_critic_encoder_grad);
}

TEST(Config, MissingKeyInTheDefaultsIsAnError) {
  TrainConfig c;
  EXPECT_NE(error_of([&] { apply_yaml_text(c, "seed: 3\n", "x.yaml", true); }).find("is missing"), std::string::npos);
}

TEST(Config, LayersApplyInOrderDefaultsTaskFileSet) {
  const std::string file = ::testing::TempDir() + "/cfg_layers.yaml";
  std::ofstream(file) << "task: reacher_easy\nbatch_size: 64\nseed: 5\n";
  ConfigSources s{kConfigs, file, {"seed=9"}, ""};
  const TrainConfig c = load_config(s);
  EXPECT_EQ(c.task, "reacher_easy");
  EXPECT_EQ(c.action_repeat, 4);  // from tasks/reacher_easy.yaml
  EXPECT_EQ(c.batch_size, 64);    // from the file
  EXPECT_EQ(c.seed, 9);           // --set wins
  s.task_override = "finger_spin";
  EXPECT_EQ(load_config(s).action_repeat, 2);
}

TEST(Config, UnknownKeyNamesTheNearestValidKey) {
  TrainConfig c;
  const std::string e = error_of([&] { apply_set(c, "critic_lrr=0.1"); });
  EXPECT_NE(e.find("'critic_lrr'"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'critic_lr'"), std::string::npos) << e;
  const std::string file = ::testing::TempDir() + "/cfg_typo.yaml";
  std::ofstream(file) << "batchsize: 3\n";
  const std::string e2 = error_of([&] { apply_file(c, file); });
  EXPECT_NE(e2.find(file), std::string::npos) << e2;
  EXPECT_NE(e2.find("did you mean 'batch_size'"), std::string::npos) << e2;
}

TEST(Config, WrongTypesAndOutOfRangeValuesNameTheKey) {
  TrainConfig c;
  EXPECT_NE(error_of([&] { apply_set(c, "batch_size=12.5"); }).find("expected an integer"), std::string::npos);
  EXPECT_NE(error_of([&] { apply_set(c, "checkpoint_replay=maybe"); }).find("true or false"), std::string::npos);
  EXPECT_NE(error_of([&] { apply_set(c, "discount=1.5"); }).find("outside"), std::string::npos);
  EXPECT_NE(error_of([&] { apply_set(c, "mode=ppo"); }).find("not one of rcac, sac_ae, state"), std::string::npos);
  EXPECT_NE(error_of([&] { apply_set(c, "noequals"); }).find("key=value"), std::string::npos);
  EXPECT_EQ(c.batch_size, TrainConfig{}.batch_size);  // nothing half-applied
}

TEST(Config, UnknownTaskListsTheKnownOnes) {
  const std::string e = error_of([&] { load_config({kConfigs, "", {}, "cartpole_swingupp"}); });
  EXPECT_NE(e.find("unknown task 'cartpole_swingupp'"), std::string::npos) << e;
  EXPECT_NE(e.find("cartpole_swingup"), std::string::npos) << e;
}

TEST(Config, CrossKeyChecks) {
  EXPECT_NE(error_of([&] { load_config({kConfigs, "", {"image_size=16", "num_conv_layers=8"}, ""}); }).find("too small"),
            std::string::npos);
  EXPECT_NE(error_of([&] { load_config({kConfigs, "", {"actor_log_std_min=-1", "actor_log_std_max=-2"}, ""}); })
                .find("must be below"),
            std::string::npos);
}

// A run that cannot pass its warm-up never trains: refused, naming the warm-up's env steps (cartpole: action repeat 8,
// so 1 000 init steps are 8 000 env steps; the report's grid of num_env_steps 4 000 finished "done" with 0 updates).
TEST(Config, ARunThatNeverPassesTheWarmUpIsRefusedNamingItsEnvSteps) {
  const std::string e = error_of([&] { load_config({kConfigs, "", {"num_env_steps=4000"}, "cartpole_swingup"}); });
  EXPECT_NE(e.find("num_env_steps 4000 does not pass the warm-up"), std::string::npos) << e;
  EXPECT_NE(e.find("1000 agent steps × action_repeat 8 = 8000 env steps"), std::string::npos) << e;
  EXPECT_FALSE(error_of([&] { load_config({kConfigs, "", {"num_env_steps=8000"}, "cartpole_swingup"}); }).empty());
  EXPECT_TRUE(error_of([&] { load_config({kConfigs, "", {"num_env_steps=8008"}, "cartpole_swingup"}); }).empty());
  EXPECT_TRUE(
      error_of([&] { load_config({kConfigs, "", {"num_env_steps=4000", "init_steps=100"}, "cartpole_swingup"}); })
          .empty());
}

// precision: bf16 where the CPU lacks AVX512-BF16 stops at validation naming the key and the instruction set (the
// message for a given missing set is tested directly, so it is tested on every CPU); fp32 runs everywhere.
TEST(Config, Bf16WithoutTheInstructionSetIsRefusedNamingTheKeyAndTheSet) {
  TrainConfig c;
  c.precision = "bf16";
  const std::string e = precision_error(c, "AVX512-BF16 (this CPU lacks it)");
  EXPECT_NE(e.find("key 'precision'"), std::string::npos) << e;
  EXPECT_NE(e.find("AVX512-BF16"), std::string::npos) << e;
  EXPECT_EQ(precision_error(c, ""), "") << "a CPU with the instructions runs it";
  c.precision = "fp32";
  EXPECT_EQ(precision_error(c, "AVX512-BF16 (this CPU lacks it)"), "");
  const std::string here = error_of([&] { load_config({kConfigs, "", {"precision=bf16"}, ""}); });
  if (nn::bf16::missing_isa().empty())
    EXPECT_EQ(here, "") << "this CPU has AVX512-BF16";
  else
    EXPECT_NE(here.find("key 'precision'"), std::string::npos) << here;
  EXPECT_NE(error_of([&] { load_config({kConfigs, "", {"precision=fp16"}, ""}); }).find("precision"),
            std::string::npos);
}

// conv_kernel and bf16_kernel: "auto" is resolved at load to the kernels this machine runs (so config.yaml names
// them), a named kernel runs as named, and every name this machine cannot run, or that does not fit the precision,
// is refused naming the key.
TEST(Config, KernelKeysResolveToTheKernelsThatRunAndRefuseBadNames) {
  const TrainConfig fp32 = load_config({kConfigs, "", {}, ""});
  EXPECT_EQ(fp32.conv_kernel, nn::avx512::available() ? "winograd" : "gemm")
      << "auto is the Winograd fp32 kernel, or the portable path on a CPU without AVX-512";
  EXPECT_EQ(fp32.bf16_kernel, "none") << "an fp32 run names no bf16 kernel";
  EXPECT_EQ(load_config({kConfigs, "", {"conv_kernel=gemm"}, ""}).conv_kernel, "gemm");
  if (nn::avx512::available()) {
    EXPECT_EQ(load_config({kConfigs, "", {"conv_kernel=direct"}, ""}).conv_kernel, "direct");
  } else {  // a run that started on an AVX-512 kernel does not silently change kernels (and bits) here
    const std::string e = error_of([&] { load_config({kConfigs, "", {"conv_kernel=winograd"}, ""}); });
    EXPECT_NE(e.find("lacks AVX-512"), std::string::npos) << e;
    EXPECT_NE(e.find("--set conv_kernel=gemm"), std::string::npos) << e;
  }
  const std::string bad_conv = error_of([&] { load_config({kConfigs, "", {"conv_kernel=fft"}, ""}); });
  EXPECT_NE(bad_conv.find("conv_kernel"), std::string::npos) << bad_conv;
  const std::string fp32_named =
      error_of([&] { load_config({kConfigs, "", {"bf16_kernel=emulated/direct/all"}, ""}); });
  EXPECT_NE(fp32_named.find("precision is fp32"), std::string::npos) << fp32_named;
  if (!nn::bf16::missing_isa().empty()) GTEST_SKIP() << "no bf16 here: " << nn::bf16::missing_isa();
  const std::string bf16_gemm = error_of([&] { load_config({kConfigs, "", {"precision=bf16", "conv_kernel=gemm"}, ""}); });
  EXPECT_NE(bf16_gemm.find("fp32 portable path"), std::string::npos) << bf16_gemm;
  const std::string family = nn::bf16::cpu_has_amx() ? "amx" : "avx512-bf16";  // not the process's current choice
  EXPECT_EQ(load_config({kConfigs, "", {"precision=bf16"}, ""}).bf16_kernel,
            family + "/" + nn::bf16::variant_name(nn::bf16::auto_variant(nn::bf16::default_impl())) + "/convs")
      << "auto: this CPU's family, its default variant, the conv layers (the setting with a clean learning check)";
  for (const char* name : {"emulated/direct/convs", "avx512-bf16/direct/convs", "avx512-bf16/direct/all"})
    EXPECT_EQ(load_config({kConfigs, "", {"precision=bf16", std::string("bf16_kernel=") + name}, ""}).bf16_kernel,
              name);
  for (const char* bad : {"avx512-bf16/fft/all", "avx512-bf16/direct", "neon/direct/all", "avx512-bf16/direct/most",
                          "none"}) {
    const std::string e = error_of([&] { load_config({kConfigs, "", {"precision=bf16", std::string("bf16_kernel=") + bad}, ""}); });
    EXPECT_NE(e.find("key 'bf16_kernel'"), std::string::npos) << bad << ": " << e;
  }
  // The Winograd variant is refused for runs, saying why and what to name instead.
  const std::string wino =
      error_of([&] { load_config({kConfigs, "", {"precision=bf16", "bf16_kernel=avx512-bf16/winograd/all"}, ""}); });
  EXPECT_NE(wino.find("accuracy bound"), std::string::npos) << wino;
  EXPECT_NE(wino.find("avx512-bf16/direct/all"), std::string::npos) << wino;
  if (!nn::bf16::cpu_has_amx()) {
    const std::string e =
        error_of([&] { load_config({kConfigs, "", {"precision=bf16", "bf16_kernel=amx/direct/all"}, ""}); });
    EXPECT_NE(e.find("AMX"), std::string::npos) << e;
    // The refusal names what runs here instead, and that name loads.
    const std::string instead = "bf16_kernel=" + family + "/direct/all";
    EXPECT_NE(e.find("--set " + instead), std::string::npos) << e;
    EXPECT_EQ(load_config({kConfigs, "", {"precision=bf16", instead}, ""}).bf16_kernel, family + "/direct/all");
  }
  // A run saved before the key existed rounded the convs only, on the direct kernel: resuming it keeps that.
  TrainConfig old = load_config({kConfigs, "", {"precision=bf16"}, ""});
  old.bf16_kernel = "auto";
  resolve_kernels(old, true);
  EXPECT_EQ(old.bf16_kernel, family + "/direct/convs");
}

TEST(Config, ResolvedYamlReadsBackToTheSameConfig) {
  const TrainConfig c = load_config({kConfigs, "", {"alpha_lr=3e-5", "mode=sac_ae", "seed=4294967295"}, ""});
  TrainConfig back;
  apply_yaml_text(back, to_yaml(c), "resolved", true);
  EXPECT_EQ(to_yaml(back), to_yaml(c));
  EXPECT_DOUBLE_EQ(back.alpha_lr, 3e-5);
  EXPECT_EQ(config_hash(back), config_hash(c));
}

TEST(Config, HashAndResumeConflictsIgnoreOnlyResumableKeys) {
  const TrainConfig a = load_config({kConfigs, "", {}, ""});
  TrainConfig b = a;
  b.num_env_steps = 7, b.threads = 1, b.checkpoint_every = 3;
  EXPECT_EQ(config_hash(a), config_hash(b));
  EXPECT_TRUE(resume_conflicts(a, b).empty());
  b.critic_lr = 0.5;
  EXPECT_NE(config_hash(a), config_hash(b));
  const auto conflicts = resume_conflicts(a, b);
  ASSERT_EQ(conflicts.size(), 1u);
  EXPECT_NE(conflicts[0].find("critic_lr"), std::string::npos);
}

}  // namespace
}  // namespace rcac
