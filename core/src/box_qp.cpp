#include <spacearm/box_qp.hpp>

#include <cmath>
#include <limits>

namespace spacearm {

using Eigen::MatrixXd;
using Eigen::VectorXd;

std::string toString(QpStatus s) {
  switch (s) {
    case QpStatus::Solved: return "solved";
    case QpStatus::IterationLimit: return "iteration_limit";
    case QpStatus::Infeasible: return "infeasible";
    case QpStatus::NotConvex: return "not_convex";
    case QpStatus::NonFinite: return "non_finite";
  }
  return "?";
}

QpStatus BoxQp::setHessian(const MatrixXd& H) {
  factorised_ = false;
  if (H.rows() != H.cols()) return QpStatus::NotConvex;
  if (!H.allFinite()) return QpStatus::NonFinite;
  H_ = H;
  // Unblocked Cholesky, column by column (the blocked one loses at these sizes): any
  // non-positive pivot means H is not positive definite.
  const int m = static_cast<int>(H.rows());
  L_ = H;
  for (int j = 0; j < m; ++j) {
    double d = L_(j, j);
    for (int k = 0; k < j; ++k) d -= L_(j, k) * L_(j, k);
    if (!(d > 0)) return QpStatus::NotConvex;
    const double ljj = std::sqrt(d);
    L_(j, j) = ljj;
    for (int k = 0; k < j; ++k) {
      const double ljk = L_(j, k);
      for (int i = j + 1; i < m; ++i) L_(i, j) -= L_(i, k) * ljk;
    }
    for (int i = j + 1; i < m; ++i) L_(i, j) /= ljj;
  }
  factorised_ = true;
  active_.assign(H_.rows(), 0);
  return QpStatus::Solved;
}

QpStatus BoxQp::solve(const VectorXd& g, const VectorXd& lo, const VectorXd& hi, VectorXd& z, int max_iterations) {
  iterations_ = 0;
  const int m = static_cast<int>(H_.rows());
  if (!factorised_) return QpStatus::NotConvex;
  if (g.size() != m || lo.size() != m || hi.size() != m) return QpStatus::NonFinite;
  if (!g.allFinite()) return QpStatus::NonFinite;
  for (int i = 0; i < m; ++i) {
    if (std::isnan(lo[i]) || std::isnan(hi[i])) return QpStatus::NonFinite;
    if (lo[i] > hi[i]) return QpStatus::Infeasible;
  }
  // The unconstrained minimiser; if it is inside the box, it is the answer.
  x_ = -g;
  L_.triangularView<Eigen::Lower>().solveInPlace(x_);
  L_.triangularView<Eigen::Lower>().transpose().solveInPlace(x_);
  bool inside = true;
  for (int i = 0; i < m; ++i) {
    active_[i] = 0;
    if (x_[i] < lo[i]) { x_[i] = lo[i]; active_[i] = -1; inside = false; }
    else if (x_[i] > hi[i]) { x_[i] = hi[i]; active_[i] = 1; inside = false; }
  }
  if (!inside) {
    // Primal active set from the clipped point (feasible): minimise over the free
    // variables with the active ones at their bounds; step to the first blocking bound,
    // or, at a subspace minimiser, release the bound whose multiplier has the wrong sign.
    bool optimal = false;
    while (iterations_ < max_iterations) {
      free_.clear();
      for (int i = 0; i < m; ++i)
        if (active_[i] == 0) free_.push_back(i);
      const int nf = static_cast<int>(free_.size());
      bool at_minimiser = nf == 0;
      if (nf > 0) {
        Hff_.resize(nf, nf);
        rhs_.resize(nf);
        for (int a = 0; a < nf; ++a) {
          double r = -g[free_[a]];
          for (int j = 0; j < m; ++j)
            if (active_[j] != 0) r -= H_(free_[a], j) * x_[j];
          rhs_[a] = r;
          for (int b = 0; b < nf; ++b) Hff_(a, b) = H_(free_[a], free_[b]);
        }
        reduced_.compute(Hff_);
        if (reduced_.info() != Eigen::Success) return QpStatus::NotConvex;
        step_ = reduced_.solve(rhs_);  // the subspace minimiser
        double alpha = 1.0;
        int blocking = -1, side = 0;
        for (int a = 0; a < nf; ++a) {
          const int i = free_[a];
          const double p = step_[a] - x_[i];
          if (p < 0 && x_[i] + p < lo[i]) {
            const double t = (lo[i] - x_[i]) / p;
            if (t < alpha) { alpha = t; blocking = i; side = -1; }
          } else if (p > 0 && x_[i] + p > hi[i]) {
            const double t = (hi[i] - x_[i]) / p;
            if (t < alpha) { alpha = t; blocking = i; side = 1; }
          }
        }
        for (int a = 0; a < nf; ++a) {
          const int i = free_[a];
          x_[i] += alpha * (step_[a] - x_[i]);
        }
        if (blocking >= 0) {
          active_[blocking] = side;
          x_[blocking] = active_[blocking] < 0 ? lo[blocking] : hi[blocking];
        } else {
          at_minimiser = true;
        }
      }
      ++iterations_;
      if (!at_minimiser) continue;
      // Multipliers of the active bounds: ∇ = Hx + g must point into the box.
      grad_.noalias() = H_ * x_;
      grad_ += g;
      int release = -1;
      double worst = 0;
      for (int i = 0; i < m; ++i) {
        const double viol = active_[i] < 0 ? -grad_[i] : active_[i] > 0 ? grad_[i] : 0.0;
        if (viol > worst) { worst = viol; release = i; }
      }
      // A tolerance relative to the gradient's scale keeps rounding from cycling.
      if (release < 0 || worst <= 1e-12 * (1.0 + grad_.cwiseAbs().maxCoeff())) {
        optimal = true;
        break;
      }
      active_[release] = 0;
    }
    if (!optimal) return QpStatus::IterationLimit;
  }
  if (!x_.allFinite()) return QpStatus::NonFinite;
  z = x_;
  return QpStatus::Solved;
}

}  // namespace spacearm
