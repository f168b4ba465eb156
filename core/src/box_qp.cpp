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

namespace {
constexpr double kAbsent = 1e20;
bool present(double b) { return std::isfinite(b) && std::abs(b) < kAbsent; }
}  // namespace

QpStatus IncrementBoundQp::solve(const MatrixXd& H, const VectorXd& g, const VectorXd& lo, const VectorXd& hi,
                                 int stride, const VectorXd& dlo, const VectorXd& dhi, VectorXd& z,
                                 int max_iterations) {
  iterations_ = 0;
  const int m = static_cast<int>(H.rows());
  const int nd = std::max(0, m - stride);
  if (H.cols() != m || g.size() != m || lo.size() != m || hi.size() != m || stride <= 0 || dlo.size() != nd ||
      dhi.size() != nd)
    return QpStatus::NonFinite;
  if (!H.allFinite() || !g.allFinite()) return QpStatus::NonFinite;
  // The inequalities sign·(z_i − z_j) ≥ b, one per present bound.
  rows_.clear();
  auto add = [&](int i, int j, double l, double h) {
    if (std::isnan(l) || std::isnan(h)) return false;
    if (l > h) return false;
    if (present(l)) rows_.push_back({i, j, 1.0, l});
    if (present(h)) rows_.push_back({i, j, -1.0, -h});
    return true;
  };
  for (int i = 0; i < m; ++i)
    if (!add(i, -1, lo[i], hi[i])) return std::isnan(lo[i]) || std::isnan(hi[i]) ? QpStatus::NonFinite : QpStatus::Infeasible;
  for (int i = stride; i < m; ++i)
    if (!add(i, i - stride, dlo[i - stride], dhi[i - stride]))
      return std::isnan(dlo[i - stride]) || std::isnan(dhi[i - stride]) ? QpStatus::NonFinite : QpStatus::Infeasible;
  const int nc = static_cast<int>(rows_.size());
  auto Ax = [&](const Row& r, const VectorXd& v) { return r.sign * (r.j < 0 ? v[r.i] : v[r.i] - v[r.j]); };
  // Gᵀ y accumulated into out.
  auto addTransposed = [&](const VectorXd& y, VectorXd& out) {
    for (int c = 0; c < nc; ++c) {
      const Row& r = rows_[c];
      out[r.i] += r.sign * y[c];
      if (r.j >= 0) out[r.j] -= r.sign * y[c];
    }
  };

  // The objective scaled to unit size (the minimiser does not change), so the tolerances
  // below are relative whatever the cost's units.
  const double sigma = std::max({H.cwiseAbs().maxCoeff(), g.cwiseAbs().maxCoeff(), 1e-300});
  Hs_ = H / sigma;
  gs_ = g / sigma;
  // Strictly convex only: the barrier terms would hide an indefinite H.
  h_llt_.compute(Hs_);
  if (h_llt_.info() != Eigen::Success) return QpStatus::NotConvex;
  // Start from the given point (if finite) with unit slacks and multipliers pushed inside.
  x_ = z.size() == m && z.allFinite() ? z : VectorXd::Zero(m);
  s_.resize(nc);
  l_.setOnes(nc);
  for (int c = 0; c < nc; ++c) s_[c] = std::max(Ax(rows_[c], x_) - rows_[c].b, 1.0);
  double bscale = 1.0;
  for (const Row& r : rows_) bscale = std::max(bscale, std::abs(r.b));
  constexpr double tol = 1e-10;

  rd_.resize(m);
  rp_.resize(nc);
  rc_.resize(nc);
  ds_.resize(nc);
  dl_.resize(nc);
  auto residuals = [&]() {
    rd_.noalias() = Hs_ * x_;
    rd_ += gs_;
    gx_ = -l_;
    addTransposed(gx_, rd_);  // r_d = Hx + g − Gᵀλ
    for (int c = 0; c < nc; ++c) rp_[c] = Ax(rows_[c], x_) - rows_[c].b - s_[c];
  };
  // Newton step for the complementarity residual rc_: (H + Gᵀ D G) dx = −r_d − Gᵀ((r_c + λ r_p)/s).
  auto newtonStep = [&]() {
    rhs_ = -rd_;
    gx_.resize(nc);
    for (int c = 0; c < nc; ++c) gx_[c] = -(rc_[c] + l_[c] * rp_[c]) / s_[c];
    addTransposed(gx_, rhs_);
    dx_ = llt_.solve(rhs_);
    for (int c = 0; c < nc; ++c) {
      ds_[c] = Ax(rows_[c], dx_) + rp_[c];
      dl_[c] = -(rc_[c] + l_[c] * ds_[c]) / s_[c];
    }
  };
  // The largest step keeping v + a dv ≥ 0 (unbounded: a large number).
  auto maxStep = [&](const VectorXd& v, const VectorXd& dv) {
    double a = 1e300;
    for (int c = 0; c < nc; ++c)
      if (dv[c] < 0) a = std::min(a, -v[c] / dv[c]);
    return a;
  };

  for (; iterations_ < max_iterations; ++iterations_) {
    residuals();
    const double mu = nc ? s_.dot(l_) / nc : 0.0;
    if (rd_.cwiseAbs().maxCoeff() <= tol && (nc == 0 || rp_.cwiseAbs().maxCoeff() <= tol * bscale) &&
        mu <= 1e-4 * tol * bscale) {
      polish(bscale);
      if (!x_.allFinite()) return QpStatus::NonFinite;
      z = x_;
      return QpStatus::Solved;
    }
    K_ = Hs_;
    for (int c = 0; c < nc; ++c) {
      const Row& r = rows_[c];
      const double d = l_[c] / s_[c];
      K_(r.i, r.i) += d;
      if (r.j >= 0) {
        K_(r.j, r.j) += d;
        K_(r.i, r.j) -= d;
        K_(r.j, r.i) -= d;
      }
    }
    llt_.compute(K_);
    if (llt_.info() != Eigen::Success) return QpStatus::NotConvex;
    // Predictor (affine) step, then Mehrotra's centring and second-order correction.
    rc_ = s_.cwiseProduct(l_);
    newtonStep();
    const double a_aff = std::min({1.0, maxStep(s_, ds_), maxStep(l_, dl_)});
    const double mu_aff = nc ? (s_ + a_aff * ds_).dot(l_ + a_aff * dl_) / nc : 0.0;
    const double sigma = mu > 0 ? std::pow(mu_aff / mu, 3) : 0.0;
    rc_ = s_.cwiseProduct(l_) + ds_.cwiseProduct(dl_) - VectorXd::Constant(nc, sigma * mu);
    newtonStep();
    const double a = std::min(1.0, 0.995 * std::min(maxStep(s_, ds_), maxStep(l_, dl_)));
    x_ += a * dx_;
    s_ += a * ds_;
    l_ += a * dl_;
    if (!x_.allFinite() || !s_.allFinite() || !l_.allFinite()) return QpStatus::NonFinite;
  }
  return QpStatus::IterationLimit;
}

void IncrementBoundQp::polish(double bscale) {
  // The active set the interior point ends with, solved exactly: with the rows A, b that
  // hold, z = H⁻¹(Aᵀλ − g) and A H⁻¹ Aᵀ λ = b + A H⁻¹ g. Kept if λ ≥ 0 and z satisfies
  // every row; otherwise (a degenerate or misjudged set) the interior point's own answer,
  // whose error is its tolerance times H's conditioning, stands.
  const int m = static_cast<int>(x_.size()), nc = static_cast<int>(rows_.size());
  std::vector<int> active;
  for (int c = 0; c < nc; ++c)
    if (l_[c] > s_[c]) active.push_back(c);
  const int na = static_cast<int>(active.size());
  MatrixXd At = MatrixXd::Zero(m, na);
  VectorXd b(na);
  for (int a = 0; a < na; ++a) {
    const Row& r = rows_[active[a]];
    At(r.i, a) = r.sign;
    if (r.j >= 0) At(r.j, a) = -r.sign;
    b[a] = r.b;
  }
  const VectorXd Hig = h_llt_.solve(gs_);
  VectorXd xp = -Hig;
  if (na > 0) {
    const MatrixXd HiAt = h_llt_.solve(At);
    const Eigen::LLT<MatrixXd> schur(At.transpose() * HiAt);
    if (schur.info() != Eigen::Success) return;
    const VectorXd lambda = schur.solve(b + At.transpose() * Hig);
    if (!lambda.allFinite() || lambda.minCoeff() < -1e-12 * (1.0 + lambda.cwiseAbs().maxCoeff())) return;
    xp.noalias() += HiAt * lambda;
  }
  if (!xp.allFinite()) return;
  for (const Row& r : rows_) {
    const double v = r.sign * (r.j < 0 ? xp[r.i] : xp[r.i] - xp[r.j]);
    if (v - r.b < -1e-12 * bscale) return;
  }
  x_ = xp;
}

}  // namespace spacearm
