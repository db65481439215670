#include "hybrid_nonlinear_solver.hpp"

namespace Eigen::internal {

template <>
void r1updt<double>(Matrix<double, Dynamic, Dynamic>& s, const Matrix<double, Dynamic, 1>& u,
                    std::vector<JacobiRotation<double>>& v_givens,
                    std::vector<JacobiRotation<double>>& w_givens, Matrix<double, Dynamic, 1>& v,
                    Matrix<double, Dynamic, 1>& w, bool* sing) {
  const Index m = s.rows();
  const Index n = s.cols();
  eigen_assert(m == n && u.size() == m && v.size() == n && w.size() == n);
  const JacobiRotation<double> identity(1.0, 0.0);
  const Index last = n - 1;

  // Rotate v onto the last unit vector, from its last-but-one element up; each rotation of
  // rows (j, last) of s moves row j's part into the spike w (w starts as the last column's
  // diagonal element).
  w.setZero();
  w[last] = s(last, last);
  for (Index j = last - 1; j >= 0; --j) {
    if (v[j] == 0.0) {
      v_givens[j] = identity;
      continue;
    }
    JacobiRotation<double> g;
    g.makeGivens(-v[last], v[j]);
    v[last] = g.s() * v[j] + g.c() * v[last];
    v_givens[j] = g;
    for (Index i = j; i < m; ++i) {
      const double row = g.c() * s(j, i) - g.s() * w[i];
      w[i] = g.s() * s(j, i) + g.c() * w[i];
      s(j, i) = row;
    }
  }

  // The rank-one term now lives in the spike alone.
  w += v[last] * u;

  // Eliminate the spike, from the first element on, into the rows of s.
  *sing = false;
  for (Index j = 0; j < last; ++j) {
    if (w[j] == 0.0) {
      w_givens[j] = identity;
    } else {
      JacobiRotation<double> g;
      g.makeGivens(-s(j, j), w[j]);
      for (Index i = j; i < m; ++i) {
        const double row = g.c() * s(j, i) + g.s() * w[i];
        w[i] = -g.s() * s(j, i) + g.c() * w[i];
        s(j, i) = row;
      }
      w_givens[j] = g;
    }
    if (s(j, j) == 0.0) *sing = true;
  }
  s(last, last) = w[last];
  if (s(last, last) == 0.0) *sing = true;
}

}  // namespace Eigen::internal
