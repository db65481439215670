// Flying the OCM again: an integration that knows only the OCM (read back by the test's own KVN
// reader) — its first trajectory state, GM from the PERT block and the maneuver blocks'
// acceleration rows, linear in time between rows as ACC_INTERP = ON says, zero outside the
// blocks — must reach the plan's final orbit within 0.05 % in a, 1e-3 in e and 0.01° in i
// (issue 11) at 1 and 0.1 N/kg, and a minimum-time plan at 0.01 N/kg.
//
// The history step. The rows sample a direction that turns at about the orbit rate ω (up to
// 1.1e-3 rad/s in LEO, faster at perigee of the transfer orbit); a chord between two samples Δt
// apart is short by (ωΔt)²/8 and off the arc by the same order, a systematic loss of thrust.
// Over a first burn worth Δv ≈ 2.5 km/s, δa/a ≈ 2·δv/v, so keeping δa/a under a tenth of the
// 5e-4 tolerance needs (ωΔt)²/8 ≲ 1e-5, ωΔt ≲ 9e-3, Δt ≲ 8 s in LEO: the test flies Δt = 10 s
// (measured: 7.8e-5 in a at 1 N/kg, 1.2e-3° in i at 0.1 N/kg, the largest fractions of their
// tolerances) and checks that halving the step cuts every error at least twofold (measured
// 3.9-4.1x, the second order of the interpolation: nothing else limits the reflight; at 1.25 s
// the errors are 1.8e-6 in a, 7e-7 in e, 1e-5° in i). Between 20 and 10 s the 1 N/kg a and e
// errors do not fall: the grid's phase against the short arcs' boundaries mixes signs there.
//
// MAN_REF_FRAME = RTN. The same plans exported with their accelerations along R, T, N of the
// current state (ManeuverFrame::kRtn) are flown with the rows turned into inertial axes by the
// reflight's own r and v at every evaluation (testing::inertial_of_rtn, ccsds_reader.hpp, not
// Apsis's frames.hpp). A spiral's thrust turns slowly in these axes, so the chord loss nearly
// vanishes, and a phase drift of the reflight does not turn its thrust. That is what makes a
// many-revolution OCM flyable: the minimum-time plan at 1e-3 N/kg (≈ 600 revolutions, 97k rows
// at 60 s) misses by 74 % in a and 24° in i in EME2000 (the chord loss becomes an along-track
// drift growing quadratically in time, 16000 km by 1.7e6 s, and the open-loop inertial vector
// then points the wrong way) and lands within the tolerances in RTN, converging at second order
// (60 s and 30 s; the 200k-sample cap allows no shorter step).
#include <gtest/gtest.h>

#include <array>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "apsis/ccsds.hpp"
#include "apsis/constants.hpp"
#include "apsis/time_scales.hpp"
#include "apsis/transfer.hpp"
#include "ccsds_reader.hpp"

namespace apsis {
namespace {

using testing::entry;
using testing::to_number;

// Issue 11's tolerances on the final orbit.
constexpr double kSemiMajorAxisTolerance = 5e-4;  // relative
constexpr double kEccentricityTolerance = 1e-3;
constexpr double kInclinationToleranceDeg = 0.01;

struct AccelerationRow {
  double t_s;
  Vector3 acc_kmps2;  // along the block's axes
  bool interpolate;   // ACC_INTERP = ON: linear to the next row
};

struct Maneuver {
  testing::ManeuverAxes axes = testing::ManeuverAxes::kEme2000;
  std::vector<AccelerationRow> rows;
};

struct Reflight {
  double a_km = 0.0;
  double e = 0.0;
  double i_deg = 0.0;
};

// Everything below reads only the OCM text.
Reflight fly_ocm(const std::string& text) {
  namespace odeint = boost::numeric::odeint;
  const testing::OcmMessage ocm = testing::read_ocm(text);
  double mu = 0.0;
  std::vector<Maneuver> maneuvers;
  std::vector<double> initial;
  double t_end = 0.0;
  for (const testing::KvnBlock& b : ocm.blocks) {
    if (b.name == "PERT") {
      if (entry(b, "GM").unit.value_or("") != "km**3/s**2") throw std::runtime_error("GM unit");
      mu = to_number(entry(b, "GM").value);
    } else if (b.name == "TRAJ") {
      if (entry(b, "TRAJ_TYPE").value != "CARTPV") throw std::runtime_error("TRAJ_TYPE");
      if (initial.empty()) {
        for (const std::string& f : b.rows.front()) initial.push_back(to_number(f));
      }
      t_end = std::max(t_end, to_number(b.rows.back().front()));
    } else if (b.name == "MAN") {
      const auto composition = testing::split_list(entry(b, "MAN_COMPOSITION").value);
      if (composition.at(0) != "TIME_RELATIVE") throw std::runtime_error("time column");
      std::size_t ax = 0;
      std::size_t interp = 0;
      for (std::size_t i = 0; i < composition.size(); ++i) {
        if (composition[i] == "ACC_X") ax = i;
        if (composition[i] == "ACC_INTERP") interp = i;
      }
      if (ax == 0 || composition.at(ax + 1) != "ACC_Y" || composition.at(ax + 2) != "ACC_Z") {
        throw std::runtime_error("ACC_X ACC_Y ACC_Z");
      }
      Maneuver maneuver;
      maneuver.axes = testing::maneuver_axes(b);
      for (const auto& row : b.rows) {
        maneuver.rows.push_back(
            {to_number(row[0]),
             Vector3(to_number(row[ax]), to_number(row[ax + 1]), to_number(row[ax + 2])),
             interp != 0 && row[interp] == "ON"});
      }
      maneuvers.push_back(maneuver);
    }
  }
  if (mu <= 0.0 || initial.size() != 7) throw std::runtime_error("no GM or initial state");

  using State = std::array<double, 6>;
  State x{initial[1], initial[2], initial[3], initial[4], initial[5], initial[6]};
  double t = initial[0];
  // `thrust(time)` gives the acceleration along `axes`; RTN components are turned into inertial
  // axes with the flown state itself, at every evaluation.
  const auto fly = [&](double t1, testing::ManeuverAxes axes,
                       const std::function<Vector3(double)>& thrust) {
    if (t1 <= t) return;
    auto rhs = [&](const State& y, State& dy, double time) {
      const Vector3 r(y[0], y[1], y[2]);
      const Vector3 v(y[3], y[4], y[5]);
      const Vector3 along_axes = thrust(time);
      const Vector3 inertial = axes == testing::ManeuverAxes::kRtn
                                   ? testing::inertial_of_rtn(along_axes, r, v)
                                   : along_axes;
      const Vector3 acc = -mu * r / std::pow(r.norm(), 3) + inertial;
      for (std::size_t k = 0; k < 3; ++k) {
        dy[k] = y[k + 3];
        dy[k + 3] = acc(static_cast<Eigen::Index>(k));
      }
    };
    auto stepper = odeint::make_controlled(1e-12, 1e-12, odeint::runge_kutta_dopri5<State>());
    odeint::integrate_adaptive(stepper, rhs, x, t, t1, std::min(10.0, (t1 - t) / 4.0));
    t = t1;
  };
  const auto none = [](double) { return Vector3::Zero().eval(); };
  // Interval by interval, so no integration step straddles a row (where the acceleration's
  // slope jumps) or a block's edge (where it switches off).
  constexpr auto kInertial = testing::ManeuverAxes::kEme2000;
  for (const Maneuver& maneuver : maneuvers) {
    const auto& rows = maneuver.rows;
    fly(rows.front().t_s, kInertial, none);
    for (std::size_t k = 0; k + 1 < rows.size(); ++k) {
      const AccelerationRow& r0 = rows[k];
      const AccelerationRow& r1 = rows[k + 1];
      fly(r1.t_s, maneuver.axes, [&](double time) {
        if (!r0.interpolate) return r0.acc_kmps2;
        const double w = (time - r0.t_s) / (r1.t_s - r0.t_s);
        return ((1.0 - w) * r0.acc_kmps2 + w * r1.acc_kmps2).eval();
      });
    }
  }
  fly(t_end, kInertial, none);

  // Final a, e, i from the Cartesian state directly.
  const Vector3 r(x[0], x[1], x[2]);
  const Vector3 v(x[3], x[4], x[5]);
  const Vector3 h = r.cross(v);
  Reflight out;
  out.a_km = 1.0 / (2.0 / r.norm() - v.squaredNorm() / mu);
  out.e = (v.cross(h) / mu - r.normalized()).norm();
  // atan2, not acos(h_z/|h|): the GEO target is equatorial, and near i = 0 the ratio rounds to 1
  // for every i below 8.5e-7 deg (acos(1 − 1.1e-16) = 1.5e-8 rad), a floor under the misses
  // the RTN reflight reaches (it stopped the 0.1 N/kg i miss from converging).
  out.i_deg = std::atan2(std::hypot(h.x(), h.y()), h.z()) * kDegPerRad;
  return out;
}

struct Miss {
  double a_relative;
  double e;
  double i_deg;
};

Miss reflight_miss(TransferRequest request, double history_step_s, ManeuverFrame frame) {
  request.history_step_s = history_step_s;
  const auto plan = plan_transfer(request);
  if (!plan) throw std::runtime_error(plan.error().message);
  ExportOptions options;
  options.epoch = parse_iso8601("2017-06-08T00:00:00Z", TimeSystem::kUtc).value();
  options.initial_raan_deg = 40.0;  // the planner's own is 0: the OCM is rotated
  options.initial_mass_kg = 1000.0;
  options.maneuver_frame = frame;
  const auto exported = export_from_plan(request, *plan, options);
  if (!exported) throw std::runtime_error(exported.error().message);
  const Reflight flown = fly_ocm(write_ocm(*exported));
  const OrbitSummary& target = plan->final_orbit;
  return {std::abs(flown.a_km - target.semi_major_axis_km) / target.semi_major_axis_km,
          std::abs(flown.e - target.eccentricity), std::abs(flown.i_deg - target.inclination_deg)};
}

TransferRequest request_of(Strategy strategy, double thrust_to_mass) {
  TransferRequest request;  // the paper's orbits and Isp
  request.strategy = strategy;
  request.thrust_to_mass_n_per_kg = thrust_to_mass;
  return request;
}

// Flies the OCM of `request` sampled at `step_s` and at half of it.
void expect_reflight(const TransferRequest& request, double step_s,
                     ManeuverFrame frame = ManeuverFrame::kEme2000) {
  const Miss chosen = reflight_miss(request, step_s, frame);
  const Miss halved = reflight_miss(request, step_s / 2.0, frame);
  std::printf(
      "OCM reflight (MAN_REF_FRAME %s) of %s at %g N/kg: step %g s: |da|/a %.3g, |de| %.3g, "
      "|di| %.3g deg; step %g s: %.3g, %.3g, %.3g deg\n",
      to_string(frame), to_string(request.strategy), request.thrust_to_mass_n_per_kg, step_s,
      chosen.a_relative, chosen.e, chosen.i_deg, step_s / 2.0, halved.a_relative, halved.e,
      halved.i_deg);
  EXPECT_LT(chosen.a_relative, kSemiMajorAxisTolerance);
  EXPECT_LT(chosen.e, kEccentricityTolerance);
  EXPECT_LT(chosen.i_deg, kInclinationToleranceDeg);
  // Convergence: the interpolation error is second order, so halving the step must at least
  // halve each miss (it quarters them).
  EXPECT_LT(halved.a_relative, 0.5 * chosen.a_relative);
  EXPECT_LT(halved.e, 0.5 * chosen.e);
  EXPECT_LT(halved.i_deg, 0.5 * chosen.i_deg);
}

TEST(OcmReflight, OneNewtonPerKilogramReachesThePlansFinalOrbit) {
  expect_reflight(request_of(Strategy::kSpencerCulp, 1.0), 10.0);
}

TEST(OcmReflight, TenthNewtonPerKilogramReachesThePlansFinalOrbit) {
  expect_reflight(request_of(Strategy::kSpencerCulp, 0.1), 10.0);
}

// Minimum time thrusts all the way, which cannot end on GEO at 1 N/kg (the thrust is 4.5 times
// gravity there) nor at 0.1 N/kg (the spiral's e): both INFEASIBLE. Its OCM is flown again at
// 0.01 N/kg, where the last stretch's pitch brings e within the default tolerance.
TEST(OcmReflight, MinimumTimeAtHundredthNewtonPerKilogramReachesThePlansFinalOrbit) {
  expect_reflight(request_of(Strategy::kMinimumTime, 1e-2), 10.0);
}

TEST(OcmReflight, RtnOneNewtonPerKilogramReachesThePlansFinalOrbit) {
  expect_reflight(request_of(Strategy::kSpencerCulp, 1.0), 10.0, ManeuverFrame::kRtn);
}

TEST(OcmReflight, RtnTenthNewtonPerKilogramReachesThePlansFinalOrbit) {
  expect_reflight(request_of(Strategy::kSpencerCulp, 0.1), 10.0, ManeuverFrame::kRtn);
}

// ≈ 600 revolutions, 97k rows at 60 s. The i miss dominates (12 % of the tolerance at 60 s): the
// out-of-plane component swings at the orbit rate in RTN too, and its chords lose (ωΔt)²/8 of
// it in LEO; a and e stay near 1e-8.
TEST(OcmReflight, MinimumTimeAtThousandthNewtonPerKilogramInRtnReachesThePlansFinalOrbit) {
  expect_reflight(request_of(Strategy::kMinimumTime, 1e-3), 60.0, ManeuverFrame::kRtn);
}

// Why RTN exists: the same plan's EME2000 OCM at the same step is not flyable. Should this ever
// land, the EME2000 export has become fit for many revolutions: revise ManeuverFrame's comment
// (ccsds.hpp) and the README.
TEST(OcmReflight, MinimumTimeAtThousandthNewtonPerKilogramInEme2000MissesTheFinalOrbit) {
  const Miss miss =
      reflight_miss(request_of(Strategy::kMinimumTime, 1e-3), 60.0, ManeuverFrame::kEme2000);
  std::printf(
      "OCM reflight (MAN_REF_FRAME EME2000) of minimum-time at 0.001 N/kg: step 60 s: |da|/a "
      "%.3g, |de| %.3g, |di| %.3g deg\n",
      miss.a_relative, miss.e, miss.i_deg);
  EXPECT_GT(miss.a_relative, kSemiMajorAxisTolerance);
  EXPECT_GT(miss.i_deg, kInclinationToleranceDeg);
}

}  // namespace
}  // namespace apsis
