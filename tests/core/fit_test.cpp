#include "apsis/fit.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "apsis/constants.hpp"

namespace apsis {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

// Uniform samples on [t0, t1], both ends included.
Eigen::VectorXd uniform_times(double t0, double t1, int n) {
  return Eigen::VectorXd::LinSpaced(n, t0, t1);
}

Eigen::VectorXd sample_basis(FitBasis basis, const Eigen::VectorXd& c, double t0, double t1,
                             double period, const Eigen::VectorXd& t) {
  Eigen::VectorXd y(t.size());
  for (Eigen::Index j = 0; j < t.size(); ++j) y(j) = evaluate_basis(basis, c, t0, t1, period, t(j));
  return y;
}

Eigen::VectorXd random_coefficients(int m, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd c(m);
  for (int j = 0; j < m; ++j) c(j) = u(rng);
  return c;
}

FitOptions count_options(FitBasis basis, int count, double period_factor = 1.0) {
  FitOptions o;
  o.basis = basis;
  o.coefficients = count;
  o.fourier_period_factor = period_factor;
  return o;
}

// Recovery tolerance for a consistent least-squares problem solved by a backward-stable method:
// ‖Δc‖/‖c‖ ≲ κ·(‖ΔA‖/‖A‖ + ‖Δy‖/‖y‖), where both relative perturbations are a small multiple of
// the count m times ε (Householder QR over m columns, the basis recurrences of length m).
double recovery_tolerance(double condition_number, int m) {
  return condition_number * static_cast<double>(m) * kEps;
}

TEST(FitFourier, RecoversKnownCoefficientsOfManySizesToConditioningTimesEpsilon) {
  std::mt19937_64 rng(20261213);
  for (int m : {1, 3, 5, 11, 21, 41, 81, 161, 317, 563}) {
    const double t0 = 1234.5;
    const double t1 = t0 + 5000.0;
    const int n = 3 * m + 7;
    const Eigen::VectorXd t = uniform_times(t0, t1, n);
    const Eigen::VectorXd c = random_coefficients(m, rng);
    const Eigen::VectorXd y = sample_basis(FitBasis::kFourier, c, t0, t1, t1 - t0, t);
    const auto fit = fit_history(t, y, count_options(FitBasis::kFourier, m));
    ASSERT_TRUE(fit.ok()) << fit.error().message;
    EXPECT_EQ(fit->rank, m);
    EXPECT_LT(fit->condition_number, 2.0) << "period = arc length is an orthogonal basis";
    const double err = (fit->coefficients - c).norm() / c.norm();
    EXPECT_LE(err, recovery_tolerance(fit->condition_number, m)) << "m=" << m;
    EXPECT_LE(fit->max_residual, recovery_tolerance(fit->condition_number, m) * c.lpNorm<1>());
  }
}

TEST(FitFourier, RecoversKnownCoefficientsWithTheDefaultPeriodWhileWellConditioned) {
  // Period 2 × arc: the frame becomes redundant as the count grows, so recovery is only defined
  // (and only asserted) while κ is moderate; the test also shows κ growing with the count.
  std::mt19937_64 rng(7);
  double previous_kappa = 0.0;
  for (int m : {1, 3, 5, 7, 9, 11, 15}) {
    const double t0 = 0.0;
    const double t1 = 800.0;
    const Eigen::VectorXd t = uniform_times(t0, t1, 20 * m + 1);
    const Eigen::VectorXd c = random_coefficients(m, rng);
    const Eigen::VectorXd y =
        sample_basis(FitBasis::kFourier, c, t0, t1, kDefaultFourierPeriodFactor * (t1 - t0), t);
    FitOptions o = count_options(FitBasis::kFourier, m, kDefaultFourierPeriodFactor);
    o.solver = LeastSquaresSolver::kBdcSvd;
    const auto fit = fit_history(t, y, o);
    ASSERT_TRUE(fit.ok());
    EXPECT_EQ(fit->condition_source, ConditionSource::kSingularValues);
    EXPECT_GE(fit->condition_number, previous_kappa);
    previous_kappa = fit->condition_number;
    ASSERT_LT(fit->condition_number, 1e8) << "m=" << m;
    const double err = (fit->coefficients - c).norm() / c.norm();
    EXPECT_LE(err, recovery_tolerance(fit->condition_number, m)) << "m=" << m;
  }
}

TEST(FitChebyshev, RecoversKnownCoefficientsOfManySizesOnJitteredSamples) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  for (int m : {1, 2, 3, 8, 17, 33, 65}) {
    const int n = 8 * m + 8;
    const double t0 = -50.0;
    const double t1 = 3000.0;
    Eigen::VectorXd t = uniform_times(t0, t1, n);
    const double dt = (t1 - t0) / (n - 1);
    for (int j = 1; j + 1 < n; ++j) t(j) += jitter(rng) * dt;
    const Eigen::VectorXd c = random_coefficients(m, rng);
    const Eigen::VectorXd y = sample_basis(FitBasis::kChebyshev, c, t0, t1, 0.0, t);
    const auto fit = fit_history(t, y, count_options(FitBasis::kChebyshev, m));
    ASSERT_TRUE(fit.ok());
    EXPECT_EQ(fit->rank, m);
    const double err = (fit->coefficients - c).norm() / c.norm();
    EXPECT_LE(err, recovery_tolerance(fit->condition_number, m)) << "m=" << m;
  }
}

TEST(FitFourier, FewerCoefficientsThanTheTruthReportTheResidualTheyReallyHave) {
  // Orthogonal grid (N points per period, the period exactly one arc + one step): least squares
  // with H harmonics is then the truncation, so the RMS residual is Parseval's
  // sqrt(Σ_{n>H} (a_n² + b_n²)/2), and the max residual is what a direct evaluation gives.
  std::mt19937_64 rng(3);
  const int truth = 41;
  const int n = 400;
  const double t0 = 10.0;
  const double period = 4000.0;
  const double t1 = t0 + period * (n - 1) / n;
  const Eigen::VectorXd t = uniform_times(t0, t1, n);
  const Eigen::VectorXd c = random_coefficients(truth, rng);
  const Eigen::VectorXd y = sample_basis(FitBasis::kFourier, c, t0, t1, period, t);
  const int h_truth = (truth - 1) / 2;
  for (int m : {1, 5, 21, 39}) {
    const auto fit = fit_history(t, y, count_options(FitBasis::kFourier, m, period / (t1 - t0)));
    ASSERT_TRUE(fit.ok());
    double max_direct = 0.0;
    double sq = 0.0;
    for (int j = 0; j < n; ++j) {
      const double r = fit->value(t(j)) - y(j);
      max_direct = std::max(max_direct, std::abs(r));
      sq += r * r;
    }
    const double tol = recovery_tolerance(fit->condition_number, truth) * c.lpNorm<1>();
    EXPECT_NEAR(fit->max_residual, max_direct, tol) << "m=" << m;
    EXPECT_NEAR(fit->rms_residual, std::sqrt(sq / n), tol);
    double dropped = 0.0;
    for (int k = (m - 1) / 2 + 1; k <= h_truth; ++k)
      dropped += c(k) * c(k) + c(h_truth + k) * c(h_truth + k);
    EXPECT_NEAR(fit->rms_residual, std::sqrt(dropped / 2.0), tol) << "m=" << m;
    EXPECT_GT(fit->max_residual, fit->rms_residual);
  }
}

// A smooth, non-periodic history with a known derivative (the shape of e(t) in a first burn).
double smooth_history(double t) {
  return 1e-3 * t + 0.05 * std::sin(2.5e-3 * t) * std::exp(1e-4 * t);
}
double smooth_history_rate(double t) {
  return 1e-3 +
         0.05 * std::exp(1e-4 * t) * (2.5e-3 * std::cos(2.5e-3 * t) + 1e-4 * std::sin(2.5e-3 * t));
}

TEST(FitDerivative, BasisRateMatchesCentralDifferencesOfTheBasis) {
  std::mt19937_64 rng(11);
  const double t0 = 100.0;
  const double t1 = 2100.0;
  const double h = 1e-2;
  for (FitBasis basis : {FitBasis::kFourier, FitBasis::kChebyshev, FitBasis::kLine}) {
    const int m = basis == FitBasis::kLine ? 2 : 31;
    const Eigen::VectorXd c = random_coefficients(m, rng);
    const double period = 2.0 * (t1 - t0);
    for (double t : {t0, 0.3 * t0 + 0.7 * t1, t1}) {
      const double y_plus = evaluate_basis(basis, c, t0, t1, period, t + h);
      const double y_minus = evaluate_basis(basis, c, t0, t1, period, t - h);
      const double fd = (y_plus - y_minus) / (2.0 * h);
      const double rate = evaluate_basis_rate(basis, c, t0, t1, period, t);
      // Central difference error: h²/6·|y'''| + ε|y|/h (rounding of the two evaluations).
      // Each derivative multiplies a term by at most its frequency mπ/L (Fourier) or by m²·2/L
      // (Markov's inequality for Chebyshev), so |y'''| ≤ Σ|c|·scale³; the line has y''' = 0.
      const double scale =
          basis == FitBasis::kChebyshev ? m * m * 2.0 / (t1 - t0) : m * kPi / (t1 - t0);
      const double truncation =
          basis == FitBasis::kLine ? 0.0 : c.lpNorm<1>() * h * h / 6.0 * std::pow(scale, 3);
      const double rounding = 4.0 * kEps * std::max(std::abs(y_plus), std::abs(y_minus)) / h;
      const double tol = truncation + rounding + 4.0 * kEps * std::abs(fd);
      EXPECT_NEAR(rate, fd, tol) << to_string(basis) << " t=" << t;
    }
  }
}

TEST(FitDerivative, FittedRateMatchesTheAnalyticRateOfASmoothHistory) {
  const double t0 = 0.0;
  const double t1 = 6000.0;
  const Eigen::VectorXd t = uniform_times(t0, t1, 3001);
  Eigen::VectorXd y(t.size());
  for (Eigen::Index j = 0; j < t.size(); ++j) y(j) = smooth_history(t(j));
  struct Case {
    FitBasis basis;
    int count;
    double rate_tolerance;  // relative to max |y'| ≈ 1.1e-3 per s; from the fit residual scale
  };
  for (const Case& k : {Case{FitBasis::kFourier, 81, 1e-6}, Case{FitBasis::kChebyshev, 40, 1e-8}}) {
    FitOptions o = count_options(k.basis, k.count, kDefaultFourierPeriodFactor);
    const auto fit = fit_history(t, y, o);
    ASSERT_TRUE(fit.ok());
    double worst = 0.0;
    for (double s = t0; s <= t1; s += 7.0) {
      worst = std::max(worst, std::abs(fit->rate_per_s(s) - smooth_history_rate(s)));
    }
    EXPECT_LT(worst, k.rate_tolerance * 1.1e-3) << to_string(k.basis);
    EXPECT_LT(fit->max_residual, 1e-9) << to_string(k.basis);
  }
}

// A monotone history with a jump of 1 between its ends, like i(t) over the plane change.
double monotone_history(double t) { return 1.0 - t + 0.1 * t * t; }

TEST(FitFourierPeriod, PeriodEqualToArcLengthStallsOnMonotoneHistory) {
  const Eigen::VectorXd t = uniform_times(0.0, 1.0, 4001);
  Eigen::VectorXd y(t.size());
  for (Eigen::Index j = 0; j < t.size(); ++j) y(j) = monotone_history(t(j));
  const double jump = std::abs(y(y.size() - 1) - y(0));
  std::vector<double> arc_period;
  std::vector<double> double_period;
  for (int m : {21, 81, 317}) {
    const auto a = fit_history(t, y, count_options(FitBasis::kFourier, m, 1.0));
    const auto b = fit_history(t, y, count_options(FitBasis::kFourier, m, 2.0));
    ASSERT_TRUE(a.ok());
    ASSERT_TRUE(b.ok());
    arc_period.push_back(a->max_residual);
    double_period.push_back(b->max_residual);
  }
  // Gibbs: the periodic series overshoots near the ends by a fixed fraction of the jump.
  for (double r : arc_period) EXPECT_GT(r, 0.05 * jump);
  // Period 2 × arc: the residual falls with the count to near the rounding level.
  EXPECT_LT(double_period[0], 1e-3 * jump);
  EXPECT_LT(double_period[2], 1e-9 * jump);
  EXPECT_LT(double_period[2], double_period[0]);
}

TEST(FitTolerance, ReturnsTheSmallestCountMeetingTheTolerance) {
  const Eigen::VectorXd t = uniform_times(0.0, 3000.0, 1501);
  Eigen::VectorXd y(t.size());
  for (Eigen::Index j = 0; j < t.size(); ++j) y(j) = smooth_history(t(j));
  for (FitBasis basis : {FitBasis::kChebyshev, FitBasis::kFourier}) {
    for (double tol : {1e-4, 1e-7, 1e-10}) {
      FitOptions o;
      o.basis = basis;
      o.max_residual = tol;
      const auto fit = fit_history(t, y, o);
      ASSERT_TRUE(fit.ok()) << fit.error().message;
      EXPECT_LE(fit->max_residual, tol);
      // Linear scan: the first count meeting the tolerance.
      int first = 0;
      for (int m = 1; m <= fit->count(); m += (basis == FitBasis::kFourier ? 2 : 1)) {
        const auto f = fit_history(t, y, count_options(basis, m, o.fourier_period_factor));
        ASSERT_TRUE(f.ok());
        if (f->max_residual <= tol) {
          first = m;
          break;
        }
      }
      EXPECT_EQ(fit->count(), first) << to_string(basis) << " tol=" << tol;
      EXPECT_GT(fit->trials, 1);
    }
  }
}

TEST(FitTolerance, ReportsNotConvergedWhenTheCapIsReachedFirst) {
  const Eigen::VectorXd t = uniform_times(0.0, 1.0, 200);
  Eigen::VectorXd y(t.size());
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (Eigen::Index j = 0; j < t.size(); ++j) y(j) = noise(rng);
  FitOptions o;
  o.basis = FitBasis::kChebyshev;
  o.max_residual = 1e-6;
  o.max_coefficients = 50;
  const auto fit = fit_history(t, y, o);
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.error().code, ErrorCode::kNotConverged);
  EXPECT_NE(fit.error().message.find("max_residual"), std::string::npos);
}

TEST(FitLine, RecoversInterceptAtMidpointAndSlopePerSecond) {
  const Eigen::VectorXd t = uniform_times(100.0, 900.0, 17);
  const Eigen::VectorXd y = (3.0 - 0.25 * (t.array() - 500.0)).matrix();
  const auto fit = fit_history(t, y, count_options(FitBasis::kLine, 2));
  ASSERT_TRUE(fit.ok());
  EXPECT_NEAR(fit->coefficients(0), 3.0, 1e-13);
  EXPECT_NEAR(fit->coefficients(1), -0.25, 1e-15);
  EXPECT_NEAR(fit->rate_per_s(123.0), -0.25, 1e-15);
  EXPECT_NEAR(fit->value(100.0), 103.0, 1e-12);
  EXPECT_LT(fit->max_residual, 1e-12);
}

TEST(FitSolvers, QrAndSvdAgreeAndNameTheirConditionSource) {
  const Eigen::VectorXd t = uniform_times(0.0, 1000.0, 500);
  Eigen::VectorXd y(t.size());
  for (Eigen::Index j = 0; j < t.size(); ++j) y(j) = smooth_history(t(j));
  FitOptions o = count_options(FitBasis::kChebyshev, 12);
  const auto qr = fit_history(t, y, o);
  o.solver = LeastSquaresSolver::kBdcSvd;
  const auto svd = fit_history(t, y, o);
  ASSERT_TRUE(qr.ok() && svd.ok());
  EXPECT_EQ(qr->condition_source, ConditionSource::kQrDiagonal);
  EXPECT_EQ(svd->condition_source, ConditionSource::kSingularValues);
  EXPECT_LT((qr->coefficients - svd->coefficients).norm(),
            recovery_tolerance(svd->condition_number, 12) * svd->coefficients.norm() * 10);
  // The R-diagonal ratio is an estimate: within an order of magnitude of σmax/σmin here.
  EXPECT_GT(qr->condition_number, svd->condition_number / 10.0);
  EXPECT_LT(qr->condition_number, svd->condition_number * 10.0);
}

bool names_field(const Error& e, const std::string& field) {
  for (const auto& v : e.violations) {
    if (v.field == field) return true;
  }
  return false;
}

TEST(FitValidation, RejectsBadInputNamingTheField) {
  const Eigen::VectorXd t = uniform_times(0.0, 10.0, 11);
  const Eigen::VectorXd y = Eigen::VectorXd::Ones(11);
  struct Case {
    FitOptions options;
    Eigen::VectorXd t;
    Eigen::VectorXd y;
    const char* field;
  };
  FitOptions both = count_options(FitBasis::kFourier, 3);
  both.max_residual = 1e-3;
  FitOptions neither;
  FitOptions zero_tol;
  zero_tol.max_residual = 0.0;
  FitOptions nan_tol;
  nan_tol.max_residual = std::numeric_limits<double>::quiet_NaN();
  FitOptions bad_period = count_options(FitBasis::kFourier, 3, 0.5);
  Eigen::VectorXd not_increasing = t;
  not_increasing(5) = not_increasing(4);
  Eigen::VectorXd non_finite = y;
  non_finite(2) = std::numeric_limits<double>::infinity();
  const std::vector<Case> cases = {
      {count_options(FitBasis::kFourier, 13), t, y, "coefficients"},   // more than samples
      {count_options(FitBasis::kFourier, 4), t, y, "coefficients"},    // even Fourier count
      {count_options(FitBasis::kLine, 3), t, y, "coefficients"},       // a line has 2
      {count_options(FitBasis::kChebyshev, 0), t, y, "coefficients"},  // zero
      {count_options(FitBasis::kChebyshev, kMaxFitCoefficients + 1), t, y, "coefficients"},
      {both, t, y, "coefficients"},
      {neither, t, y, "coefficients"},
      {zero_tol, t, y, "max_residual"},
      {nan_tol, t, y, "max_residual"},
      {bad_period, t, y, "fourier_period_factor"},
      {count_options(FitBasis::kChebyshev, 2), not_increasing, y, "times_s"},
      {count_options(FitBasis::kChebyshev, 2), t, non_finite, "values"},
      {count_options(FitBasis::kChebyshev, 1), t.head(1), y.head(1), "samples"},
      {count_options(FitBasis::kChebyshev, 2), t, y.head(5), "values"},
  };
  for (const Case& c : cases) {
    const auto fit = fit_history(c.t, c.y, c.options);
    ASSERT_FALSE(fit.ok()) << c.field;
    EXPECT_EQ(fit.error().code, ErrorCode::kInvalidArgument);
    EXPECT_TRUE(names_field(fit.error(), c.field)) << fit.error().message;
  }
}

TEST(FitValidation, RejectsADesignMatrixBeyondTheResourceCap) {
  const int n = static_cast<int>(kMaxFitDesignEntries / 1001) + 1;
  const Eigen::VectorXd t = uniform_times(0.0, 1.0, n);
  const Eigen::VectorXd y = Eigen::VectorXd::Zero(n);
  const auto violations = validate_fit(t, y, count_options(FitBasis::kFourier, 1001));
  ASSERT_EQ(violations.size(), 1u);
  EXPECT_EQ(violations[0].field, "coefficients");
}

// ---- Stop signal and budget (FitControl) ------------------------------------------------------

// A "deadline" expressed in work: the stop signal turns on once `deadline_work` units of work
// have been reported, wherever in a solve that falls. What was reported after that is the work
// done after the deadline: the measure of how promptly a fit stops, independent of wall time.
struct WorkDeadline {
  std::int64_t deadline_work = 0;
  std::int64_t work = 0;
  std::int64_t solves = 0;
  std::int64_t largest_solve = 0;
  std::int64_t solves_after_deadline = 0;
  std::int64_t work_after_deadline = 0;

  FitControl control() {
    FitControl c;
    c.cancelled = [this] { return work >= deadline_work; };
    c.on_work = [this](const WorkReport& r) {
      // The part of this solve beyond the deadline counts as done after it.
      const std::int64_t before = std::max<std::int64_t>(deadline_work - work, 0);
      work_after_deadline += std::max<std::int64_t>(r.solve_work - before, 0);
      if (work >= deadline_work) solves_after_deadline += r.solves;
      work += r.solve_work;
      solves += r.solves;
      largest_solve = std::max(largest_solve, r.solve_work);
    };
    return c;
  }
};

// A smooth history that needs a few hundred Chebyshev coefficients: a tolerance search of many
// trial solves.
struct ToleranceCase {
  Eigen::VectorXd t = uniform_times(0.0, 1000.0, 1000);
  Eigen::VectorXd y =
      t.unaryExpr([](double s) { return std::sin(s / 10.0) * std::exp(-s / 900.0); });
  FitOptions options = [] {
    FitOptions o;
    o.basis = FitBasis::kChebyshev;
    o.max_residual = 1e-10;
    return o;
  }();
};

TEST(FitControl, ToleranceSearchStopsAtTheFirstPollAfterADeadlineInWork) {
  ToleranceCase c;
  WorkDeadline unbounded;
  unbounded.deadline_work = std::numeric_limits<std::int64_t>::max();
  const auto full = fit_history(c.t, c.y, c.options, unbounded.control());
  ASSERT_TRUE(full.ok()) << full.error().message;
  ASSERT_GE(full->trials, 8);  // many solves: room for a deadline in the middle

  WorkDeadline d;
  d.deadline_work = unbounded.work / 3;  // inside some solve of the search
  const auto stopped = fit_history(c.t, c.y, c.options, d.control());
  ASSERT_FALSE(stopped.ok());
  EXPECT_EQ(stopped.error().code, ErrorCode::kCancelled);
  // Only the solve the deadline fell in ran on after it: no new solve started.
  EXPECT_EQ(d.solves_after_deadline, 0);
  EXPECT_LE(d.work_after_deadline, d.largest_solve);
  // Its solves are at most 1000 samples × a few hundred coefficients²: under 100 ms of work at
  // the measured rate.
  EXPECT_LE(d.work_after_deadline, kFitWorkPer100Ms);
  EXPECT_LT(d.work, unbounded.work);
}

TEST(FitControl, SolveOverThePerSolveBudgetIsRefusedBeforeItStartsWithTheFigures) {
  const Eigen::VectorXd t = uniform_times(0.0, 100.0, 5000);
  const Eigen::VectorXd y = t.array().sin();
  FitControl control;
  control.budget.max_solve_work = 1'000'000;
  std::int64_t solves = 0;
  control.on_work = [&](const WorkReport& r) { solves += r.solves; };
  const auto fit = fit_history(t, y, count_options(FitBasis::kChebyshev, 101), control);
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.error().code, ErrorCode::kBudgetExceeded);
  EXPECT_EQ(solves, 0);
  const std::string& m = fit.error().message;
  EXPECT_NE(m.find("5000 samples x 101 coefficients"), std::string::npos) << m;
  EXPECT_NE(m.find("5.1005e+07"), std::string::npos) << m;  // 5000 × 101², %g
  EXPECT_NE(m.find("per-solve budget of 1e+06"), std::string::npos) << m;
  EXPECT_EQ(m.find("000000"), std::string::npos) << m;  // no std::to_string of doubles
}

TEST(FitControl, MemoryOfOneSolveOverItsBudgetIsRefusedNamingTheBytes) {
  const Eigen::VectorXd t = uniform_times(0.0, 100.0, 1000);
  const Eigen::VectorXd y = t.array().cos();
  FitControl control;
  control.budget.max_solve_bytes = 1 << 20;
  const auto fit = fit_history(t, y, count_options(FitBasis::kChebyshev, 100), control);
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.error().code, ErrorCode::kBudgetExceeded);
  // 1000 × 100 × 8 bytes × 2 copies (QR).
  EXPECT_EQ(fit_solve_bytes(1000, 100, LeastSquaresSolver::kColPivHouseholderQr), 1'600'000);
  EXPECT_NE(fit.error().message.find("1.6e+06 bytes"), std::string::npos) << fit.error().message;
}

TEST(FitControl, ToleranceSearchNeverSpendsBeyondTheRequestBudget) {
  ToleranceCase c;
  FitControl control;
  control.budget.max_request_work = 20'000'000;
  std::int64_t work = 0;
  control.on_work = [&](const WorkReport& r) { work += r.solve_work; };
  const auto fit = fit_history(c.t, c.y, c.options, control);
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.error().code, ErrorCode::kBudgetExceeded);
  EXPECT_LE(work, *control.budget.max_request_work);
  EXPECT_NE(fit.error().message.find("per-request budget of 2e+07"), std::string::npos)
      << fit.error().message;
}

TEST(FitErrors, ToleranceNotReachedPrintsNumbersInGStyle) {
  const Eigen::VectorXd t = uniform_times(0.0, 1.0, 50);
  const Eigen::VectorXd y = t.unaryExpr([](double s) { return s < 0.5 ? 0.0 : 1.0; });
  FitOptions o;
  o.basis = FitBasis::kChebyshev;
  o.max_residual = 1e-9;
  o.max_coefficients = 5;
  const auto fit = fit_history(t, y, o);
  ASSERT_FALSE(fit.ok());
  EXPECT_NE(fit.error().message.find("max_residual: 1e-09 not reached"), std::string::npos)
      << fit.error().message;
  EXPECT_EQ(fit.error().message.find("0.000000"), std::string::npos);
}

}  // namespace
}  // namespace apsis
