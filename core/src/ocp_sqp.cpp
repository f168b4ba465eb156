// Gauss-Newton SQP for the least-squares OCP, condensed onto the controls: the
// real-time iteration's preparation and feedback phases, and SQP iterated to convergence.
#include <spacearm/box_qp.hpp>
#include <spacearm/ocp.hpp>

#include <Eigen/Core>

#include <chrono>
#include <cmath>

namespace spacearm {

using Clock = std::chrono::steady_clock;

struct RtiSolver::Impl {
  int N = 0, nx = 0, nu = 0, ny = 0;
  std::vector<MatrixXd> A, B;       ///< ∂F/∂s_k, ∂F/∂u_k (N)
  std::vector<VectorXd> c;          ///< gaps F(s̄_k, ū_k) − s̄_{k+1} (N)
  std::vector<MatrixXd> X;          ///< weighted output sensitivity to δx0 per node (N, index k−1)
  std::vector<VectorXd> rho;        ///< weighted output residual at δx0 = 0, δu = 0 (N)
  OcpIterate point;                 ///< the linearisation point
  MatrixXd T, T_next;               ///< [Φ_k | e_k | Γ_k,0 … Γ_k,k−1]: δs_k in δx0, 1, δu
  VectorXd M, Y;                    ///< weighted output Jacobian (nw x nx) and its image M T_k, column-major
  MatrixXd H, G;                    ///< QP data
  VectorXd g0, r, g, lo, hi, du, ds, next, dx0, Hdu;
  std::vector<VectorXd> ys;         ///< outputs at the nodes (N + 1, index 0 unused)
  std::vector<MatrixXd> Jys;        ///< and their Jacobians
  std::vector<int> weighted;        ///< output rows with a non-zero weight at the node
  double control_cost = 0;          ///< the control terms' value at the linearisation point
  BoxQp qp;
  OcpResult result;
  bool prepared = false;
  double last_step = 0;

  void resize(int N_, int nx_, int nu_, int ny_) {
    if (N_ == N && nx_ == nx && nu_ == nu && ny_ == ny) return;
    N = N_; nx = nx_; nu = nu_; ny = ny_;
    A.assign(N, MatrixXd(nx, nx));
    B.assign(N, MatrixXd(nx, nu));
    c.assign(N, VectorXd(nx));
    X.assign(N, MatrixXd());
    rho.assign(N, VectorXd());
    ys.assign(N + 1, VectorXd());
    Jys.assign(N + 1, MatrixXd());
    T.resize(nx, nx + 1 + N * nu);
    T_next.resize(nx, nx + 1 + N * nu);
    Y.resize(ny * (nx + 1 + N * nu));
    H.resize(N * nu, N * nu);
    G.resize(N * nu, nx);
    g0.resize(N * nu);
  }
};

namespace {

/// One node of the forward condensing: T_k = A_{k−1} T_{k−1} (+ gap, + B_{k−1} columns),
/// then the node's weighted output image Y = M T_k = [X | ρ − r | Z] accumulated into
/// H += Zᵀ Z, G += Zᵀ X, g0 += Zᵀ ρ. NX, NW fixed where known: the small products then
/// unroll (the blocked GEMM kernels lose at these sizes).
template <int NX, int NW>
void condenseNode(RtiSolver::Impl& m, int k, int cols, int nw);

}  // namespace

RtiSolver::RtiSolver() : impl_(new Impl) {}
RtiSolver::~RtiSolver() = default;

namespace {

template <int NX, int NW>
void condenseNode(RtiSolver::Impl& m, int k, int cols, int nw) {
  using Eigen::Dynamic;
  using Eigen::Map;
  using Eigen::Matrix;
  const int nx = m.nx, nu = m.nu;
  Map<const Matrix<double, NX, NX>> A(m.A[k - 1].data(), nx, nx);
  Map<Matrix<double, NX, Dynamic>> T(m.T.data(), nx, m.T.cols());
  Map<Matrix<double, NX, Dynamic>> Tn(m.T_next.data(), nx, m.T_next.cols());
  Tn.leftCols(cols).noalias() = A.lazyProduct(T.leftCols(cols));
  T.leftCols(cols) = Tn.leftCols(cols);
  T.col(nx) += m.c[k - 1];
  T.middleCols(cols, nu) = m.B[k - 1];
  if (nw == 0) return;
  const int ncols = cols + nu;
  Map<const Matrix<double, NW, NX>> M(m.M.data(), nw, nx);
  Map<Matrix<double, NW, Dynamic>> Y(m.Y.data(), nw, ncols);
  Y.noalias() = M.lazyProduct(T.leftCols(ncols));
  m.X[k - 1] = Y.leftCols(nx);
  m.rho[k - 1] = Y.col(nx) + m.r;
  const auto Z = Y.middleCols(nx + 1, k * nu);
  m.H.topLeftCorner(k * nu, k * nu).template triangularView<Eigen::Lower>() += Z.transpose().lazyProduct(Z);
  m.G.topRows(k * nu).noalias() += Z.transpose().lazyProduct(m.X[k - 1]);
  m.g0.head(k * nu).noalias() += Z.transpose() * m.rho[k - 1];
}

}  // namespace
double RtiSolver::lastStepNorm() const { return impl_->last_step; }

OcpStatus RtiSolver::prepare(const OcpProblem& p, const OcpIterate& guess) {
  Impl& m = *impl_;
  m.prepared = false;
  ShootingModel& model = *p.model;
  const int N = p.N, nx = model.nx(), nu = model.nu(), ny = model.ny();
  m.resize(N, nx, nu, ny);
  m.point = guess;
  for (int k = 0; k <= N; ++k)
    if (!guess.s[k].allFinite() || (k < N && !guess.u[k].allFinite())) return OcpStatus::NonFinite;

  // Sensitivities of every interval, the gaps (multiple shooting) and the outputs of the
  // weighted nodes (sharing the step's work where the model can).
  auto weightedNode = [&](int k) { return p.wy[k].maxCoeff() > 0; };
  for (int k = 0; k < N; ++k) {
    if (k > 0 && weightedNode(k)) {
      model.stepWithOutput(guess.s[k], guess.u[k], m.next, m.A[k], m.B[k], m.ys[k], m.Jys[k]);
    } else {
      model.step(guess.s[k], guess.u[k], m.next, &m.A[k], &m.B[k]);
    }
    m.c[k] = m.next - guess.s[k + 1];
    if (!m.c[k].allFinite() || !m.A[k].allFinite() || !m.B[k].allFinite()) return OcpStatus::Failed;
  }
  if (weightedNode(N)) model.output(guess.s[N], m.ys[N], m.Jys[N]);

  // Condensing, forward: δs_k = Φ_k δx0 + e_k + Σ_{j<k} Γ_kj δu_j, and each node's weighted
  // output residual L_k (y_k + Jy_k δs_k − r_k) with L_k = √W_k, accumulated into
  // ½ δuᵀ H δu + (g0 + G δx0)ᵀ δu.
  m.T.setZero();
  m.T.leftCols(nx).setIdentity();
  m.H.setZero();
  m.G.setZero();
  m.g0.setZero();
  for (int k = 1; k <= N; ++k) {
    const int cols = nx + 1 + (k - 1) * nu;
    const VectorXd& w = p.wy[k];
    m.weighted.clear();
    for (int i = 0; i < ny; ++i)
      if (w[i] > 0) m.weighted.push_back(i);
    const int nw = static_cast<int>(m.weighted.size());
    VectorXd& rho = m.rho[k - 1];
    MatrixXd& X = m.X[k - 1];
    const VectorXd& y = m.ys[k];
    const MatrixXd& Jy = m.Jys[k];
    if (nw > 0) {
      if (!y.allFinite() || !Jy.allFinite()) return OcpStatus::Failed;
      m.M.resize(nw * nx);
      m.r.resize(nw);
      for (int a = 0; a < nw; ++a) {
        const int i = m.weighted[a];
        const double l = std::sqrt(w[i]);
        for (int j = 0; j < nx; ++j) m.M[j * nw + a] = l * Jy(i, j);
        m.r[a] = l * (y[i] - p.y_ref[k][i]);
      }
      X.resize(nw, nx);
      rho.resize(nw);
    } else {
      X.resize(0, nx);
      rho.resize(0);
    }
    // Fixed-size kernels for the paper's arm (5 reduced states; 4 or 2 weighted outputs).
    if (nx == 5 && nw == 4) condenseNode<5, 4>(m, k, cols, nw);
    else if (nx == 5 && nw == 2) condenseNode<5, 2>(m, k, cols, nw);
    else condenseNode<Eigen::Dynamic, Eigen::Dynamic>(m, k, cols, nw);
  }

  // Control terms: ½|u_k − ū_k|²_Wu and ½|u_k − u_{k−1}|²_WΔu (u_{−1} applied before).
  m.control_cost = 0;
  for (int k = 0; k < N; ++k) {
    const VectorXd& before = k == 0 ? p.u_prev : guess.u[k - 1];
    for (int i = 0; i < nu; ++i) {
      const double eu = guess.u[k][i] - p.u_ref[k][i], du = guess.u[k][i] - before[i];
      m.control_cost += 0.5 * (p.wu[i] * eu * eu + p.wdu[i] * du * du);
      const int a = k * nu + i;
      m.H(a, a) += p.wu[i] + p.wdu[i];
      m.g0[a] += p.wu[i] * eu + p.wdu[i] * du;
      if (k > 0) {
        const int b = (k - 1) * nu + i;
        m.H(b, b) += p.wdu[i];
        m.H(a, b) -= p.wdu[i];
        m.g0[b] -= p.wdu[i] * du;
      }
    }
  }
  m.H.triangularView<Eigen::StrictlyUpper>() = m.H.transpose();
  const QpStatus hs = m.qp.setHessian(m.H);
  if (hs != QpStatus::Solved) return hs == QpStatus::NonFinite ? OcpStatus::NonFinite : OcpStatus::Failed;
  m.prepared = true;
  return OcpStatus::Solved;
}

const OcpResult& RtiSolver::feedback(const OcpProblem& p, const VectorXd& x0, int max_qp_iterations) {
  Impl& m = *impl_;
  OcpResult& res = m.result;  // reused: its vectors keep their storage between calls
  res.status = OcpStatus::Failed;
  res.message.clear();
  res.cost = 0;
  res.iterations = 0;
  if (!m.prepared) {
    res.status = OcpStatus::Failed;
    res.message = "not prepared";
    return res;
  }
  const int N = m.N, nx = m.nx, nu = m.nu;
  if (x0.size() != nx || !x0.allFinite()) {
    res.status = OcpStatus::NonFinite;
    res.message = "non-finite initial state";
    return res;
  }
  m.dx0 = x0 - m.point.s[0];
  const VectorXd& dx0 = m.dx0;
  m.g.noalias() = m.G * dx0;
  m.g += m.g0;
  m.lo.resize(N * nu);
  m.hi.resize(N * nu);
  for (int k = 0; k < N; ++k) {
    m.lo.segment(k * nu, nu) = p.u_min - m.point.u[k];
    m.hi.segment(k * nu, nu) = p.u_max - m.point.u[k];
  }
  m.du.setZero(N * nu);
  const QpStatus qs = m.qp.solve(m.g, m.lo, m.hi, m.du, max_qp_iterations);
  res.iterations = 1;
  res.message = toString(qs);
  if (qs != QpStatus::Solved) {
    res.status = qs == QpStatus::NonFinite ? OcpStatus::NonFinite
                 : qs == QpStatus::IterationLimit ? OcpStatus::IterationLimit
                                                  : OcpStatus::Failed;
    return res;
  }
  // Expand: the linearised states along the step, s_k = s̄_k + δs_k.
  OcpIterate& it = res.solution;
  it.s.resize(N + 1);
  it.u.resize(N);
  m.ds = dx0;
  double step = m.du.cwiseAbs().maxCoeff();
  it.s[0] = m.point.s[0] + m.ds;
  for (int k = 0; k < N; ++k) {
    it.u[k] = m.point.u[k] + m.du.segment(k * nu, nu);
    m.next.noalias() = m.A[k] * m.ds;
    m.next.noalias() += m.B[k] * m.du.segment(k * nu, nu);
    m.ds = m.next + m.c[k];
    it.s[k + 1] = m.point.s[k + 1] + m.ds;
    step = std::max(step, m.ds.cwiseAbs().maxCoeff());
  }
  m.last_step = step;
  // The Gauss-Newton model's cost at the new iterate.
  m.Hdu.noalias() = m.H * m.du;
  double cost = m.control_cost + m.g.dot(m.du) + 0.5 * m.du.dot(m.Hdu);
  for (int k = 0; k < N; ++k)
    for (int a = 0; a < m.rho[k].size(); ++a) {
      const double e = m.rho[k][a] + m.X[k].row(a).dot(dx0);
      cost += 0.5 * e * e;
    }
  res.cost = cost;
  for (int k = 0; k <= N; ++k)
    if (!it.s[k].allFinite() || (k < N && !it.u[k].allFinite())) {
      res.status = OcpStatus::NonFinite;
      return res;
    }
  res.status = OcpStatus::Solved;
  return res;
}

namespace {

class SqpSolver : public OcpSolver {
 public:
  OcpResult solve(const OcpProblem& p, const OcpIterate& guess, const OcpBudget& budget) override {
    const auto start = Clock::now();
    OcpIterate current = guess;
    current.s[0] = p.x0;
    OcpResult res;
    res.status = OcpStatus::IterationLimit;
    int iterations = 0;
    while (iterations < budget.max_iterations) {
      const OcpStatus ps = rti_.prepare(p, current);
      if (ps != OcpStatus::Solved) {
        res.status = ps;
        res.message = "linearisation " + toString(ps);
        break;
      }
      const OcpResult& step = rti_.feedback(p, p.x0);
      ++iterations;
      if (step.status != OcpStatus::Solved) {
        res.status = step.status;
        res.message = step.message;
        break;
      }
      current = step.solution;
      res.cost = step.cost;
      // Converged when the full step is below the tolerance (relative to the iterate).
      double scale = 1.0;
      for (const auto& u : current.u) scale = std::max(scale, u.cwiseAbs().maxCoeff());
      if (rti_.lastStepNorm() <= budget.tolerance * scale) {
        res.status = OcpStatus::Solved;
        res.message = "converged";
        break;
      }
      if (budget.enforce_time &&
          std::chrono::duration<double, std::milli>(Clock::now() - start).count() > budget.max_time_ms) {
        res.status = OcpStatus::TimeLimit;
        res.message = "time limit";
        break;
      }
    }
    if (res.status == OcpStatus::IterationLimit) res.message = "iteration limit";
    res.solution = std::move(current);
    res.iterations = iterations;
    res.solve_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    return res;
  }

 private:
  RtiSolver rti_;
};

}  // namespace

std::unique_ptr<OcpSolver> makeSqpSolver() { return std::make_unique<SqpSolver>(); }

}  // namespace spacearm
