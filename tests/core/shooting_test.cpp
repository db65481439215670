// The shooting's tolerance schedule (core/src/shooting.hpp, shooting::Precision) on a residual
// whose "integration error" is known: F(z) + K·tolerance·sin(ω·Σz), a mildly nonlinear F with
// its root at z* = (1, −1.5, 0.5), an error amplification K = 10 and a noise that varies with z
// on the scale of the Jacobian's steps. Every evaluation's tolerance is recorded.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "shooting.hpp"

namespace apsis {
namespace {

constexpr double kAmplification = 10.0;
constexpr double kNoiseFrequency = 1e3;
constexpr double kGoal = 1e-7;
// The goal is tested at the finest tolerance only, where the noise is K·1e-9 = 1e-8: a tenth of
// the goal, as in the averaged solver (kOdeTol 1e-9 against kShootingTol 1e-8).
constexpr shooting::Precision kSchedule{1e-9, 1e-6, 1e-3, 1e-6};

Eigen::Vector3d root() { return {1.0, -1.5, 0.5}; }

Eigen::VectorXd exact_residual(const Eigen::VectorXd& z) {
  const Eigen::Vector3d d = z - root();
  Eigen::Matrix3d a;
  a << 3.0, 1.0, 0.0, 1.0, 4.0, 1.0, 0.0, 1.0, 2.0;
  return a * d + 0.2 * d.cwiseProduct(d);
}

struct Recorder {
  std::vector<double> tolerances;
  void operator()(const Eigen::VectorXd& z, double tolerance, Eigen::VectorXd& out) {
    tolerances.push_back(tolerance);
    out = exact_residual(z);
    out.array() += kAmplification * tolerance * std::sin(kNoiseFrequency * z.sum());
  }
};

shooting::Result solve(Recorder& recorder, const shooting::Precision& precision, Eigen::VectorXd& z) {
  auto residual = [&recorder](const Eigen::VectorXd& x, double tolerance, Eigen::VectorXd& out) {
    recorder(x, tolerance, out);
  };
  return shooting::solve(residual, precision, z, 1e-14, 200, kGoal, [] { return false; });
}

TEST(ShootingPrecision, FliesCoarselyFarFromTheRootAndEndsAtTheFinestTolerance) {
  Recorder recorder;
  Eigen::VectorXd z = root() + Eigen::Vector3d(0.8, -0.6, 0.7);
  const shooting::Result result = solve(recorder, kSchedule, z);
  ASSERT_TRUE(result.converged);
  ASSERT_FALSE(recorder.tolerances.empty());
  EXPECT_EQ(recorder.tolerances.front(), kSchedule.coarsest);
  EXPECT_EQ(recorder.tolerances.back(), kSchedule.finest);
  for (std::size_t i = 1; i < recorder.tolerances.size(); ++i) {
    EXPECT_LE(recorder.tolerances[i], recorder.tolerances[i - 1]) << "evaluation " << i;
  }
  // The root within the goal plus the finest tolerance's noise, not the coarse one's (1e-5).
  EXPECT_LT(exact_residual(z).cwiseAbs().maxCoeff(), kGoal + kAmplification * kSchedule.finest);
  long coarse = 0;
  for (double t : recorder.tolerances) coarse += t > 100.0 * kSchedule.finest ? 1 : 0;
  EXPECT_GE(coarse, 4) << "the first Jacobian (3 unknowns) and at least one step at >= 1e-7";
}

TEST(ShootingPrecision, AtFinestFliesEveryEvaluationAtTheFinestTolerance) {
  Recorder recorder;
  Eigen::VectorXd z = root() + Eigen::Vector3d(0.8, -0.6, 0.7);
  ASSERT_TRUE(solve(recorder, kSchedule.at_finest(), z).converged);
  for (double t : recorder.tolerances) EXPECT_EQ(t, kSchedule.finest);
}

// At the root itself with no noise there (Σz* = 0), the first, coarse, evaluation is
// within the goal; it counts only once flown again at the finest tolerance.
TEST(ShootingPrecision, AnIterateWithinTheGoalAtACoarseToleranceIsFlownAgainAtTheFinest) {
  Recorder recorder;
  Eigen::VectorXd z = root();
  ASSERT_NEAR(std::sin(kNoiseFrequency * z.sum()), 0.0, 1e-12);
  ASSERT_TRUE(solve(recorder, kSchedule, z).converged);
  ASSERT_EQ(recorder.tolerances.size(), 2U);
  EXPECT_EQ(recorder.tolerances[0], kSchedule.coarsest);
  EXPECT_EQ(recorder.tolerances[1], kSchedule.finest);
}

}  // namespace
}  // namespace apsis
