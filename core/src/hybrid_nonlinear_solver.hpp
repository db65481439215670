#pragma once

// Eigen's HybridNonLinearSolver (MINPACK's hybrj: Powell's dogleg with Broyden updates of the
// Jacobian's QR factors, unsupported/Eigen/NonLinearOptimization) with that update corrected.
// Every file of the project that uses the solver includes this header instead of Eigen's, so
// that every instantiation sees the corrected specialization below (one that did not would be
// an ODR violation).
//
// The defect, in Eigen 3.4.0's r1updt (the rank-one update of R, called after every step that
// keeps the Jacobian): where an element w[j] of the spike is exactly zero, its second loop sets
// v_givens[j], a rotation the first loop computed, to the identity, and leaves w_givens[j] as
// std::vector allocated it: JacobiRotation's default constructor initialises nothing, so
// r1mpyq then turns Q and Qᵀf by a rotation of heap garbage, and Q is no longer orthogonal. A
// zero w[j] happens where a residual does not depend on some unknowns at all (a coplanar
// transfer's normal costates). Measured (valgrind: "conditional jump depends on uninitialised
// value", allocated in solveOneStep): the same averaged minimum-time solve, 1000 × 100,000 km
// altitude at 63.4° (argument of perigee 90°) to GEO, gave 4442.106 m/s in 17,588 right-hand
// sides first in a process and 4507.390 m/s in 24,317 after another solve had run.

#include <unsupported/Eigen/NonLinearOptimization>
#include <vector>

namespace Eigen::internal {

// MINPACK's r1updt as hybrj uses it: R + u vᵀ brought back to upper triangular by the Givens
// rotations returned in v_givens and w_givens (applied by r1mpyq); where no rotation is needed,
// the identity.
template <>
void r1updt<double>(Matrix<double, Dynamic, Dynamic>& s, const Matrix<double, Dynamic, 1>& u,
                    std::vector<JacobiRotation<double>>& v_givens,
                    std::vector<JacobiRotation<double>>& w_givens, Matrix<double, Dynamic, 1>& v,
                    Matrix<double, Dynamic, 1>& w, bool* sing);

}  // namespace Eigen::internal
