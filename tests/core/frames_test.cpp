// Frames: the RTN basis, inertial <-> RTN, the thrust direction of the planner's yaw/pitch in
// inertial coordinates checked against the equinoctial dynamics and against a plan's own
// steering, and the rotation to an initial RAAN.
#include "apsis/frames.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "apsis/constants.hpp"
#include "apsis/dynamics.hpp"
#include "apsis/guidance.hpp"
#include "apsis/transfer.hpp"

namespace apsis {
namespace {

// Elliptic, inclined, retrograde-node and near-circular orbits at several positions.
std::vector<Equinoctial> sample_orbits() {
  std::vector<Equinoctial> out;
  for (double lambda : {0.0, 1.0, 2.5, -2.0}) {
    out.push_back({7000.0, 0.0, 0.0, 0.0, std::tan(14.25 * kRadPerDeg), lambda});
    out.push_back({24620.0, 0.35, -0.55, 0.12, 0.21, lambda});
    out.push_back({42241.0, 1e-4, -2e-4, -0.03, 0.004, lambda});
    out.push_back({15000.0, -0.2, 0.1, -0.4, -0.3, lambda});
  }
  return out;
}

TEST(Frames, RtnIsARightHandedOrthonormalBasis) {
  for (const Equinoctial& el : sample_orbits()) {
    const CartesianState s = to_cartesian(el);
    const RtnBasis b = rtn_basis(s);
    EXPECT_NEAR(b.r.norm(), 1.0, 1e-15);
    EXPECT_NEAR(b.t.norm(), 1.0, 1e-15);
    EXPECT_NEAR(b.n.norm(), 1.0, 1e-15);
    EXPECT_NEAR(b.r.dot(b.t), 0.0, 1e-15);
    EXPECT_NEAR(b.r.dot(b.n), 0.0, 1e-15);
    EXPECT_NEAR(b.t.dot(b.n), 0.0, 1e-15);
    EXPECT_LT((b.r.cross(b.t) - b.n).norm(), 1e-15);
    // R along the position, T on the velocity's side, N along the angular momentum.
    EXPECT_LT((b.r * s.r_km.norm() - s.r_km).norm(), 1e-9);
    EXPECT_GT(b.t.dot(s.v_kmps), 0.0);
    EXPECT_NEAR(s.v_kmps.dot(b.n), 0.0, 1e-12);
  }
  // A circular equatorial orbit at x: R = x, T = y, N = z.
  const RtnBasis b = rtn_basis({Vector3(7000.0, 0.0, 0.0), Vector3(0.0, 7.5, 0.0)});
  EXPECT_EQ(b.r, Vector3::UnitX());
  EXPECT_EQ(b.t, Vector3::UnitY());
  EXPECT_EQ(b.n, Vector3::UnitZ());
}

TEST(Frames, RtnVectorIsTheInertialVectorRotatedAndRoundTrips) {
  const Vector3 vectors[] = {Vector3(1e-3, -2e-3, 5e-4), Vector3(0.0, 0.0, 1.0),
                             Vector3(-3.0, 4.0, 12.0)};
  for (const Equinoctial& el : sample_orbits()) {
    const RtnBasis b = rtn_basis(to_cartesian(el));
    const Matrix3 m = inertial_to_rtn_matrix(b);
    EXPECT_LT((m * m.transpose() - Matrix3::Identity()).norm(), 1e-15);
    EXPECT_NEAR(m.determinant(), 1.0, 1e-15);
    for (const Vector3& v : vectors) {
      const Vector3 rtn = inertial_to_rtn(b, v);
      EXPECT_LT((rtn - m * v).norm(), 1e-12 * v.norm());
      EXPECT_NEAR(rtn.norm(), v.norm(), 1e-12 * v.norm());
      EXPECT_LT((rtn_to_inertial(b, rtn) - v).norm(), 1e-12 * v.norm());
      EXPECT_NEAR(rtn.x(), v.dot(b.r), 1e-12 * v.norm());
    }
  }
}

TEST(Frames, ThrustDirectionIsTheOneTheGaussEquationsUse) {
  // The Cartesian acceleration along thrust_direction_inertial, pushed through the exact
  // Cartesian-to-equinoctial map by a central difference in velocity, must give the thrust part
  // of element_rates for the same yaw/pitch. Δv = a·dt = 1e-4 km/s: truncation ~(Δv/v)² ≈ 1e-9
  // relative; round-off ~1e-16·(2a²/r)/(2 dt) ≈ 5e-11 km/s on da/dt (a from vis-viva cancels
  // digits), i.e. 5e-8 of a typical 1e-3 km/s rate. Tolerance 1e-6 of the row scale, with a
  // 1e-9 km/s floor for da/dt where the thrust is normal to the velocity (da/dt = 0).
  const double accel_kmps2 = 1e-3;
  const double dt_s = 0.1;
  for (const Equinoctial& el : sample_orbits()) {
    for (double yaw : {0.0, 0.7, -2.2, 3.0}) {
      for (double pitch : {0.0, 0.4, -1.2}) {
        const Vector3 u_fgw = thrust_direction_fgw(yaw, pitch);
        EXPECT_LT((u_fgw - thrust_direction(yaw, pitch)).norm(), 1e-16);
        const Vector3 u = thrust_direction_inertial(el, yaw, pitch);
        EXPECT_NEAR(u.norm(), 1.0, 1e-15);
        const CartesianState s = to_cartesian(el);
        const Vector3 dv = accel_kmps2 * dt_s * u;
        const Equinoctial plus = to_equinoctial({s.r_km, s.v_kmps + dv});
        const Equinoctial minus = to_equinoctial({s.r_km, s.v_kmps - dv});
        Eigen::Matrix<double, 6, 1> numeric;
        numeric << plus.a_km - minus.a_km, plus.h - minus.h, plus.k - minus.k, plus.p - minus.p,
            plus.q - minus.q, wrap_pi(plus.lambda_rad - minus.lambda_rad);
        numeric /= 2.0 * dt_s;
        Eigen::Matrix<double, 6, 1> gauss = element_rates(el, u_fgw, accel_kmps2);
        gauss(5) -= mean_motion_rad_per_s(el.a_km);
        // Scale per row: the a row in km/s, the others in 1/s.
        EXPECT_NEAR(numeric(0), gauss(0), 1e-6 * std::abs(gauss(0)) + 1e-9);
        const double scale = gauss.tail<5>().cwiseAbs().maxCoeff();
        for (int i = 1; i < 6; ++i) {
          EXPECT_NEAR(numeric(i), gauss(i), 1e-6 * scale) << "row " << i << " yaw " << yaw;
        }
      }
    }
  }
}

TEST(Frames, RaiseApogeeSamplesOfAPlanThrustAlongTheVelocity) {
  // The first burn's law is the flight direction (eq. 21 with atan2): the inertial direction
  // rebuilt from the sample's yaw/pitch must be the velocity's. Independent of the fgw algebra.
  TransferRequest request;
  request.thrust_to_mass_n_per_kg = 1.0;
  request.history_step_s = 300.0;
  const auto plan = plan_transfer(request);
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  int checked = 0;
  for (const HistorySample& s : plan->history) {
    if (!s.thrusting ||
        plan->arcs.at(static_cast<std::size_t>(s.arc_index)).kind != ArcKind::kRaiseApogee) {
      continue;
    }
    const CartesianState state = to_cartesian(s.elements);
    const Vector3 u = thrust_direction_inertial(s.elements, s.yaw_rad, s.pitch_rad);
    EXPECT_NEAR(u.dot(state.v_kmps.normalized()), 1.0, 1e-12) << "t " << s.t_s;
    const Vector3 rtn = inertial_to_rtn(rtn_basis(state), u);
    EXPECT_NEAR(rtn.z(), 0.0, 1e-12);  // in the plane
    EXPECT_GT(rtn.y(), 0.0);           // forwards
    ++checked;
  }
  EXPECT_GT(checked, 5);
}

TEST(Frames, RotationAboutZMovesTheNodeAndCommutesWithTheCartesianState) {
  for (const Equinoctial& el : sample_orbits()) {
    for (double angle : {0.3, -1.9, kPi}) {
      const Equinoctial turned = rotated_about_z(el, angle);
      const CartesianState a = to_cartesian(turned);
      const CartesianState b = rotated_about_z(to_cartesian(el), angle);
      EXPECT_LT((a.r_km - b.r_km).norm(), 1e-8);
      EXPECT_LT((a.v_kmps - b.v_kmps).norm(), 1e-11);
      EXPECT_NEAR(inclination_rad(turned), inclination_rad(el), 1e-14);
      EXPECT_NEAR(eccentricity(turned), eccentricity(el), 1e-15);
      EXPECT_NEAR(turned.a_km, el.a_km, 0.0);
      if (std::hypot(el.p, el.q) > 1e-6) {
        EXPECT_NEAR(wrap_pi(std::atan2(turned.p, turned.q) - std::atan2(el.p, el.q) - angle), 0.0,
                    1e-13);
      }
    }
  }
  // The planner's initial orbit has its node on +x (p = 0): a RAAN of 90° puts it on +y.
  const Equinoctial initial{7000.0, 0.0, 0.0, 0.0, std::tan(14.25 * kRadPerDeg), 0.0};
  const CartesianState at_node = to_cartesian(rotated_about_z(initial, kPi / 2.0));
  EXPECT_NEAR(at_node.r_km.x(), 0.0, 1e-9);
  EXPECT_NEAR(at_node.r_km.y(), 7000.0, 1e-9);
  EXPECT_NEAR(at_node.r_km.z(), 0.0, 1e-9);
  EXPECT_GT(at_node.v_kmps.z(), 0.0);  // ascending
}

}  // namespace
}  // namespace apsis
