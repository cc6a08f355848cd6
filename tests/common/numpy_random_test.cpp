// numpy_random_test.cpp — NumpyRandomState against values printed by numpy 1.24.2 (Debian python3-numpy):
//   rs = np.random.RandomState(seed); rs.random_sample(5); rs.randn(5); ...
// Exact equality: the algorithm is deterministic integer arithmetic plus the same double expressions.
#include <gtest/gtest.h>

#include "common/numpy_random.h"

namespace rcac {
namespace {

TEST(NumpyRandomState, RandomSampleMatchesNumpyForSeveralSeeds) {
  const struct {
    uint32_t seed;
    double expected[5];
  } cases[] = {
      {0, {0.5488135039273248, 0.7151893663724195, 0.6027633760716439, 0.5448831829968969, 0.4236547993389047}},
      {1, {0.417022004702574, 0.7203244934421581, 0.00011437481734488664, 0.30233257263183977, 0.14675589081711304}},
      {42, {0.3745401188473625, 0.9507143064099162, 0.7319939418114051, 0.5986584841970366, 0.15601864044243652}},
      {4294967295u, {0.0976320289940138, 0.9123828453026218, 0.78903530185164, 0.7800035981134678, 0.01793967398674523}},
  };
  for (const auto& c : cases) {
    NumpyRandomState rs(c.seed);
    for (double e : c.expected) EXPECT_EQ(rs.random_sample(), e) << "seed " << c.seed;
  }
}

TEST(NumpyRandomState, RandnIsTheLegacyPolarMethod) {
  NumpyRandomState rs0(0);
  for (double e : {1.764052345967664, 0.4001572083672233, 0.9787379841057392, 2.240893199201458, 1.8675579901499675})
    EXPECT_EQ(rs0.randn(), e);
  NumpyRandomState rs7(7);
  for (double e : {1.690525703800356, -0.4659373705408328, 0.0328201636785844, 0.40751628299650783, -0.7889230286257386})
    EXPECT_EQ(rs7.randn(), e);
}

TEST(NumpyRandomState, GaussianCacheSurvivesInterveningUniformDraws) {
  // a = randn(); b = uniform(-1, 2); c = randn(); randn(0); d = randn()   with RandomState(3)
  NumpyRandomState rs(3);
  EXPECT_EQ(rs.randn(), 1.7886284734303186);
  EXPECT_EQ(rs.uniform(-1, 2), -0.12728578326116702);
  EXPECT_EQ(rs.randn(), 0.43650985051198943);  // the cached second value of the first pair
  EXPECT_EQ(rs.randn(), 0.9805538702908831);   // randn(0) draws nothing
}

TEST(NumpyRandomState, RegeneratesTheKeyAfter624Words) {
  NumpyRandomState rs(5);
  for (int i = 0; i < 1000; ++i) rs.random_sample();
  EXPECT_EQ(rs.random_sample(), 0.7162461489862848);
}

TEST(NumpyRandomState, SavedStateReplaysTheSameFuture) {
  NumpyRandomState a(11);
  a.randn();  // leaves a cached Gaussian
  const auto saved = a.state();
  const double x = a.randn(), y = a.random_sample();
  NumpyRandomState b(99);
  b.set_state(saved);
  EXPECT_EQ(b.randn(), x);
  EXPECT_EQ(b.random_sample(), y);
}

}  // namespace
}  // namespace rcac
