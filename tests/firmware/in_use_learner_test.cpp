#include "psocal/firmware/in_use_learner.hpp"

#include <gtest/gtest.h>

namespace psocal::firmware {
namespace {

// A model that reads `gain` g for every 1 g of counts (counts are g here: K = gain I, f0 = 0).
InverseModel<double> gain(double g) {
  InverseModel<double> m;
  m.K = g * Mat3<double>::Identity();
  m.f0 = Vec3<double>::Zero();
  return m;
}

CalibrationRecord record_with(double ka0) {
  CalibrationRecord r;
  r.Ka[0] = ka0;
  return r;
}

const Vec3<double> kPoses[4] = {{1, 0, 0}, {0, 1, 0}, {0, 0, -1}, {0.6, 0.8, 0}};

TEST(InUseLearner, GravityErrorIsTheNormLessGravity) {
  EXPECT_NEAR(gravity_error_g(gain(1.01), Vec3<double>(0, 0, 1), 1.0), 0.01, 1e-15);
  EXPECT_NEAR(gravity_error_g(gain(1.0), Vec3<double>(0.6, 0.8, 0), 0.98), 0.02, 1e-15);
}

TEST(InUseLearner, SolvingIsMarkedUntilTheSolverEnds) {
  InUseLearner<double> learner;
  EXPECT_FALSE(learner.solving());
  EXPECT_FALSE(learner.end_solving()) << "a run that was not a candidate's";
  learner.begin_solving();
  EXPECT_TRUE(learner.solving());
  EXPECT_TRUE(learner.end_solving());
  EXPECT_FALSE(learner.solving());
  EXPECT_FALSE(learner.end_solving());
}

TEST(InUseLearner, AdoptHoldsTheCandidateUntilDiscardedOrReset) {
  InUseLearner<double> learner;
  EXPECT_FALSE(learner.has_candidate());
  learner.adopt(record_with(5.0e5), gain(1.0));
  ASSERT_TRUE(learner.has_candidate());
  EXPECT_EQ(learner.candidate().Ka[0], 5.0e5);
  learner.discard();
  EXPECT_FALSE(learner.has_candidate());

  learner.adopt(record_with(6.0e5), gain(1.0));
  learner.begin_solving();
  learner.reset();
  EXPECT_FALSE(learner.has_candidate());
  EXPECT_FALSE(learner.solving());
}

TEST(InUseLearner, ABetterCandidateIsJudgedBetterOnceTheHoldoutIsSeen) {
  InUseLearner<double> learner;
  learner.adopt(record_with(5.0e5), gain(1.0));    // exact
  const InverseModel<double> active = gain(1.01);  // 1 % off
  EXPECT_EQ(learner.judge(active, kPoses[0], 1.0, 3, 0.8), CandidateVerdict::kJudging);
  EXPECT_EQ(learner.judge(active, kPoses[1], 1.0, 3, 0.8), CandidateVerdict::kJudging);
  EXPECT_EQ(learner.judge(active, kPoses[2], 1.0, 3, 0.8), CandidateVerdict::kBetter);
  EXPECT_EQ(learner.judge(active, kPoses[3], 1.0, 3, 0.8), CandidateVerdict::kBetter)
      << "every pose after the holdout is judged again";
  EXPECT_TRUE(learner.has_candidate()) << "the verdict leaves what to do to the caller";
}

TEST(InUseLearner, AWorseCandidateIsNotBetter) {
  InUseLearner<double> learner;
  learner.adopt(record_with(5.0e5), gain(1.02));
  EXPECT_EQ(learner.judge(gain(1.01), kPoses[0], 1.0, 1, 0.8), CandidateVerdict::kNotBetter);
}

TEST(InUseLearner, TheImprovementRatioBoundsTheCandidatesRms) {
  // Candidate 0.9 % off against the active's 1 %: an RMS ratio of 0.9.
  for (const double improvement : {0.8, 0.95}) {
    InUseLearner<double> learner;
    learner.adopt(record_with(5.0e5), gain(1.009));
    CandidateVerdict verdict = CandidateVerdict::kJudging;
    for (const Vec3<double>& pose : kPoses) {
      verdict = learner.judge(gain(1.01), pose, 1.0, 4, improvement);
    }
    EXPECT_EQ(verdict, improvement > 0.9 ? CandidateVerdict::kBetter : CandidateVerdict::kNotBetter)
        << improvement;
  }
}

TEST(InUseLearner, TheScoreIsOverHeldOutPosesPooled) {
  // Squares summed over the held-out poses: a pose both read 5 % off outweighs the three the
  // candidate reads exactly and the active 0.1 % off.
  InUseLearner<double> learner;
  learner.adopt(record_with(5.0e5), gain(1.0));
  const InverseModel<double> active = gain(1.001);
  for (int i = 0; i < 3; ++i) learner.judge(active, kPoses[i], 1.0, 4, 0.8);
  // The last pose reads 1.05 g on the candidate (counts of 1.05 g), 1.05105 g on the active:
  // both about 0.05 g off, so the pooled RMS ratio is near 1.
  EXPECT_EQ(learner.judge(active, 1.05 * kPoses[3], 1.0, 4, 0.8), CandidateVerdict::kNotBetter);
}

TEST(InUseLearner, AdoptingANewCandidateStartsItsScoreAfresh) {
  InUseLearner<double> learner;
  learner.adopt(record_with(5.0e5), gain(1.02));
  EXPECT_EQ(learner.judge(gain(1.01), kPoses[0], 1.0, 1, 0.8), CandidateVerdict::kNotBetter);
  learner.adopt(record_with(5.1e5), gain(1.0));
  EXPECT_EQ(learner.judge(gain(1.01), kPoses[0], 1.0, 2, 0.8), CandidateVerdict::kJudging);
  EXPECT_EQ(learner.judge(gain(1.01), kPoses[1], 1.0, 2, 0.8), CandidateVerdict::kBetter);
}

}  // namespace
}  // namespace psocal::firmware
