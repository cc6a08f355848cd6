// rollout_test.cpp — rcac-rollout as a user runs it (a real child process): the CSV's header and rows, the
// actions-file semantics (restart at line 1 each episode, last line repeats), frames, and exit status 2 with a
// clear message for an unknown task or bad actions.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "actor/pixel_env.h"
#include "tests/tools/run_command.h"

namespace rcac {
namespace {

using Result = testing::CommandResult;

// stdout and stderr together when merge is set
Result run(const std::string& args, bool merge_stderr = false) {
  return testing::run_command(std::string(RCAC_ROLLOUT_BIN) + " " + args + (merge_stderr ? " 2>&1" : " 2>/dev/null"));
}

std::vector<std::vector<std::string>> csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line)) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    std::string c;
    while (std::getline(ls, c, ',')) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

std::string temp_file(const std::string& name, const std::string& body) {
  const auto path = std::filesystem::temp_directory_path() / (name + std::to_string(::getpid()));
  std::ofstream(path) << body;
  return path.string();
}

TEST(Rollout, PrintsAHeaderThenOneRowPerAgentStepAfterTheResetRow) {
  const Result r = run("--task cartpole_swingup --seed 0 --episodes 2 --steps 4");
  ASSERT_EQ(r.status, 0);
  const auto rows = csv(r.out);
  ASSERT_EQ(rows.size(), 1u + 2 * 5);
  EXPECT_EQ(rows[0][0], "episode");
  EXPECT_EQ(rows[0][3], "cart_position");
  EXPECT_EQ(rows[0].size(), 3u + 5);
  EXPECT_EQ(rows[1][1], "0");
  EXPECT_EQ(rows[1][2], "0");
  EXPECT_EQ(rows[6][0], "1");
  EXPECT_EQ(rows[10][1], "4");
}

TEST(Rollout, ActionsFileRestartsEachEpisodeAndKeepsItsLastLine) {
  const std::string file = temp_file("rcac_actions_", "0.5,-0.25\n-1,1\n0.125,0.75\n");
  const Result r = run("--task reacher_easy --seed 4 --episodes 2 --steps 6 --actions " + file);
  ASSERT_EQ(r.status, 0);
  const auto rows = csv(r.out);
  ASSERT_EQ(rows.size(), 1u + 2 * 7);

  PixelEnvOptions o;
  o.action_repeat = 4;  // configs/tasks/reacher_easy.yaml
  o.pixels = false;
  PixelEnv env("reacher_easy", 4, o);
  const std::vector<std::vector<double>> lines = {{0.5, -0.25}, {-1, 1}, {0.125, 0.75}};
  int row = 1;
  for (int e = 0; e < 2; ++e) {
    env.reset();
    for (int s = 0; s <= 6; ++s, ++row) {
      double reward = 0;
      if (s > 0) reward = env.step(lines[std::min(s - 1, 2)]).reward;
      EXPECT_EQ(std::stod(rows[row][2]), reward);
      for (size_t i = 0; i < env.state().size(); ++i)
        EXPECT_EQ(std::stod(rows[row][3 + i]), env.state()[i]) << "episode " << e << " step " << s;  // %.17g round-trips
    }
  }
  std::filesystem::remove(file);
}

TEST(Rollout, UnknownTaskListsValidTasksAndExitsTwo) {
  const Result r = run("--task cheetah_run --seed 0", true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("valid tasks"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("finger_spin"), std::string::npos) << r.out;
}

TEST(Rollout, ActionOfTheWrongSizeOrNotFiniteIsAClearError) {
  const std::string wrong = temp_file("rcac_wrong_", "0.1,0.2\n");
  Result r = run("--task cartpole_swingup --seed 0 --actions " + wrong, true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("expected 1 comma-separated values, got 2"), std::string::npos) << r.out;
  const std::string nan = temp_file("rcac_nan_", "0.1\nnan\n");
  r = run("--task cartpole_swingup --seed 0 --actions " + nan, true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find(":2: action is not finite"), std::string::npos) << r.out;
  std::filesystem::remove(wrong);
  std::filesystem::remove(nan);
}

TEST(Rollout, WritesFramesAndAContactSheet) {
  const auto dir = std::filesystem::temp_directory_path() / ("rcac_frames_" + std::to_string(::getpid()));
  const Result r = run("--task finger_spin --seed 0 --steps 3 --policy random --quality fast --size 64 --frames " +
                       dir.string());
  ASSERT_EQ(r.status, 0);
  EXPECT_TRUE(std::filesystem::exists(dir / "ep000_step0000.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "ep000_step0003.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "contact_sheet.png"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace rcac
