#pragma once
/// A dense, strictly convex QP with box constraints,
///
///   min ½ zᵀ H z + gᵀ z   s.t.   lo ≤ z ≤ hi,
///
/// solved by a primal active-set method: it starts from the unconstrained minimiser
/// clipped to the box and frees or fixes one bound per iteration (finite termination).
/// H is factorised once per Hessian, so a QP whose bounds are inactive costs two
/// triangular solves. Outcomes are values, never prints; a failed solve never leaves a
/// non-finite solution.
#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <string>
#include <vector>

namespace spacearm {

enum class QpStatus { Solved, IterationLimit, Infeasible, NotConvex, NonFinite };
std::string toString(QpStatus s);

class BoxQp {
 public:
  /// Factorises H (m x m, symmetric); returns NotConvex if it is not positive definite
  /// and NonFinite if it has a non-finite entry, Solved otherwise.
  QpStatus setHessian(const Eigen::MatrixXd& H);
  /// Solves for the gradient g and bounds lo, hi (all size m) within max_iterations
  /// active-set changes. On success z holds the minimiser; otherwise z is left as it was.
  QpStatus solve(const Eigen::VectorXd& g, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, Eigen::VectorXd& z,
                 int max_iterations = 200);
  /// Active-set changes of the last solve.
  int iterations() const { return iterations_; }
  /// Bounds active at the last solution: −1 lower, +1 upper, 0 free.
  const std::vector<int>& activeSet() const { return active_; }

 private:
  Eigen::MatrixXd H_;
  Eigen::MatrixXd L_;  ///< Cholesky factor of H (lower triangle)
  Eigen::LLT<Eigen::MatrixXd> reduced_;
  Eigen::MatrixXd Hff_;
  Eigen::VectorXd x_, rhs_, step_, grad_;
  std::vector<int> active_, free_;
  bool factorised_ = false;
  int iterations_ = 0;
};

}  // namespace spacearm
