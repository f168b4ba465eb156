// Gauss-Newton SQP for the least-squares OCP: the real-time iteration's preparation and
// feedback phases, and SQP iterated to convergence. Each QP is solved by a Riccati
// recursion (linear in N) when no torque bound is active at its solution, else condensed
// onto the controls and solved by the dense box QP (or, with bounds on the torque steps,
// by the interior-point QP that also takes those).
#include <spacearm/box_qp.hpp>
#include <spacearm/ocp.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <utility>

namespace spacearm {

using Clock = std::chrono::steady_clock;

namespace {

/// A thread kept for the solver's life that runs one job at a time: a preparation hands
/// it a run of intervals each call, without the cost of starting a thread per call.
class JobThread {
 public:
  JobThread() : thread_([this] { loop(); }) {}
  ~JobThread() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    wake_.notify_one();
    thread_.join();
  }
  JobThread(const JobThread&) = delete;
  JobThread& operator=(const JobThread&) = delete;
  void start(std::function<void()> job) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      job_ = std::move(job);
      busy_ = true;
    }
    wake_.notify_one();
  }
  void wait() {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return !busy_; });
  }
  /// What the last job threw, thrown again on the caller's thread (after wait()).
  void rethrowIfFailed() {
    if (std::exception_ptr e = std::exchange(error_, nullptr)) std::rethrow_exception(e);
  }

 private:
  void loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      wake_.wait(lock, [this] { return quit_ || (busy_ && job_); });
      if (quit_) return;
      std::function<void()> job = std::move(job_);
      job_ = nullptr;
      lock.unlock();
      try {
        job();
      } catch (...) {
        error_ = std::current_exception();
      }
      lock.lock();
      busy_ = false;
      done_.notify_one();
    }
  }
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::function<void()> job_;
  std::exception_ptr error_;
  bool busy_ = false, quit_ = false;
  std::thread thread_;  ///< last: it starts once the rest is constructed
};

}  // namespace

struct RtiSolver::Impl {
  int N = 0, nx = 0, nu = 0, ny = 0;
  bool increments = false;          ///< W_Δu ≠ 0: the Riccati state carries u_{k−1}
  int nz = 0;                       ///< Riccati state size: nx, or nx + nu with increments
  std::vector<MatrixXd> A, B;       ///< ∂F/∂s_k, ∂F/∂u_k (N)
  std::vector<VectorXd> c;          ///< gaps F(s̄_k, ū_k) − s̄_{k+1} (N)
  std::vector<MatrixXd> Mw;         ///< √W_k Jy_k, weighted rows only (N + 1, index 0 unused)
  std::vector<VectorXd> rw;         ///< √W_k (y_k − r_k), likewise
  std::vector<VectorXd> eu, du;     ///< ū_k − u_ref,k and ū_k − ū_{k−1} (N)
  OcpIterate point;                 ///< the linearisation point
  std::vector<VectorXd> ys;         ///< outputs at the nodes (N + 1, index 0 unused)
  std::vector<MatrixXd> Jys;        ///< and their Jacobians
  // Riccati: δu_k = K_k δz_k + κ_k.
  std::vector<MatrixXd> K;
  std::vector<VectorXd> kappa;
  bool riccati_ok = false;
  // Condensed QP, built only when a bound is active (or the Riccati recursion fails).
  MatrixXd T, T_next;               ///< [Φ_k | e_k | Γ_k,0 … Γ_k,k−1]: δs_k in δx0, 1, δu
  MatrixXd H, G, Y;                 ///< QP data; a node's condensed output image
  VectorXd g0;
  bool condensed = false;
  BoxQp qp;
  IncrementBoundQp increment_qp;
  // Feedback.
  VectorXd g, lo, hi, dlo, dhi, dus, ds, dz, next, dx0, e;
  OcpResult result;
  std::vector<int> weighted;
  std::vector<std::unique_ptr<JobThread>> helpers;  ///< one per model in OcpProblem::more_models
  std::vector<VectorXd> nexts;                      ///< F(s̄_k, ū_k) (N)
  bool prepared = false;
  double last_step = 0;
  /// Levenberg-Marquardt term on every torque step, used only when the QP is not strictly
  /// convex without it (a torque direction no weighted output sees): it does not move the
  /// SQP's fixed point, where the step is zero.
  double levenberg = 0;
  static constexpr double kLevenbergRelative = 1e-9;

  void resize(int N_, int nx_, int nu_, int ny_, bool inc) {
    if (N_ == N && nx_ == nx && nu_ == nu && ny_ == ny && inc == increments) return;
    N = N_; nx = nx_; nu = nu_; ny = ny_; increments = inc;
    nz = nx + (increments ? nu : 0);
    A.assign(N, MatrixXd(nx, nx));
    B.assign(N, MatrixXd(nx, nu));
    c.assign(N, VectorXd(nx));
    Mw.assign(N + 1, MatrixXd());
    rw.assign(N + 1, VectorXd());
    eu.assign(N, VectorXd(nu));
    du.assign(N, VectorXd(nu));
    ys.assign(N + 1, VectorXd());
    Jys.assign(N + 1, MatrixXd());
    K.assign(N, MatrixXd(nu, nz));
    kappa.assign(N, VectorXd(nu));
    T.resize(nx, nx + 1 + N * nu);
    T_next.resize(nx, nx + 1 + N * nu);
    H.resize(N * nu, N * nu);
    G.resize(N * nu, nx);
    g0.resize(N * nu);
  }
};

RtiSolver::RtiSolver() : impl_(new Impl) {}
RtiSolver::~RtiSolver() = default;
double RtiSolver::lastStepNorm() const { return impl_->last_step; }

namespace {

using Impl = RtiSolver::Impl;

/// The Riccati recursion of the QP in δz_k = [δs_k (; δu_{k−1})] and δu_k, backward from
/// P_N = M_Nᵀ M_N, p_N = M_Nᵀ ρ_N:
///   H_uu = R + B̃ᵀ P B̃,  H_uz = S + B̃ᵀ P Ã,  h_u = r + B̃ᵀ (P c̃ + p),
///   K = −H_uu⁻¹ H_uz,   κ = −H_uu⁻¹ h_u,
///   P ← Q + Ãᵀ P Ã + H_uzᵀ K,  p ← q + Ãᵀ (P c̃ + p) + H_uzᵀ κ,
/// with Ã = [A 0; 0 0], B̃ = [B; I], c̃ = [c; 0] and, for W_Δu, the increment's terms in
/// Q (u_{k−1} block), S (cross) and R. Everything here is independent of x0.
template <int NX, int NU, int NZ>
bool riccatiSized(Impl& m, const OcpProblem& p) {
  using Eigen::Map;
  using Eigen::Matrix;
  using MatZZ = Matrix<double, NZ, NZ>;
  using MatZX = Matrix<double, NZ, NX>;
  using MatUZ = Matrix<double, NU, NZ>;
  using MatUU = Matrix<double, NU, NU>;
  using VecZ = Matrix<double, NZ, 1>;
  using VecU = Matrix<double, NU, 1>;
  const int N = m.N, nx = m.nx, nu = m.nu, nz = m.nz;
  MatZZ P = MatZZ::Zero(nz, nz), Pn(nz, nz);
  VecZ pv = VecZ::Zero(nz), Pc(nz), pn(nz);
  MatZX PA(nz, nx);
  MatUU Huu(nu, nu);
  MatUZ Huz(nu, nz);
  VecU hu(nu);
  auto addOutputCost = [&](int k, MatZZ& Pk, VecZ& pk) {
    const int nw = static_cast<int>(m.Mw[k].rows());
    if (nw == 0) return;
    Map<const Matrix<double, Eigen::Dynamic, NX>> M(m.Mw[k].data(), nw, nx);
    Pk.topLeftCorner(nx, nx).noalias() += M.transpose() * M;
    pk.head(nx).noalias() += M.transpose() * m.rw[k];
  };
  addOutputCost(N, P, pv);
  for (int k = N - 1; k >= 0; --k) {
    Map<const Matrix<double, NX, NX>> A(m.A[k].data(), nx, nx);
    Map<const Matrix<double, NX, NU>> B(m.B[k].data(), nx, nu);
    // P Ã, P c̃ + p: Ã = [A 0; 0 0] and c̃ = [c; 0] act through P's state columns only.
    PA.noalias() = P.leftCols(nx) * A;
    Pc.noalias() = P.leftCols(nx) * m.c[k];
    Pc += pv;
    Huu.noalias() = B.transpose() * (P.topLeftCorner(nx, nx) * B);
    Huz.setZero(nu, nz);
    Huz.leftCols(nx).noalias() = B.transpose() * PA.topRows(nx);
    hu.noalias() = B.transpose() * Pc.head(nx);
    if (m.increments) {
      // B̃ = [B; I]: the increment block of P couples δu_k with itself and the state.
      const auto Psp = P.topRightCorner(nx, nu);
      Huu.noalias() += B.transpose() * Psp;
      Huu.noalias() += Psp.transpose() * B;
      Huu += P.bottomRightCorner(nu, nu);
      Huz.leftCols(nx) += PA.bottomRows(nu);
      hu += Pc.tail(nu);
    }
    // Stage k's own terms: W_u and W_Δu on the torques.
    const VectorXd& wdu = p.incrementWeight(k);
    for (int i = 0; i < nu; ++i) {
      Huu(i, i) += p.wu[i] + wdu[i] + m.levenberg;
      hu[i] += p.wu[i] * m.eu[k][i] + wdu[i] * m.du[k][i];
      if (m.increments) Huz(i, nx + i) -= wdu[i];  // −W_Δu δu_{k−1}
    }
    const Eigen::LLT<MatUU> llt(Huu);
    if (llt.info() != Eigen::Success) return false;
    Map<MatUZ> K(m.K[k].data(), nu, nz);
    Map<VecU> kappa(m.kappa[k].data(), nu);
    K = -llt.solve(Huz);
    kappa = -llt.solve(hu);
    // P ← Q + Ãᵀ P Ã + H_uzᵀ K,   p ← q + Ãᵀ (P c̃ + p) + H_uzᵀ κ.
    Pn.setZero();
    Pn.topLeftCorner(nx, nx).noalias() = A.transpose() * PA.topRows(nx);
    Pn.noalias() += Huz.transpose() * K;
    pn.setZero();
    pn.head(nx).noalias() = A.transpose() * Pc.head(nx);
    pn.noalias() += Huz.transpose() * kappa;
    if (k > 0) addOutputCost(k, Pn, pn);
    if (m.increments)
      for (int i = 0; i < nu; ++i) {
        Pn(nx + i, nx + i) += wdu[i];
        pn[nx + i] -= wdu[i] * m.du[k][i];
      }
    P = Pn;
    pv = pn;
  }
  return P.allFinite() && pv.allFinite();
}

bool riccati(Impl& m, const OcpProblem& p) {
  // Fixed sizes for the paper's arm on the reduced model (5 states, 2 torques).
  if (m.nx == 5 && m.nu == 2 && !m.increments) return riccatiSized<5, 2, 5>(m, p);
  if (m.nx == 5 && m.nu == 2 && m.increments) return riccatiSized<5, 2, 7>(m, p);
  return riccatiSized<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>(m, p);
}

/// One node of the forward condensing: T_k = A_{k−1} T_{k−1} (+ gap, + B_{k−1} columns),
/// then the node's weighted output image Y = M T_k = [X | ρ | Z] accumulated into
/// H += Zᵀ Z, G += Zᵀ X, g0 += Zᵀ ρ. NX, NW fixed where known: the small products then
/// unroll (the blocked GEMM kernels lose at these sizes).
template <int NX, int NW>
void condenseNode(Impl& m, int k, int cols) {
  using Eigen::Dynamic;
  using Eigen::Map;
  using Eigen::Matrix;
  const int nx = m.nx, nu = m.nu, nw = static_cast<int>(m.Mw[k].rows());
  Map<const Matrix<double, NX, NX>> A(m.A[k - 1].data(), nx, nx);
  Map<Matrix<double, NX, Dynamic>> T(m.T.data(), nx, m.T.cols());
  Map<Matrix<double, NX, Dynamic>> Tn(m.T_next.data(), nx, m.T_next.cols());
  Tn.leftCols(cols).noalias() = A.lazyProduct(T.leftCols(cols));
  T.leftCols(cols) = Tn.leftCols(cols);
  T.col(nx) += m.c[k - 1];
  T.middleCols(cols, nu) = m.B[k - 1];
  if (nw == 0) return;
  const int ncols = cols + nu;
  Map<const Matrix<double, NW, NX>> M(m.Mw[k].data(), nw, nx);
  m.Y.resize(nw, ncols);
  Map<Matrix<double, NW, Dynamic>> Y(m.Y.data(), nw, ncols);
  Y.noalias() = M.lazyProduct(T.leftCols(ncols));
  Y.col(nx) += m.rw[k];
  const auto X = Y.leftCols(nx);
  const auto Z = Y.middleCols(nx + 1, k * nu);
  m.H.topLeftCorner(k * nu, k * nu).template triangularView<Eigen::Lower>() += Z.transpose().lazyProduct(Z);
  m.G.topRows(k * nu).noalias() += Z.transpose().lazyProduct(X);
  m.g0.head(k * nu).noalias() += Z.transpose() * Y.col(nx);
}

/// The condensed QP ½ δuᵀ H δu + (g0 + G δx0)ᵀ δu, factorised.
QpStatus condense(Impl& m, const OcpProblem& p) {
  const int N = m.N, nx = m.nx, nu = m.nu;
  m.T.setZero();
  m.T.leftCols(nx).setIdentity();
  m.H.setZero();
  m.G.setZero();
  m.g0.setZero();
  for (int k = 1; k <= N; ++k) {
    const int cols = nx + 1 + (k - 1) * nu, nw = static_cast<int>(m.Mw[k].rows());
    // Fixed-size kernels for the paper's arm (5 reduced states; 4 or 2 weighted outputs).
    if (nx == 5 && nw == 4) condenseNode<5, 4>(m, k, cols);
    else if (nx == 5 && nw == 2) condenseNode<5, 2>(m, k, cols);
    else condenseNode<Eigen::Dynamic, Eigen::Dynamic>(m, k, cols);
  }
  // Control terms: ½|u_k − ū_k|²_Wu and ½|u_k − u_{k−1}|²_WΔu (u_{−1} applied before).
  for (int k = 0; k < N; ++k) {
    const VectorXd& wdu = p.incrementWeight(k);
    for (int i = 0; i < nu; ++i) {
      const int a = k * nu + i;
      m.H(a, a) += p.wu[i] + wdu[i] + m.levenberg;
      m.g0[a] += p.wu[i] * m.eu[k][i] + wdu[i] * m.du[k][i];
      if (k > 0) {
        const int b = (k - 1) * nu + i;
        m.H(b, b) += wdu[i];
        m.H(a, b) -= wdu[i];
        m.g0[b] -= wdu[i] * m.du[k][i];
      }
    }
  }
  m.H.triangularView<Eigen::StrictlyUpper>() = m.H.transpose();
  m.condensed = true;
  return m.qp.setHessian(m.H);
}

OcpStatus fromQp(QpStatus s) {
  switch (s) {
    case QpStatus::Solved: return OcpStatus::Solved;
    case QpStatus::IterationLimit: return OcpStatus::IterationLimit;
    case QpStatus::NonFinite: return OcpStatus::NonFinite;
    default: return OcpStatus::Failed;
  }
}

}  // namespace

OcpStatus RtiSolver::prepare(const OcpProblem& p, const OcpIterate& guess) {
  Impl& m = *impl_;
  m.prepared = false;
  m.condensed = false;
  ShootingModel& model = *p.model;
  const int N = p.N, nx = model.nx(), nu = model.nu(), ny = model.ny();
  m.resize(N, nx, nu, ny, p.wdu.maxCoeff() > 0 || (p.wdu_first.size() > 0 && p.wdu_first.maxCoeff() > 0));
  m.point = guess;
  for (int k = 0; k <= N; ++k)
    if (!guess.s[k].allFinite() || (k < N && !guess.u[k].allFinite())) return OcpStatus::NonFinite;

  // Sensitivities of every interval, the gaps (multiple shooting) and the outputs of the
  // weighted nodes (sharing the step's work where the model can); with more models, a
  // contiguous run of intervals per thread, each writing only its own intervals' entries.
  auto weightedNode = [&](int k) { return p.wy[k].maxCoeff() > 0; };
  auto linearise = [&](ShootingModel& on, int begin, int end) {
    for (int k = begin; k < end; ++k) {
      if (k > 0 && weightedNode(k)) {
        on.stepWithOutput(guess.s[k], guess.u[k], m.nexts[k], m.A[k], m.B[k], m.ys[k], m.Jys[k]);
      } else {
        on.step(guess.s[k], guess.u[k], m.nexts[k], &m.A[k], &m.B[k]);
      }
    }
  };
  m.nexts.resize(N);
  const int threads = std::min<int>(N, 1 + static_cast<int>(p.more_models.size()));
  while (static_cast<int>(m.helpers.size()) < threads - 1) m.helpers.push_back(std::make_unique<JobThread>());
  auto first = [&](int t) { return t * N / threads; };
  for (int t = 1; t < threads; ++t)
    m.helpers[t - 1]->start([&, t] { linearise(*p.more_models[t - 1], first(t), first(t + 1)); });
  {
    // The helpers use what lives here: waited for even if this thread's share throws.
    struct Join {
      Impl& m;
      int helpers;
      ~Join() {
        for (int t = 0; t < helpers; ++t) m.helpers[t]->wait();
      }
    } join{m, threads - 1};
    linearise(model, 0, first(1));
  }
  for (int t = 1; t < threads; ++t) m.helpers[t - 1]->rethrowIfFailed();
  for (int k = 0; k < N; ++k) {
    m.c[k] = m.nexts[k] - guess.s[k + 1];
    if (!m.c[k].allFinite() || !m.A[k].allFinite() || !m.B[k].allFinite()) return OcpStatus::Failed;
  }
  if (weightedNode(N)) model.output(guess.s[N], m.ys[N], m.Jys[N]);

  // Each node's weighted output residual √W_k (y_k + Jy_k δs_k − r_k), weighted rows only.
  for (int k = 1; k <= N; ++k) {
    const VectorXd& w = p.wy[k];
    m.weighted.clear();
    for (int i = 0; i < ny; ++i)
      if (w[i] > 0) m.weighted.push_back(i);
    const int nw = static_cast<int>(m.weighted.size());
    m.Mw[k].resize(nw, nx);
    m.rw[k].resize(nw);
    if (nw == 0) continue;
    const VectorXd& y = m.ys[k];
    const MatrixXd& Jy = m.Jys[k];
    if (!y.allFinite() || !Jy.allFinite()) return OcpStatus::Failed;
    for (int a = 0; a < nw; ++a) {
      const int i = m.weighted[a];
      const double l = std::sqrt(w[i]);
      m.Mw[k].row(a) = l * Jy.row(i);
      m.rw[k][a] = l * (y[i] - p.y_ref[k][i]);
    }
  }
  m.levenberg = 0;
  for (int k = 0; k < N; ++k) {
    m.eu[k] = guess.u[k] - p.u_ref[k];
    m.du[k] = guess.u[k] - (k == 0 ? p.u_prev : guess.u[k - 1]);
  }

  m.riccati_ok = riccati(m, p);
  if (!m.riccati_ok) {
    // Not strictly convex: retry with the Levenberg-Marquardt term, scaled by the torques'
    // direct effect on the next node's weighted outputs, ‖M_{k+1} B_k‖².
    double scale = 0;
    for (int k = 0; k < N; ++k)
      if (m.Mw[k + 1].rows()) scale = std::max(scale, (m.Mw[k + 1] * m.B[k]).squaredNorm());
    m.levenberg = Impl::kLevenbergRelative * scale;
    m.riccati_ok = m.levenberg > 0 && riccati(m, p);
  }
  if (!m.riccati_ok) {
    const QpStatus hs = condense(m, p);
    if (hs != QpStatus::Solved) return hs == QpStatus::NonFinite ? OcpStatus::NonFinite : OcpStatus::Failed;
  }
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
  m.dus.resize(N * nu);
  res.iterations = 1;
  bool solved = false;
  if (m.riccati_ok) {
    // Forward sweep of the unconstrained solution; it is the QP's if no bound is crossed.
    m.dz.setZero(m.nz);
    m.dz.head(nx) = m.dx0;
    solved = true;
    for (int k = 0; k < N; ++k) {
      auto du = m.dus.segment(k * nu, nu);
      du.noalias() = m.K[k] * m.dz;
      du += m.kappa[k];
      for (int i = 0; i < nu; ++i) {
        const double u = m.point.u[k][i] + du[i];
        if (!(u >= p.u_min[i] && u <= p.u_max[i])) solved = false;
        if (p.hasIncrementBounds()) {
          const double before = k == 0 ? p.u_prev[i] : m.point.u[k - 1][i] + m.dus[(k - 1) * nu + i];
          if (!(std::abs(u - before) <= p.incrementBound(k)[i])) solved = false;
        }
      }
      if (!solved) break;
      m.next.noalias() = m.A[k] * m.dz.head(nx);
      m.next.noalias() += m.B[k] * du;
      m.dz.head(nx) = m.next + m.c[k];
      if (m.increments) m.dz.tail(nu) = du;
    }
    res.message = solved ? "riccati" : "riccati: a bound is active";
  }
  if (!solved) {
    if (!m.condensed) {
      const QpStatus hs = condense(m, p);
      if (hs != QpStatus::Solved) {
        res.status = fromQp(hs);
        res.message = "condensed qp " + toString(hs);
        return res;
      }
    }
    m.g.noalias() = m.G * m.dx0;
    m.g += m.g0;
    m.lo.resize(N * nu);
    m.hi.resize(N * nu);
    for (int k = 0; k < N; ++k) {
      m.lo.segment(k * nu, nu) = p.u_min - m.point.u[k];
      m.hi.segment(k * nu, nu) = p.u_max - m.point.u[k];
    }
    m.dus.setZero();
    QpStatus qs;
    if (p.hasIncrementBounds()) {
      // The first step's bound is a box around u_prev; the later ones bound differences.
      const VectorXd& b0 = p.incrementBound(0);
      m.lo.head(nu) = m.lo.head(nu).cwiseMax(p.u_prev - b0 - m.point.u[0]);
      m.hi.head(nu) = m.hi.head(nu).cwiseMin(p.u_prev + b0 - m.point.u[0]);
      m.dlo.resize((N - 1) * nu);
      m.dhi.resize((N - 1) * nu);
      for (int k = 1; k < N; ++k) {
        const VectorXd step = m.point.u[k] - m.point.u[k - 1];
        m.dlo.segment((k - 1) * nu, nu) = -p.incrementBound(k) - step;
        m.dhi.segment((k - 1) * nu, nu) = p.incrementBound(k) - step;
      }
      // Mostly only the first step's bound binds: the box QP without the later steps'
      // bounds is then the answer (a relaxation whose minimiser is feasible), at the cost of
      // an active-set solve instead of an interior-point one.
      qs = m.qp.solve(m.g, m.lo, m.hi, m.dus, max_qp_iterations);
      bool within = qs == QpStatus::Solved;
      for (int a = nu; within && a < N * nu; ++a) {
        const double d = m.dus[a] - m.dus[a - nu];
        within = d >= m.dlo[a - nu] && d <= m.dhi[a - nu];
      }
      if (within) {
        res.message = "box qp " + toString(qs);
      } else {
        m.dus.setZero();
        qs = m.increment_qp.solve(m.H, m.g, m.lo, m.hi, nu, m.dlo, m.dhi, m.dus, max_qp_iterations);
        res.message = "increment qp " + toString(qs);
      }
    } else {
      qs = m.qp.solve(m.g, m.lo, m.hi, m.dus, max_qp_iterations);
      res.message = "box qp " + toString(qs);
    }
    if (qs != QpStatus::Solved) {
      res.status = fromQp(qs);
      return res;
    }
  }
  // Expand: the linearised states along the step, s_k = s̄_k + δs_k, and the Gauss-Newton
  // model's cost there.
  OcpIterate& it = res.solution;
  it.s.resize(N + 1);
  it.u.resize(N);
  m.ds = m.dx0;
  double step = m.dus.cwiseAbs().maxCoeff(), cost = 0;
  it.s[0] = m.point.s[0] + m.ds;
  for (int k = 0; k < N; ++k) {
    const auto du = m.dus.segment(k * nu, nu);
    it.u[k] = m.point.u[k] + du;
    for (int i = 0; i < nu; ++i) {
      const double eu = m.eu[k][i] + du[i];
      const double inc = m.du[k][i] + du[i] - (k > 0 ? m.dus[(k - 1) * nu + i] : 0.0);
      cost += 0.5 * (p.incrementWeight(k)[i] * inc * inc + p.wu[i] * eu * eu);
    }
    m.next.noalias() = m.A[k] * m.ds;
    m.next.noalias() += m.B[k] * du;
    m.ds = m.next + m.c[k];
    it.s[k + 1] = m.point.s[k + 1] + m.ds;
    step = std::max(step, m.ds.cwiseAbs().maxCoeff());
    if (m.Mw[k + 1].rows()) {
      m.e.noalias() = m.Mw[k + 1] * m.ds;
      m.e += m.rw[k + 1];
      cost += 0.5 * m.e.squaredNorm();
    }
  }
  m.last_step = step;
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
      const OcpResult& step = rti_.feedback(p, p.x0, budget.max_qp_iterations);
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
