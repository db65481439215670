#pragma once

// Least-squares fits of a sampled history y(t) on one arc [t0, t1]: the truncated Fourier series
// of the paper's eq. 11 / eq. 16, Chebyshev polynomials and a straight line (the "simpler shape
// functions" of the paper's closing section). Plain C++20 + Eigen, no I/O.
//
// Fourier period (eq. 11 as printed mixes "nt" with nπt/P and integrates over [−P, P], ERRATA 14).
// We read it as: the arc is mapped onto [0, P] with P = t1 − t0 and the series has period 2P,
//   y(t) = a0/2 + Σ_{n=1..H} a_n cos(nπτ/P) + b_n sin(nπτ/P),   τ = t − t0,
// i.e. the series period is fourier_period_factor × (t1 − t0) with the default factor 2. Why not
// P = arc length (factor 1): a series of period t1 − t0 is periodic on the arc, so it must jump
// from y(t1) back to y(t0); for a monotone history (e rising through the first burn, i falling
// through the plane change) that jump produces a Gibbs overshoot whose max residual does not go
// to zero with more harmonics (fit_test: PeriodEqualToArcLengthStallsOnMonotoneHistory). With
// factor 2 the series is free at both ends (no continuity is imposed between t1 and t0 + 2P), and
// the residual of a smooth history falls geometrically with the count. The price: on half a
// period, the cosines and the sines are each complete, so the 1 + 2H functions are nearly
// dependent and the condition number grows geometrically; least squares with column-pivoted QR
// (or SVD) then returns a basic solution of numerical rank < count (reported as `rank`). The
// fitted curve is stable, the individual coefficients are not unique. Factor 1 is well
// conditioned (κ ≈ √2 on uniform samples) and is the one to use for a genuinely periodic history.
//
// Coefficient layout (what `coefficients` holds):
//   Fourier:    [a0, a1, …, aH, b1, …, bH], count = 1 + 2H (the paper: 317 = 159 a + 158 b).
//   Chebyshev:  [c0, …, c_{m−1}], y = Σ c_j T_j(x), x = (2t − t0 − t1)/(t1 − t0) ∈ [−1, 1].
//   Line:       [y at the arc midpoint, slope per second], count = 2.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "apsis/error.hpp"
#include "apsis/transfer.hpp"

namespace apsis {

enum class FitBasis { kFourier, kChebyshev, kLine };
const char* to_string(FitBasis basis);

enum class LeastSquaresSolver {
  kColPivHouseholderQr,  // Eigen::ColPivHouseholderQR (default; 3× faster than BDCSVD at 2241 ×
                         // 317)
  kBdcSvd,               // Eigen::BDCSVD, thin U and V
};

// Where `condition_number` comes from.
enum class ConditionSource {
  kSingularValues,  // σ_max / σ_min of the design matrix (exact 2-norm condition number)
  kQrDiagonal,      // |R_00| / |R_{m−1,m−1}| of the column-pivoted R (an estimate of κ₂)
};

// Resource caps (the design matrix is samples × coefficients doubles).
inline constexpr int kMaxFitCoefficients = 4097;
inline constexpr std::int64_t kMaxFitSamples = 200000;
inline constexpr std::int64_t kMaxFitDesignEntries = std::int64_t{1} << 25;  // 256 MiB
inline constexpr int kMinFitSamples = 2;
inline constexpr double kDefaultFourierPeriodFactor = 2.0;
inline constexpr double kMaxFourierPeriodFactor = 64.0;
// The tolerance search stops after this many trial fits (doubling + bisection needs ~2·log2 m).
inline constexpr int kMaxToleranceTrials = 64;

// ---- Work: stop signal, budget, accounting ----------------------------------------------------
//
// One least-squares solve (QR or SVD of a design matrix) cannot be interrupted, so the fits are
// stopped between solves and their size is bounded before each solve starts. Work is counted in
// units of samples × coefficients² per solve (Householder QR costs about 2 flops per unit).
// Measured on the development machine (2 shared cores, loaded): ColPivHouseholderQR runs at
// 0.8e9 to 1.6e9 units/s (2241 × 317: 0.20 s; 896 × 563: 0.17 s; 31398 × 317: 3.9 s); the
// service budget below is set from kMeasuredFitWorkUnitsPerS. Core applies no budget unless
// given one; the server applies service_fit_budget().
inline constexpr double kMeasuredFitWorkUnitsPerS = 1.1e9;
// Largest single solve: its uninterruptible time is the worst delay between a stop signal and
// the fit noticing it. 3e8 units (~0.27 s at the measured rate) admits the paper's counts at
// 1 N/kg sampled every second (first burn 2241 × 317² = 2.25e8, recircularization 896 × 563² =
// 2.84e8); a solve of at most 1.1e8 units stops within 100 ms.
inline constexpr std::int64_t kDefaultMaxFitSolveWork = 300'000'000;
// Every solve of one request (every arc, every trial count in tolerance mode): ~5 s of work.
inline constexpr std::int64_t kDefaultMaxFitRequestWork =
    static_cast<std::int64_t>(5.0 * kMeasuredFitWorkUnitsPerS);
// Work of 100 ms at the measured rate (what "stops within 100 ms" means in work).
inline constexpr std::int64_t kFitWorkPer100Ms =
    static_cast<std::int64_t>(0.1 * kMeasuredFitWorkUnitsPerS);
// Memory of one solve: the design matrix and the solver's factorized copy of it (QR: 2 copies;
// BDCSVD: 3, with its thin U), 8 bytes per entry.
inline constexpr std::int64_t kDefaultMaxFitSolveBytes = std::int64_t{128} << 20;  // 128 MiB
inline constexpr int kQrDesignCopies = 2;
inline constexpr int kSvdDesignCopies = 3;

// Empty: no limit.
struct FitBudget {
  std::optional<std::int64_t> max_solve_work;
  std::optional<std::int64_t> max_request_work;
  std::optional<std::int64_t> max_solve_bytes;
};
inline FitBudget service_fit_budget() {
  return FitBudget{kDefaultMaxFitSolveWork, kDefaultMaxFitRequestWork, kDefaultMaxFitSolveBytes};
}

// Work reported as it is done: one finished least-squares solve, or integrator steps of a replay.
struct WorkReport {
  std::int64_t solves = 0;
  std::int64_t solve_work = 0;  // samples × coefficients² of those solves
  std::int64_t replay_steps = 0;
};
using WorkObserver = std::function<void(const WorkReport&)>;

// How a fit (or a replay) is run: the stop signal polled between solves and in every long loop
// (returning true stops the work with ErrorCode::kCancelled), the budget enforced before each
// solve (ErrorCode::kBudgetExceeded, naming the budget and the figures), and an optional observer
// of the work done.
struct FitControl {
  CancelCheck cancelled;
  FitBudget budget;
  WorkObserver on_work;
};

// One request made of several calls that take a FitControl (fits, refits, flights): each call
// gets `control` with the per-request budget less the solve work the calls before it reported,
// and everything reported is passed on to control.on_work. Not copyable: the controls it hands
// out report to it.
class RequestLedger {
 public:
  explicit RequestLedger(FitControl control);
  RequestLedger(const RequestLedger&) = delete;
  RequestLedger& operator=(const RequestLedger&) = delete;
  // The control for the next call.
  [[nodiscard]] FitControl remaining();
  [[nodiscard]] std::int64_t solve_work_spent() const { return spent_; }

 private:
  FitControl control_;
  std::int64_t spent_ = 0;
};

// The work and memory of one solve of `samples` × `coefficients`.
std::int64_t fit_solve_work(std::int64_t samples, int coefficients);
std::int64_t fit_solve_bytes(std::int64_t samples, int coefficients, LeastSquaresSolver solver);

struct FitOptions {
  FitBasis basis = FitBasis::kFourier;
  // Exactly one of the two: a coefficient count, or a tolerance on the max |residual| (in the
  // units of the values), in which case the smallest count meeting it is searched for.
  std::optional<int> coefficients;
  std::optional<double> max_residual;
  // Fourier only: series period = fourier_period_factor × (t1 − t0), see the header comment.
  double fourier_period_factor = kDefaultFourierPeriodFactor;
  LeastSquaresSolver solver = LeastSquaresSolver::kColPivHouseholderQr;
  // Tolerance mode: largest count tried (further limited by the samples and the caps above).
  int max_coefficients = kMaxFitCoefficients;
};

struct FitResult {
  FitBasis basis = FitBasis::kFourier;
  Eigen::VectorXd coefficients;  // layout in the header comment
  double t0_s = 0.0;
  double t1_s = 0.0;
  double period_s = 0.0;  // Fourier series period; 0 for the polynomial bases
  double max_residual = 0.0;
  double rms_residual = 0.0;
  int rank = 0;  // numerical rank of the design matrix (== count when full rank)
  double condition_number = 0.0;
  ConditionSource condition_source = ConditionSource::kQrDiagonal;
  int samples = 0;
  int trials = 1;  // fits computed (> 1 in tolerance mode)

  [[nodiscard]] int count() const { return static_cast<int>(coefficients.size()); }
  // The fitted curve and its time derivative (per second). Meaningful on [t0_s, t1_s]; outside
  // it the basis is evaluated as is (periodic continuation / polynomial extrapolation).
  [[nodiscard]] double value(double t_s) const;
  [[nodiscard]] double rate_per_s(double t_s) const;
};

// Checks times/values/options; returns every violation (field names: "times_s", "values",
// "samples", "coefficients", "max_residual", "fourier_period_factor", "max_coefficients").
std::vector<FieldViolation> validate_fit(const Eigen::Ref<const Eigen::VectorXd>& times_s,
                                         const Eigen::Ref<const Eigen::VectorXd>& values,
                                         const FitOptions& options);

// Fits values(times_s) on [times_s.front(), times_s.back()]. Count mode: kInvalidArgument on bad
// input. Tolerance mode: the smallest count whose max residual ≤ the tolerance, found by doubling
// then bisection (assumes the max residual does not grow with the count); kNotConverged, with the
// best max residual reached in the message, when the largest allowed count does not meet it.
// `control`: the stop signal is polled before every solve (and while the design matrix is built);
// the budget is checked before every solve.
Expected<FitResult> fit_history(const Eigen::Ref<const Eigen::VectorXd>& times_s,
                                const Eigen::Ref<const Eigen::VectorXd>& values,
                                const FitOptions& options, const FitControl& control = {});

// Evaluates a basis directly from coefficients (layout above), e.g. to build test histories.
double evaluate_basis(FitBasis basis, const Eigen::Ref<const Eigen::VectorXd>& coefficients,
                      double t0_s, double t1_s, double period_s, double t_s);
double evaluate_basis_rate(FitBasis basis, const Eigen::Ref<const Eigen::VectorXd>& coefficients,
                           double t0_s, double t1_s, double period_s, double t_s);

// Count ↔ "size": Fourier counts are odd (1 + 2·harmonics), the line has exactly 2.
bool is_valid_count(FitBasis basis, int count);

}  // namespace apsis
