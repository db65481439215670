#pragma once

// `apsis fit`: the FitControlHistory request built from the command line, and its renderings
// (table, csv, and the SVG plot of the paper's Figures 3-10).

#include <optional>
#include <string>
#include <string_view>

#include "apsis/client/request.hpp"
#include "apsis/v1/transfer_planner.pb.h"

namespace apsis::client {

struct FitInputs {
  TransferInputs transfer;
  double thrust_to_mass_n_per_kg = 0.0;
  apsis::v1::FitPhase phase = apsis::v1::FIT_PHASE_ALL;
  apsis::v1::FitBasis basis = apsis::v1::FIT_BASIS_FOURIER;
  std::optional<int> coefficients;
  std::optional<double> max_residual;
  bool paper_coefficients = false;  // 317, 81, 563 per phase (Fourier)
  bool clamp_coefficients_to_samples = false;
  bool replay = false;
  bool include_samples = false;
  // --thrust-error-percent, --isp-error-percent, --position-error-km, --velocity-error-mps (only
  // with --replay or --smallest-uplink: every flight flies them); --export FILE asks for the
  // guidance set.
  double thrust_error_percent = 0.0;
  double isp_error_percent = 0.0;
  double position_error_km = 0.0;
  double velocity_error_mps = 0.0;
  bool include_guidance_set = false;
  // --smallest-uplink: per arc the fewest coefficients whose guided flight lands.
  bool find_smallest_uplink = false;
};

// The ranges the server accepts (core's kMaxThrustErrorPercent ... in guidance.hpp), checked
// here so that the error names the flag.
inline constexpr double kMaxThrustErrorPercent = 20.0;
inline constexpr double kMaxIspErrorPercent = 20.0;
inline constexpr double kMaxPositionErrorKm = 100.0;
inline constexpr double kMaxVelocityErrorMps = 100.0;
// Throws UsageError naming the flag: a perturbation out of range, or one with neither --replay
// nor --smallest-uplink.
void check_perturbation_flags(const FitInputs& inputs);

// "first-burn", "plane-change", "recircularization", "all"; throws UsageError otherwise.
apsis::v1::FitPhase parse_fit_phase(std::string_view name);
// "fourier", "polynomial", "line"; throws UsageError otherwise.
apsis::v1::FitBasis parse_fit_basis(std::string_view name);

apsis::v1::FitControlHistoryRequest make_fit_request(const FitInputs& inputs);

// One row per fitted arc, then the replays' deviations (open loop and tracked) and the smallest
// uplink (one row per arc) when present.
std::string fit_table(const apsis::v1::FitControlHistoryResponse& response);
// A header and one row per fitted arc (coefficients are in the json output).
std::string fit_csv(const apsis::v1::FitControlHistoryResponse& response);

// An SVG document: per arc with samples, a pair of panels, the history with the fit over it
// (left, class "panel history") and |history - fit| against time on a log axis (right, class
// "panel residual"), grouped in <g class="panel-pair" data-arc-index="N">.
std::string fit_svg(const apsis::v1::FitControlHistoryResponse& response);

}  // namespace apsis::client
