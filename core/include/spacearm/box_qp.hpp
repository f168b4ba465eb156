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

/// A dense, strictly convex QP with box bounds and bounds on the differences of entries
/// one stage apart,
///
///   min ½ zᵀ H z + gᵀ z   s.t.   lo ≤ z ≤ hi,   dlo_i ≤ z_i − z_{i−stride} ≤ dhi_i  (i ≥ stride),
///
/// the torque and torque-rate limits of a condensed OCP (z stacks the stages' torque
/// steps). Solved by a primal-dual interior point method with Mehrotra's predictor-corrector:
/// each Newton matrix is H plus a banded term, factorised once per iteration. A bound of
/// magnitude 1e20 or more (or infinite) is absent. The active set it ends with is then
/// solved exactly ("polished"), so the answer does not carry the interior point's tolerance
/// times H's conditioning. Outcomes are values; a failed solve leaves z as it was.
class IncrementBoundQp {
 public:
  QpStatus solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                 const Eigen::VectorXd& hi, int stride, const Eigen::VectorXd& dlo, const Eigen::VectorXd& dhi,
                 Eigen::VectorXd& z, int max_iterations = 60);
  /// Interior-point iterations of the last solve.
  int iterations() const { return iterations_; }

 private:
  struct Row {
    int i, j;     ///< a_ᵀz = z_i − z_j (j < 0: z_i alone), times sign
    double sign;  ///< +1: a_ᵀz ≥ b; −1: −a_ᵀz ≥ b
    double b;
  };
  /// Re-solves the final active set exactly (see the .cpp).
  void polish(double bscale);
  std::vector<Row> rows_;
  Eigen::MatrixXd Hs_, K_;
  Eigen::VectorXd gs_;
  Eigen::LLT<Eigen::MatrixXd> llt_, h_llt_;
  Eigen::VectorXd x_, s_, l_, rd_, rp_, rc_, dx_, ds_, dl_, rhs_, gx_;
  int iterations_ = 0;
};

}  // namespace spacearm
