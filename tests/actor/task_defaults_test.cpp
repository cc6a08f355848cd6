// task_defaults_test.cpp — configs/tasks/*.yaml hold PlaNet's action repeats, and a broken file is refused
// with a message naming the file and the key.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "actor/task_defaults.h"
#include "actor/tasks/registry.h"

namespace rcac {
namespace {

TEST(TaskDefaults, EveryTaskHasItsProtocolActionRepeat) {
  const std::pair<const char*, int> expected[] = {
      {"cartpole_swingup", 8}, {"reacher_easy", 4}, {"reacher_hard", 4}, {"ball_in_cup_catch", 4},
      {"finger_spin", 2},      {"finger_turn_easy", 2}, {"finger_turn_hard", 2}};
  for (auto [task, repeat] : expected) EXPECT_EQ(load_task_defaults(task).action_repeat, repeat) << task;
  EXPECT_EQ(task_names().size(), std::size(expected));
}

class BrokenTaskFile : public testing::Test {
 protected:
  void write(const std::string& body) {
    dir_ = std::filesystem::temp_directory_path() / ("rcac_cfg_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_ / "tasks");
    std::ofstream(dir_ / "tasks" / "cartpole_swingup.yaml") << body;
  }
  std::string error() {
    try {
      load_task_defaults("cartpole_swingup", dir_.string());
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }
  void TearDown() override {
    std::error_code ec;
    if (!dir_.empty()) std::filesystem::remove_all(dir_, ec);
  }
  std::filesystem::path dir_;
};

TEST_F(BrokenTaskFile, UnknownKeyIsNamed) {
  write("action_repaet: 8\n");
  EXPECT_NE(error().find("'action_repaet'"), std::string::npos) << error();
}
TEST_F(BrokenTaskFile, WrongTypeIsNamed) {
  write("action_repeat: eight\n");
  EXPECT_NE(error().find("wrong type"), std::string::npos) << error();
}
TEST_F(BrokenTaskFile, OutOfRangeIsNamed) {
  write("action_repeat: 0\n");
  EXPECT_NE(error().find("1..1000"), std::string::npos) << error();
}
TEST_F(BrokenTaskFile, MissingFileIsNamed) {
  dir_ = "/nonexistent/rcac";
  EXPECT_NE(error().find("/nonexistent/rcac/tasks/cartpole_swingup.yaml"), std::string::npos) << error();
  dir_.clear();
}

}  // namespace
}  // namespace rcac
