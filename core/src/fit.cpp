#include "apsis/fit.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>

#include "apsis/constants.hpp"

namespace apsis {

const char* to_string(FitBasis basis) {
  switch (basis) {
    case FitBasis::kFourier:
      return "fourier";
    case FitBasis::kChebyshev:
      return "chebyshev";
    case FitBasis::kLine:
      return "line";
  }
  return "unknown";
}

bool is_valid_count(FitBasis basis, int count) {
  switch (basis) {
    case FitBasis::kFourier:
      return count >= 1 && count % 2 == 1;
    case FitBasis::kChebyshev:
      return count >= 1;
    case FitBasis::kLine:
      return count == 2;
  }
  return false;
}

std::int64_t fit_solve_work(std::int64_t samples, int coefficients) {
  return samples * std::int64_t{coefficients} * std::int64_t{coefficients};
}

std::int64_t fit_solve_bytes(std::int64_t samples, int coefficients, LeastSquaresSolver solver) {
  const int copies = solver == LeastSquaresSolver::kBdcSvd ? kSvdDesignCopies : kQrDesignCopies;
  return samples * std::int64_t{coefficients} * std::int64_t{sizeof(double)} * copies;
}

namespace {

// Rows of the design matrix built between two polls of the stop signal.
constexpr Eigen::Index kCancelPollRows = 4096;

std::string g(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", x);
  return buffer;
}

Error cancelled_error() { return Error{ErrorCode::kCancelled, "fit stopped", {}}; }

// The stop signal, the budget and the work observer of one fit_history call.
class Ledger {
 public:
  explicit Ledger(const FitControl& control) : control_(control) {}

  [[nodiscard]] bool stop_requested() const { return control_.cancelled && control_.cancelled(); }

  // Whether a solve of samples × count may start now: the stop signal, then the budgets.
  [[nodiscard]] std::optional<Error> admit(std::int64_t samples, int count,
                                           LeastSquaresSolver solver) const {
    if (stop_requested()) return cancelled_error();
    const FitBudget& b = control_.budget;
    const std::string solve =
        "one solve of " + std::to_string(samples) + " samples x " + std::to_string(count) +
        " coefficients";
    const std::string advice = "; use a larger history_step_s or fewer coefficients";
    if (const std::int64_t bytes = fit_solve_bytes(samples, count, solver);
        b.max_solve_bytes && bytes > *b.max_solve_bytes) {
      return Error{ErrorCode::kBudgetExceeded,
                   "fit memory budget: " + solve + " holds " + g(static_cast<double>(bytes)) +
                       " bytes (design matrix and solver copy), above the per-solve budget of " +
                       g(static_cast<double>(*b.max_solve_bytes)) + " bytes" + advice,
                   {}};
    }
    const std::int64_t work = fit_solve_work(samples, count);
    if (b.max_solve_work && work > *b.max_solve_work) {
      return Error{ErrorCode::kBudgetExceeded,
                   "fit work budget: " + solve + " is " + g(static_cast<double>(work)) +
                       " work units (samples x coefficients^2), above the per-solve budget of " +
                       g(static_cast<double>(*b.max_solve_work)) + advice,
                   {}};
    }
    if (b.max_request_work && spent_ + work > *b.max_request_work) {
      return Error{ErrorCode::kBudgetExceeded,
                   "fit work budget: " + solve + " (" + g(static_cast<double>(work)) +
                       " work units) after " + g(static_cast<double>(spent_)) +
                       " already spent exceeds the per-request budget of " +
                       g(static_cast<double>(*b.max_request_work)) +
                       " work units (samples x coefficients^2 summed over solves)" + advice,
                   {}};
    }
    return std::nullopt;
  }

  void done(std::int64_t samples, int count) {
    const std::int64_t work = fit_solve_work(samples, count);
    spent_ += work;
    if (control_.on_work) control_.on_work(WorkReport{1, work, 0});
  }

 private:
  const FitControl& control_;
  std::int64_t spent_ = 0;
};

}  // namespace

RequestLedger::RequestLedger(FitControl control) : control_(std::move(control)) {}

FitControl RequestLedger::remaining() {
  FitControl c = control_;
  if (control_.budget.max_request_work) {
    c.budget.max_request_work = *control_.budget.max_request_work - spent_;
  }
  c.on_work = [this](const WorkReport& report) {
    spent_ += report.solve_work;
    if (control_.on_work) control_.on_work(report);
  };
  return c;
}

namespace {

// Phase θ = 2π(t − t0)/period of the Fourier basis.
double fourier_phase(double t0_s, double period_s, double t_s) {
  return 2.0 * kPi * (t_s - t0_s) / period_s;
}

// Chebyshev abscissa x ∈ [−1, 1] on the arc.
double cheb_x(double t0_s, double t1_s, double t_s) {
  return (2.0 * t_s - t0_s - t1_s) / (t1_s - t0_s);
}

// Calls visit(n, cos nθ, sin nθ) for n = 1..H by the rotation recurrence (error ~ n·ε),
// restarting from the library functions every 32 harmonics to bound the drift.
template <typename Visit>
void for_each_harmonic(double theta, int harmonics, Visit&& visit) {
  const double c1 = std::cos(theta);
  const double s1 = std::sin(theta);
  double c = 1.0;
  double s = 0.0;
  for (int n = 1; n <= harmonics; ++n) {
    if (n % 32 == 0) {
      c = std::cos(n * theta);
      s = std::sin(n * theta);
    } else {
      const double cn = c * c1 - s * s1;
      s = s * c1 + c * s1;
      c = cn;
    }
    visit(n, c, s);
  }
}

// Fills row = [1/2, cos θ … cos Hθ, sin θ … sin Hθ].
template <typename Row>
void fourier_row(double theta, int harmonics, Row&& row) {
  row(0) = 0.5;
  for_each_harmonic(theta, harmonics, [&](int n, double c, double s) {
    row(n) = c;
    row(harmonics + n) = s;
  });
}

// Σ over the series [a0, a1..aH, b1..bH] at phase θ without allocating: the value
// a0/2 + Σ a_n cos nθ + b_n sin nθ, or (derivative) Σ n(−a_n sin nθ + b_n cos nθ) per unit θ.
double fourier_sum(const Eigen::Ref<const Eigen::VectorXd>& coefficients, double theta,
                   bool derivative) {
  const int harmonics = static_cast<int>(coefficients.size() - 1) / 2;
  double sum = derivative ? 0.0 : 0.5 * coefficients(0);
  for_each_harmonic(theta, harmonics, [&](int n, double c, double s) {
    const double an = coefficients(n);
    const double bn = coefficients(harmonics + n);
    sum += derivative ? n * (bn * c - an * s) : an * c + bn * s;
  });
  return sum;
}

template <typename Row>
void chebyshev_row(double x, int count, Row&& row) {
  row(0) = 1.0;
  if (count > 1) row(1) = x;
  for (int j = 2; j < count; ++j) row(j) = 2.0 * x * row(j - 1) - row(j - 2);
}

std::optional<Eigen::MatrixXd> design_matrix(FitBasis basis, int count, double t0_s, double t1_s,
                                             double period_s,
                                             const Eigen::Ref<const Eigen::VectorXd>& t,
                                             const Ledger& ledger) {
  const Eigen::Index n = t.size();
  Eigen::MatrixXd a(n, count);
  for (Eigen::Index r = 0; r < n; ++r) {
    if (r % kCancelPollRows == kCancelPollRows - 1 && ledger.stop_requested()) return std::nullopt;
    switch (basis) {
      case FitBasis::kFourier:
        fourier_row(fourier_phase(t0_s, period_s, t(r)), (count - 1) / 2, a.row(r));
        break;
      case FitBasis::kChebyshev:
        chebyshev_row(cheb_x(t0_s, t1_s, t(r)), count, a.row(r));
        break;
      case FitBasis::kLine:
        a(r, 0) = 1.0;
        a(r, 1) = cheb_x(t0_s, t1_s, t(r));
        break;
    }
  }
  return a;
}

bool all_finite(const Eigen::Ref<const Eigen::VectorXd>& v) {
  return std::all_of(v.data(), v.data() + v.size(), [](double x) { return std::isfinite(x); });
}

// Largest count the samples and the caps allow for this basis.
int largest_count(FitBasis basis, std::int64_t samples, int requested_cap) {
  std::int64_t cap =
      std::min<std::int64_t>({samples, kMaxFitCoefficients, requested_cap,
                              kMaxFitDesignEntries / std::max<std::int64_t>(samples, 1)});
  if (basis == FitBasis::kLine) return cap >= 2 ? 2 : 0;
  if (basis == FitBasis::kFourier && cap % 2 == 0) --cap;
  return static_cast<int>(std::max<std::int64_t>(cap, 0));
}

// One least-squares fit at a given (valid) count, once the ledger admits it.
Expected<FitResult> fit_count(const Eigen::Ref<const Eigen::VectorXd>& t,
                              const Eigen::Ref<const Eigen::VectorXd>& y, const FitOptions& options,
                              int count, Ledger& ledger) {
  if (auto refused = ledger.admit(t.size(), count, options.solver)) return *std::move(refused);
  FitResult fit;
  fit.basis = options.basis;
  fit.t0_s = t(0);
  fit.t1_s = t(t.size() - 1);
  fit.period_s = options.basis == FitBasis::kFourier
                     ? options.fourier_period_factor * (fit.t1_s - fit.t0_s)
                     : 0.0;
  fit.samples = static_cast<int>(t.size());
  const std::optional<Eigen::MatrixXd> design =
      design_matrix(options.basis, count, fit.t0_s, fit.t1_s, fit.period_s, t, ledger);
  if (!design) return cancelled_error();
  const Eigen::MatrixXd& a = *design;

  if (options.solver == LeastSquaresSolver::kBdcSvd) {
    Eigen::BDCSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinU | Eigen::ComputeThinV);
    fit.coefficients = svd.solve(y);
    fit.rank = static_cast<int>(svd.rank());
    const auto& sv = svd.singularValues();
    const double smin = sv(sv.size() - 1);
    fit.condition_number = smin > 0.0 ? sv(0) / smin : std::numeric_limits<double>::infinity();
    fit.condition_source = ConditionSource::kSingularValues;
  } else {
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
    fit.coefficients = qr.solve(y);
    fit.rank = static_cast<int>(qr.rank());
    const auto r = qr.matrixR().diagonal().cwiseAbs();
    const double rmin = r(r.size() - 1);
    fit.condition_number = rmin > 0.0 ? r(0) / rmin : std::numeric_limits<double>::infinity();
    fit.condition_source = ConditionSource::kQrDiagonal;
  }
  if (options.basis == FitBasis::kLine) {
    // Report the slope per second instead of per unit of x.
    fit.coefficients(1) *= 2.0 / (fit.t1_s - fit.t0_s);
  }
  const Eigen::VectorXd residual =
      a * (options.basis == FitBasis::kLine
               ? Eigen::VectorXd(Eigen::Vector2d(fit.coefficients(0),
                                                 fit.coefficients(1) * 0.5 * (fit.t1_s - fit.t0_s)))
               : fit.coefficients) -
      y;
  fit.max_residual = residual.cwiseAbs().maxCoeff();
  fit.rms_residual = std::sqrt(residual.squaredNorm() / static_cast<double>(residual.size()));
  ledger.done(t.size(), count);
  return fit;
}

// Size index s ↔ count: Fourier 1 + 2s, Chebyshev s + 1, line 2.
int count_of_size(FitBasis basis, int s) {
  switch (basis) {
    case FitBasis::kFourier:
      return 1 + 2 * s;
    case FitBasis::kChebyshev:
      return s + 1;
    case FitBasis::kLine:
      return 2;
  }
  return 1;
}
int size_of_count(FitBasis basis, int count) {
  switch (basis) {
    case FitBasis::kFourier:
      return (count - 1) / 2;
    case FitBasis::kChebyshev:
      return count - 1;
    case FitBasis::kLine:
      return 0;
  }
  return 0;
}

Expected<FitResult> fit_tolerance(const Eigen::Ref<const Eigen::VectorXd>& t,
                                  const Eigen::Ref<const Eigen::VectorXd>& y,
                                  const FitOptions& options, Ledger& ledger) {
  const double tol = *options.max_residual;
  const int max_count = largest_count(options.basis, t.size(), options.max_coefficients);
  const int max_size = size_of_count(options.basis, max_count);
  int trials = 0;
  std::optional<FitResult> best;  // smallest max residual seen
  auto trial = [&](int s) -> Expected<FitResult> {
    ++trials;
    auto f = fit_count(t, y, options, count_of_size(options.basis, s), ledger);
    if (f.ok() && (!best || f->max_residual < best->max_residual)) best = *f;
    return f;
  };
  // Doubling: s = 0, 1, 2, 4, … until the tolerance is met or max_size has been tried.
  int lo = -1;  // largest size known to fail
  std::optional<FitResult> hit;
  int hi = 0;
  for (int s = 0;; s = (s == 0 ? 1 : 2 * s)) {
    s = std::min(s, max_size);
    auto tried = trial(s);
    if (!tried) return tried.error();
    FitResult& f = *tried;
    if (f.max_residual <= tol) {
      hit = std::move(f);
      hi = s;
      break;
    }
    lo = s;
    if (s == max_size || trials >= kMaxToleranceTrials) break;
  }
  if (!hit) {
    return Error{ErrorCode::kNotConverged,
                 "max_residual: " + g(tol) + " not reached with up to " +
                     std::to_string(count_of_size(options.basis, max_size)) +
                     " coefficients (limited by samples and caps); best max residual " +
                     g(best->max_residual) + " at " + std::to_string(best->count()) +
                     " coefficients",
                 {}};
  }
  // Bisection on (lo, hi]: lo fails, hi meets.
  while (hi - lo > 1 && trials < kMaxToleranceTrials) {
    const int mid = lo + (hi - lo) / 2;
    auto tried = trial(mid);
    if (!tried) return tried.error();
    FitResult& f = *tried;
    if (f.max_residual <= tol) {
      hit = std::move(f);
      hi = mid;
    } else {
      lo = mid;
    }
  }
  hit->trials = trials;
  return *std::move(hit);
}

}  // namespace

std::vector<FieldViolation> validate_fit(const Eigen::Ref<const Eigen::VectorXd>& times_s,
                                         const Eigen::Ref<const Eigen::VectorXd>& values,
                                         const FitOptions& options) {
  std::vector<FieldViolation> v;
  auto add = [&v](std::string field, std::string what) {
    v.push_back(FieldViolation{std::move(field), std::move(what)});
  };
  const std::int64_t n = times_s.size();
  if (values.size() != n) {
    add("values",
        "has " + std::to_string(values.size()) + " entries but times_s has " + std::to_string(n));
  }
  if (n < kMinFitSamples) {
    add("samples", "at least " + std::to_string(kMinFitSamples) + " samples are needed, got " +
                       std::to_string(n));
  }
  if (n > kMaxFitSamples) {
    add("samples", "at most " + std::to_string(kMaxFitSamples) + " samples are accepted, got " +
                       std::to_string(n));
  }
  if (!all_finite(times_s)) add("times_s", "must all be finite");
  if (!all_finite(values)) add("values", "must all be finite");
  for (Eigen::Index j = 1; j < times_s.size(); ++j) {
    if (!(times_s(j) > times_s(j - 1))) {
      add("times_s", "must be strictly increasing (index " + std::to_string(j) + ")");
      break;
    }
  }
  if (options.coefficients.has_value() == options.max_residual.has_value()) {
    add("coefficients", "give exactly one of coefficients or max_residual");
  }
  if (options.coefficients) {
    const int c = *options.coefficients;
    if (!is_valid_count(options.basis, c)) {
      add("coefficients",
          options.basis == FitBasis::kFourier
              ? "a Fourier count is odd, 1 + 2 × harmonics, got " + std::to_string(c)
          : options.basis == FitBasis::kLine
              ? "a line has exactly 2 coefficients, got " + std::to_string(c)
              : "must be at least 1, got " + std::to_string(c));
    } else if (c > kMaxFitCoefficients) {
      add("coefficients", "at most " + std::to_string(kMaxFitCoefficients) + " are accepted, got " +
                              std::to_string(c));
    } else if (c > n) {
      add("coefficients", std::to_string(c) + " coefficients need at least as many samples, got " +
                              std::to_string(n));
    } else if (std::int64_t{c} * n > kMaxFitDesignEntries) {
      add("coefficients", std::to_string(c) + " coefficients × " + std::to_string(n) +
                              " samples exceeds the design-matrix cap of " +
                              std::to_string(kMaxFitDesignEntries) + " entries");
    }
  }
  if (options.max_residual) {
    const double tol = *options.max_residual;
    if (!std::isfinite(tol) || tol <= 0.0) add("max_residual", "must be finite and > 0");
    if (options.max_coefficients < 1) add("max_coefficients", "must be at least 1");
  }
  if (options.basis == FitBasis::kFourier &&
      !(options.fourier_period_factor >= 1.0 &&
        options.fourier_period_factor <= kMaxFourierPeriodFactor)) {
    add("fourier_period_factor", "must be in [1, " + g(kMaxFourierPeriodFactor) + "]");
  }
  return v;
}

Expected<FitResult> fit_history(const Eigen::Ref<const Eigen::VectorXd>& times_s,
                                const Eigen::Ref<const Eigen::VectorXd>& values,
                                const FitOptions& options, const FitControl& control) {
  std::vector<FieldViolation> v = validate_fit(times_s, values, options);
  if (!v.empty()) {
    std::string message = v.front().field + ": " + v.front().description;
    return Error{ErrorCode::kInvalidArgument, std::move(message), std::move(v)};
  }
  Ledger ledger(control);
  if (options.max_residual) return fit_tolerance(times_s, values, options, ledger);
  return fit_count(times_s, values, options, *options.coefficients, ledger);
}

double evaluate_basis(FitBasis basis, const Eigen::Ref<const Eigen::VectorXd>& c, double t0_s,
                      double t1_s, double period_s, double t_s) {
  const int m = static_cast<int>(c.size());
  if (m == 0) return 0.0;
  switch (basis) {
    case FitBasis::kFourier:
      return fourier_sum(c, fourier_phase(t0_s, period_s, t_s), false);
    case FitBasis::kChebyshev: {
      // Clenshaw: b_k = c_k + 2x b_{k+1} − b_{k+2}; f = c_0 + x b_1 − b_2.
      const double x = cheb_x(t0_s, t1_s, t_s);
      double b1 = 0.0;
      double b2 = 0.0;
      for (int k = m - 1; k >= 1; --k) {
        const double b = c(k) + 2.0 * x * b1 - b2;
        b2 = b1;
        b1 = b;
      }
      return c(0) + x * b1 - b2;
    }
    case FitBasis::kLine:
      return c(0) + (m > 1 ? c(1) * (t_s - 0.5 * (t0_s + t1_s)) : 0.0);
  }
  return 0.0;
}

double evaluate_basis_rate(FitBasis basis, const Eigen::Ref<const Eigen::VectorXd>& c, double t0_s,
                           double t1_s, double period_s, double t_s) {
  const int m = static_cast<int>(c.size());
  if (m <= 1) return 0.0;
  switch (basis) {
    case FitBasis::kFourier:
      return 2.0 * kPi / period_s * fourier_sum(c, fourier_phase(t0_s, period_s, t_s), true);
    case FitBasis::kChebyshev: {
      // d/dx Σ c_j T_j = Σ j c_j U_{j−1}(x); Clenshaw for the U series (U_1 = 2x): f = b_0.
      const double x = cheb_x(t0_s, t1_s, t_s);
      double b1 = 0.0;
      double b2 = 0.0;
      for (int k = m - 1; k >= 1; --k) {
        const double b = k * c(k) + 2.0 * x * b1 - b2;
        b2 = b1;
        b1 = b;
      }
      return b1 * 2.0 / (t1_s - t0_s);
    }
    case FitBasis::kLine:
      return c(1);
  }
  return 0.0;
}

double FitResult::value(double t_s) const {
  return evaluate_basis(basis, coefficients, t0_s, t1_s, period_s, t_s);
}

double FitResult::rate_per_s(double t_s) const {
  return evaluate_basis_rate(basis, coefficients, t0_s, t1_s, period_s, t_s);
}

}  // namespace apsis
