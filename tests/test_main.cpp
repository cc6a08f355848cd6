// test_main.cpp — gtest main for every rcac test binary: installs the MuJoCo hooks and fails any test during
// which MuJoCo printed a warning (MuJoCo's own test guard habit). Must never hide a warning.
#include <gtest/gtest.h>

#include "actor/mujoco_runtime.h"

namespace {

class MujocoWarningGuard : public testing::EmptyTestEventListener {
  void OnTestStart(const testing::TestInfo&) override { before_ = rcac::mujoco_warning_count(); }
  void OnTestEnd(const testing::TestInfo&) override {
    const long added = rcac::mujoco_warning_count() - before_;
    if (added != 0) ADD_FAILURE() << "MuJoCo printed " << added << " warning(s) during this test (see stderr)";
  }
  long before_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  rcac::install_mujoco_handlers();
  testing::UnitTest::GetInstance()->listeners().Append(new MujocoWarningGuard);
  return RUN_ALL_TESTS();
}
