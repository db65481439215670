#include "history_replay.hpp"

#include <algorithm>
#include <array>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "apsis/constants.hpp"
#include "apsis/dynamics.hpp"

namespace apsis::testing {
namespace {

using CartesianVector = std::array<double, 7>;  // r_km, v_kmps, mass ratio

Vector3 direction_of(const HistorySample& s) {
  return {std::cos(s.pitch_rad) * std::cos(s.yaw_rad), std::cos(s.pitch_rad) * std::sin(s.yaw_rad),
          std::sin(s.pitch_rad)};
}

// The thrusting samples of one arc, in time order.
std::vector<const HistorySample*> samples_of_arc(const TransferPlan& plan, int arc_index) {
  std::vector<const HistorySample*> out;
  for (const HistorySample& s : plan.history) {
    if (s.arc_index == arc_index && s.thrusting) out.push_back(&s);
  }
  return out;
}

// Unit vectors interpolated (then renormalized), not angles: the yaw wraps through ±π every
// revolution, the direction does not. Cubic (Catmull–Rom) where four samples surround t, linear
// at the arc's ends: a linear interpolation's error, (ωΔt)²/8 of the turning direction, is
// systematic and over a many-revolution spiral it moves the final plane by 0.03° at a 30 s
// history (measured), the cubic's is (ωΔt)⁴-small.
Vector3 direction_at(const std::vector<const HistorySample*>& samples, double t_s) {
  const auto after = std::lower_bound(samples.begin(), samples.end(), t_s,
                                      [](const HistorySample* s, double t) { return s->t_s < t; });
  if (after == samples.begin()) return direction_of(*samples.front());
  if (after == samples.end()) return direction_of(*samples.back());
  const std::size_t i1 = static_cast<std::size_t>(after - samples.begin());
  const std::size_t i0 = i1 - 1;
  const HistorySample& s0 = *samples[i0];
  const HistorySample& s1 = *samples[i1];
  const double w = (t_s - s0.t_s) / (s1.t_s - s0.t_s);
  const Vector3 p0 = direction_of(s0);
  const Vector3 p1 = direction_of(s1);
  if (i0 == 0 || i1 + 1 >= samples.size()) return ((1.0 - w) * p0 + w * p1).normalized();
  const Vector3 pm = direction_of(*samples[i0 - 1]);
  const Vector3 pp = direction_of(*samples[i1 + 1]);
  const Vector3 cubic = 0.5 * ((2.0 * p0) + (-pm + p1) * w +
                               (2.0 * pm - 5.0 * p0 + 4.0 * p1 - pp) * w * w +
                               (-pm + 3.0 * p0 - 3.0 * p1 + pp) * w * w * w);
  return cubic.normalized();
}

}  // namespace

CartesianReplay fly_arcs_cartesian(const TransferRequest& request, const TransferPlan& plan,
                                   const CartesianSteering& steering) {
  namespace odeint = boost::numeric::odeint;
  const CartesianState s0 = to_cartesian(plan.arcs.front().start.elements);
  CartesianVector x{s0.r_km.x(),   s0.r_km.y(),   s0.r_km.z(), s0.v_kmps.x(),
                    s0.v_kmps.y(), s0.v_kmps.z(), plan.arcs.front().start.mass_ratio};
  const double thrust_to_mass_kmps2 = request.thrust_to_mass_n_per_kg / 1000.0;
  const double exhaust_kmps = request.specific_impulse_s * kStandardGravityMps2 / 1000.0;
  for (std::size_t a = 0; a < plan.arcs.size(); ++a) {
    const Arc& arc = plan.arcs[a];
    const bool burn = arc.kind != ArcKind::kCoast;
    auto rhs = [&](const CartesianVector& y, CartesianVector& dy, double t) {
      const Vector3 r(y[0], y[1], y[2]);
      const Vector3 v(y[3], y[4], y[5]);
      Vector3 acc = -kMuEarthKm3PerS2 * r / std::pow(r.norm(), 3);
      dy[6] = 0.0;
      if (burn) {
        const Equinoctial el = to_equinoctial({r, v});
        const Vector3 u = steering(a, el, t);
        const EquinoctialFrame frame = equinoctial_frame(el.p, el.q);
        acc +=
            (thrust_to_mass_kmps2 / y[6]) * (u.x() * frame.f + u.y() * frame.g + u.z() * frame.w);
        dy[6] = -thrust_to_mass_kmps2 / exhaust_kmps;
      }
      for (int i = 0; i < 3; ++i) {
        dy[static_cast<std::size_t>(i)] = y[static_cast<std::size_t>(i + 3)];
        dy[static_cast<std::size_t>(i + 3)] = acc(i);
      }
    };
    if (arc.duration_s <= 0.0) continue;
    auto stepper =
        odeint::make_controlled(1e-12, 1e-12, odeint::runge_kutta_dopri5<CartesianVector>());
    odeint::integrate_adaptive(stepper, rhs, x, arc.start_time_s, arc.start_time_s + arc.duration_s,
                               std::min(1.0, arc.duration_s / 10.0));
  }
  return {to_equinoctial({Vector3(x[0], x[1], x[2]), Vector3(x[3], x[4], x[5])}), x[6]};
}

CartesianReplay fly_history_cartesian(const TransferRequest& request, const TransferPlan& plan) {
  std::vector<std::vector<const HistorySample*>> samples(plan.arcs.size());
  for (std::size_t a = 0; a < plan.arcs.size(); ++a) {
    if (plan.arcs[a].kind == ArcKind::kCoast) continue;
    samples[a] = samples_of_arc(plan, static_cast<int>(a));
    if (samples[a].empty()) {
      throw std::invalid_argument("burn arc " + std::to_string(a) + " has no history sample");
    }
  }
  return fly_arcs_cartesian(request, plan, [&](std::size_t a, const Equinoctial&, double t_s) {
    return direction_at(samples[a], t_s);
  });
}

}  // namespace apsis::testing
