// The dense box QP, the condensed Gauss-Newton SQP and its real-time iteration, each
// against an independent truth: exhaustive active-set enumeration, closed forms, Ipopt on
// the same OCP, and the converged NMPC on the paper's scenario.
#include "test_support.hpp"

#include <spacearm/box_qp.hpp>
#include <spacearm/nmpc.hpp>
#include <spacearm/ocp.hpp>
#include <spacearm/reduced_model.hpp>
#include <spacearm/simulation.hpp>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>

using namespace spacearm;
using namespace spacearm::test;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
/// Ipopt as the reference solution. At tol = 1e-10 it stops up to 1.4e-5 away from the
/// optimum on a few of these problems (3 of the 1000 random OCPs, and the paper's OCP with
/// active torque limits): its first-order residual there is ~5e-7, against ~1e-12 for the
/// QP solution, and tightening tol moves it onto the QP solution. At 1e-12 it is within
/// 2e-7 everywhere here.
constexpr double kIpoptTolerance = 1e-12;

double maxAbs(const std::vector<VectorXd>& v) {
  double m = 0;
  for (const auto& x : v) m = std::max(m, x.cwiseAbs().maxCoeff());
  return m;
}

double maxDifference(const std::vector<VectorXd>& a, const std::vector<VectorXd>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0;
  for (size_t k = 0; k < std::min(a.size(), b.size()); ++k) m = std::max(m, (a[k] - b[k]).cwiseAbs().maxCoeff());
  return m;
}

bool allFinite(const OcpIterate& it) {
  for (const auto& s : it.s)
    if (!s.allFinite()) return false;
  for (const auto& u : it.u)
    if (!u.allFinite()) return false;
  return true;
}

/// s_{k+1} = A s_k + B u_k, y = C s: the OCP is then a convex QP, and one Gauss-Newton
/// step from any point is its exact solution.
class LinearModel : public ShootingModel {
 public:
  LinearModel(MatrixXd A, MatrixXd B, MatrixXd C) : A_(std::move(A)), B_(std::move(B)), C_(std::move(C)) {}
  int nx() const override { return static_cast<int>(A_.rows()); }
  int nu() const override { return static_cast<int>(B_.cols()); }
  int ny() const override { return static_cast<int>(C_.rows()); }
  void step(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd* Fx, MatrixXd* Fu) override {
    next = A_ * x + B_ * u;
    if (Fx) *Fx = A_;
    if (Fu) *Fu = B_;
  }
  void output(const VectorXd& x, VectorXd& y, MatrixXd& Jy) override {
    y = C_ * x;
    Jy = C_;
  }
  const MatrixXd& A() const { return A_; }
  const MatrixXd& B() const { return B_; }
  const MatrixXd& C() const { return C_; }

 private:
  MatrixXd A_, B_, C_;
};

/// A model that turns non-finite on request: in its step's value, its Jacobians or its
/// outputs, to see that nothing non-finite gets out of the solvers.
class FaultyModel : public ShootingModel {
 public:
  enum class Fault { None, StepJacobian, StepValue, OutputJacobian };
  explicit FaultyModel(ShootingModel& inner) : inner_(inner) {}
  Fault fault = Fault::None;
  int nx() const override { return inner_.nx(); }
  int nu() const override { return inner_.nu(); }
  int ny() const override { return inner_.ny(); }
  void step(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd* Fx, MatrixXd* Fu) override {
    inner_.step(x, u, next, Fx, Fu);
    if (fault == Fault::StepValue) next[0] = kNaN;
    if (fault == Fault::StepJacobian && Fx) (*Fx)(0, 0) = kNaN;
  }
  void output(const VectorXd& x, VectorXd& y, MatrixXd& Jy) override {
    inner_.output(x, y, Jy);
    if (fault == Fault::OutputJacobian) Jy(0, 0) = kNaN;
  }

 private:
  ShootingModel& inner_;
};

/// A random linear OCP: a model and a problem that points at it.
struct RandomOcp {
  std::unique_ptr<LinearModel> model;
  OcpProblem p;
};

RandomOcp randomLinearOcp(unsigned seed) {
  std::mt19937 g(seed);
  auto uni = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(g); };
  auto pick = [&](int a, int b) { return std::uniform_int_distribution<int>(a, b)(g); };
  auto matrix = [&](int r, int c) {
    MatrixXd M(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) M(i, j) = uni(-1, 1);
    return M;
  };
  auto vector = [&](int n, double s) { return VectorXd(matrix(n, 1).col(0) * s); };
  const int nx = pick(3, 5), nu = pick(1, 3), ny = pick(1, 3), N = pick(3, 12);
  // Stable-ish: the spectral radius drawn in [0.6, 1.05].
  MatrixXd A = matrix(nx, nx);
  const double radius = Eigen::EigenSolver<MatrixXd>(A, false).eigenvalues().cwiseAbs().maxCoeff();
  A *= uni(0.6, 1.05) / std::max(radius, 1e-3);
  RandomOcp r;
  r.model = std::make_unique<LinearModel>(A, matrix(nx, nu), matrix(ny, nx));
  OcpProblem& p = r.p;
  p.model = r.model.get();
  p.N = N;
  p.x0 = vector(nx, 1.0);
  p.y_ref.assign(N + 1, VectorXd::Zero(ny));
  p.wy.assign(N + 1, VectorXd::Zero(ny));
  for (int k = 1; k <= N; ++k) {
    p.y_ref[k] = vector(ny, 1.0);
    for (int i = 0; i < ny; ++i) p.wy[k][i] = uni(0, 1) < 0.2 ? 0.0 : uni(0.5, 10.0);  // some outputs unweighted
  }
  p.wy[N] *= uni(1.0, 5.0);  // terminal factor
  // wu > 0 keeps the condensed Hessian positive definite whatever ny.
  p.wu.resize(nu);
  p.wdu.setZero(nu);
  for (int i = 0; i < nu; ++i) p.wu[i] = uni(1e-3, 0.1);
  if (uni(0, 1) < 0.5)
    for (int i = 0; i < nu; ++i) p.wdu[i] = uni(0.0, 0.5);
  // A heavier weight on the applied torque's own step (a rate weight re-planned faster
  // than the intervals last), with or without the others.
  if (uni(0, 1) < 0.3) {
    p.wdu_first.resize(nu);
    for (int i = 0; i < nu; ++i) p.wdu_first[i] = uni(0.0, 20.0);
  }
  const bool with_plan = uni(0, 1) < 0.5;
  p.u_ref.assign(N, VectorXd::Zero(nu));
  if (with_plan)
    for (auto& u : p.u_ref) u = vector(nu, 0.5);
  p.u_prev = vector(nu, 0.5);
  p.u_min = VectorXd::Constant(nu, -kInf);
  p.u_max = VectorXd::Constant(nu, kInf);
  return r;
}

/// A guess with every state and control zero (the states need not satisfy the dynamics).
OcpIterate zeroIterate(const OcpProblem& p) {
  OcpIterate it;
  it.s.assign(p.N + 1, VectorXd::Zero(p.model->nx()));
  it.u.assign(p.N, VectorXd::Zero(p.model->nu()));
  return it;
}

/// The linear OCP condensed onto the controls by hand, in batch form (s_k = A^k x0 +
/// Σ_j A^(k−1−j) B u_j), independent of the solver's recursive condensing:
/// ½ uᵀ H u + gᵀ u + const.
struct DenseQp {
  MatrixXd H;
  VectorXd g;
};

DenseQp condenseByHand(const LinearModel& model, const OcpProblem& p) {
  const int N = p.N, nx = model.nx(), nu = model.nu(), n = N * nu;
  DenseQp qp{MatrixXd::Zero(n, n), VectorXd::Zero(n)};
  MatrixXd S = MatrixXd::Zero(nx, n);  // ∂s_k/∂u
  VectorXd f = p.x0;                   // s_k at u = 0
  for (int k = 1; k <= N; ++k) {
    S = model.A() * S;
    S.middleCols((k - 1) * nu, nu) += model.B();
    f = model.A() * f;
    const MatrixXd CS = model.C() * S;
    qp.H += CS.transpose() * p.wy[k].asDiagonal() * CS;
    qp.g += CS.transpose() * p.wy[k].asDiagonal() * (model.C() * f - p.y_ref[k]);
  }
  // Torque terms; the increments as D u − d with (D u)_k = u_k − u_{k−1} and d_0 = u_prev.
  MatrixXd D = MatrixXd::Identity(n, n);
  for (int k = 1; k < N; ++k) D.block(k * nu, (k - 1) * nu, nu, nu) = -MatrixXd::Identity(nu, nu);
  VectorXd d = VectorXd::Zero(n), wu(n), wdu(n), uref(n);
  d.head(nu) = p.u_prev;
  for (int k = 0; k < N; ++k) {
    wu.segment(k * nu, nu) = p.wu;
    wdu.segment(k * nu, nu) = p.incrementWeight(k);
    uref.segment(k * nu, nu) = p.u_ref[k];
  }
  qp.H += MatrixXd(wu.asDiagonal()) + D.transpose() * wdu.asDiagonal() * D;
  qp.g += -wu.cwiseProduct(uref) - D.transpose() * wdu.cwiseProduct(d);
  return qp;
}

/// |u − clip(u − (H u + g))|∞ relative to the gradient's scale: zero exactly at the
/// minimiser of a convex box QP.
double relativeKkt(const DenseQp& qp, const VectorXd& u, const VectorXd& lo, const VectorXd& hi) {
  const VectorXd grad = qp.H * u + qp.g;
  const double scale = 1.0 + qp.H.cwiseAbs().maxCoeff() * u.cwiseAbs().maxCoeff() + qp.g.cwiseAbs().maxCoeff();
  return (u - (u - grad).cwiseMax(lo).cwiseMin(hi)).cwiseAbs().maxCoeff() / scale;
}

VectorXd stack(const std::vector<VectorXd>& v) {
  VectorXd out(v.size() * v.at(0).size());
  for (size_t k = 0; k < v.size(); ++k) out.segment(k * v[0].size(), v[0].size()) = v[k];
  return out;
}

/// One Gauss-Newton step of the real-time iteration from `guess`.
OcpResult rtiStep(RtiSolver& rti, const OcpProblem& p, const OcpIterate& guess) {
  const OcpStatus ps = rti.prepare(p, guess);
  if (ps != OcpStatus::Solved) {
    OcpResult r;
    r.status = ps;
    r.message = "prepare " + toString(ps);
    return r;
  }
  return rti.feedback(p, p.x0);
}

/// The minimiser of a strictly convex box QP by enumerating all 3^m active sets: of the
/// subspace minimisers that are feasible, the one of least objective (no multiplier signs
/// to judge with a tolerance).
VectorXd enumerateBoxQp(const MatrixXd& H, const VectorXd& g, const VectorXd& lo, const VectorXd& hi) {
  const int m = static_cast<int>(g.size());
  int patterns = 1;
  for (int i = 0; i < m; ++i) patterns *= 3;
  VectorXd best;
  double best_f = kInf;
  for (int code = 0; code < patterns; ++code) {
    std::vector<int> state(m), free;
    VectorXd z = VectorXd::Zero(m);
    for (int i = 0, c = code; i < m; ++i, c /= 3) {
      state[i] = c % 3 - 1;  // −1 lower, 0 free, +1 upper
      if (state[i] < 0) z[i] = lo[i];
      else if (state[i] > 0) z[i] = hi[i];
      else free.push_back(i);
    }
    const int nf = static_cast<int>(free.size());
    if (nf > 0) {
      MatrixXd Hff(nf, nf);
      VectorXd rhs(nf);
      for (int a = 0; a < nf; ++a) {
        rhs[a] = -g[free[a]];
        for (int j = 0; j < m; ++j)
          if (state[j] != 0) rhs[a] -= H(free[a], j) * z[j];
        for (int b = 0; b < nf; ++b) Hff(a, b) = H(free[a], free[b]);
      }
      const VectorXd zf = Hff.ldlt().solve(rhs);
      for (int a = 0; a < nf; ++a) z[free[a]] = zf[a];
    }
    bool feasible = true;
    for (int i = 0; i < m; ++i) feasible = feasible && z[i] >= lo[i] - 1e-12 && z[i] <= hi[i] + 1e-12;
    if (!feasible) continue;
    const double f = 0.5 * z.dot(H * z) + g.dot(z);
    if (f < best_f) {
      best_f = f;
      best = z;
    }
  }
  return best;
}

MatrixXd randomSpd(int m, std::mt19937& gen, double condition) {
  std::uniform_real_distribution<double> u(-1, 1);
  MatrixXd R(m, m);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) R(i, j) = u(gen);
  const Eigen::HouseholderQR<MatrixXd> qr(R);
  const MatrixXd Q = qr.householderQ();
  VectorXd d(m);
  for (int i = 0; i < m; ++i) d[i] = std::pow(condition, m > 1 ? double(i) / (m - 1) : 0.0);
  MatrixXd H = Q * d.asDiagonal() * Q.transpose();
  return 0.5 * (H + H.transpose());
}

Scenario paperSquare() { return loadScenario(sourcePath("resources/scenarios/paper_square.json")); }

/// The paper's square with RTI re-planning every 2 ms (N = 40), the torque acting one period
/// late, over the start and the first corner.
Scenario replanningEvery2ms() {
  Scenario s = paperSquare();
  s.controller.nmpc.solver.method = "rti";
  s.controller.nmpc.intervals = 40;
  s.simulation.control_period = 0.002;
  s.simulation.delay = "one_period";
  s.simulation.duration = 5.5;
  return s;
}

NmpcSettings converged(NmpcSettings c, const std::string& method) {
  c.solver.method = method;
  c.solver.tolerance = 1e-10;
  c.solver.max_iterations = 200;
  c.solver.max_time_ms = 1e4;
  return c;
}

/// Two NMPCs on the same measurements: Ipopt drives the plant, SQP is asked the same
/// question at every instant; the differences of their answers are recorded.
class IpoptAndSqp : public Controller {
 public:
  explicit IpoptAndSqp(const Scenario& s)
      : ipopt_(s.system, converged(s.controller.nmpc, "ipopt")), sqp_(s.system, converged(s.controller.nmpc, "sqp")) {}
  std::string name() const override { return "ipopt_and_sqp"; }
  ControlOutput compute(const ControlInput& in) override {
    const ControlOutput a = ipopt_.compute(in);
    const ControlOutput b = sqp_.compute(in);
    EXPECT_EQ(a.status, ControlStatus::Ok) << "t=" << in.t << " " << a.message;
    EXPECT_EQ(b.status, ControlStatus::Ok) << "t=" << in.t << " " << b.message;
    const double scale = std::max(1.0, maxAbs(ipopt_.lastSolution().u));
    first_torque.push_back((a.torque - b.torque).cwiseAbs().maxCoeff() / scale);
    plan.push_back(maxDifference(ipopt_.lastSolution().u, sqp_.lastSolution().u) / scale);
    return a;
  }
  std::vector<double> first_torque, plan;  ///< per instant, relative to the torque scale

 private:
  NmpcController ipopt_, sqp_;
};

/// The paper's OCP at the initial state on the reduced model, as NmpcController builds it
/// (same weights, outputs about the centre of mass), but with a constant end-effector
/// target `offset` from the start.
struct ConstantTargetOcp {
  Scenario s = paperSquare();
  ReducedShootingModel model{s.system, s.controller.nmpc.horizon / s.controller.nmpc.intervals, s.controller.nmpc.solver.substeps};
  OcpProblem p;
  explicit ConstantTargetOcp(const Vector2d& offset) {
    const int N = s.controller.nmpc.intervals, n = s.system.joints(), ny = model.ny();
    const NmpcWeights& W = s.controller.nmpc.weights;
    model.setAngularMomentum(conservedMomenta(s.system, s.initial).angular);
    p.model = &model;
    p.N = N;
    p.x0 = reducedState(s.initial);
    const Vector2d target = endEffectorAboutCentreOfMass(model.barycentric(), p.x0) + offset;
    p.y_ref.assign(N + 1, VectorXd::Zero(ny));
    p.wy.assign(N + 1, VectorXd::Zero(ny));
    for (int k = 1; k <= N; ++k) {
      const double factor = k == N ? W.terminal : 1.0;
      p.y_ref[k].head<2>() = target;  // at rest there: zero velocity, the rest unweighted
      p.wy[k].head<2>() = W.ee_position * factor;
      p.wy[k].segment<2>(2) = W.ee_velocity * factor;
      p.wy[k][4] = W.base_attitude * factor;
      p.wy[k][5] = W.base_rate * factor;
      p.wy[k].segment(6, n).setConstant(W.joint_rates * factor);
    }
    p.wu = VectorXd::Constant(n, W.torques);
    p.wdu = VectorXd::Constant(n, W.torque_increments);
    p.u_ref.assign(N, VectorXd::Zero(n));
    p.u_prev = VectorXd::Zero(n);
    p.u_max = s.system.torque_limit;
    p.u_min = -s.system.torque_limit;
  }
};

/// A reference that turns non-finite on request (a corrupted trajectory upload, say).
class SwitchableReference : public Reference {
 public:
  explicit SwitchableReference(const Reference& inner) : inner_(inner) {}
  bool broken = false;
  ReferencePoint at(double t) const override {
    ReferencePoint r = inner_.at(t);
    if (broken) r.p = Vector2d(kNaN, kNaN);
    return r;
  }
  double duration() const override { return inner_.duration(); }

 private:
  const Reference& inner_;
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

/// timeseries.csv without the columns that measure the machine rather than the run.
std::vector<std::string> csvWithoutTimings(const std::string& csv) {
  std::stringstream ss(csv);
  std::string line;
  std::vector<std::string> rows;
  std::vector<bool> keep;
  while (std::getline(ss, line)) {
    const auto cells = split(line);
    if (keep.empty()) {
      for (const auto& c : cells) keep.push_back(c != "ctrl_ms" && c != "ctrl_prep_ms" && c != "ctrl_feedback_ms");
      EXPECT_EQ(std::count(keep.begin(), keep.end(), false), 3) << "timing columns not found in " << line;
    }
    EXPECT_EQ(cells.size(), keep.size()) << line;
    std::string row;
    for (size_t i = 0; i < cells.size() && i < keep.size(); ++i)
      if (keep[i]) row += cells[i] + ",";
    rows.push_back(row);
  }
  return rows;
}

/// The iterate whose states the model propagates from x0 under the controls u.
OcpIterate simulateControls(const OcpProblem& p, const std::vector<VectorXd>& u) {
  OcpIterate it;
  it.s.assign(p.N + 1, p.x0);
  it.u = u;
  VectorXd next;
  for (int k = 0; k < p.N; ++k) {
    p.model->step(it.s[k], u[k], next, nullptr, nullptr);
    it.s[k + 1] = next;
  }
  return it;
}
double reducedObjective(const OcpProblem& p, const std::vector<VectorXd>& u) {
  return ocp::objective(p, ocp::pack(simulateControls(p, u), p.model->nx(), p.model->nu()));
}
/// First-order optimality of the controls alone, independent of any solver: the states
/// simulated from them, the gradient by central differences, |u − clip(u − ∇J)|∞.
double kktResidual(const OcpProblem& p, const std::vector<VectorXd>& u) {
  double worst = 0;
  const double h = 1e-6;
  for (int k = 0; k < p.N; ++k)
    for (int i = 0; i < p.model->nu(); ++i) {
      auto up = u, um = u;
      up[k][i] += h;
      um[k][i] -= h;
      const double g = (reducedObjective(p, up) - reducedObjective(p, um)) / (2 * h);
      const double proj = std::clamp(u[k][i] - g, p.u_min[i], p.u_max[i]);
      worst = std::max(worst, std::abs(u[k][i] - proj));
    }
  return worst;
}

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

// ---------------------------------------------------------------------------------------
// 1. The box QP inside the real-time iteration against Ipopt on random linear OCPs.

TEST(BoxQp, RtiOnRandomLinearOcpsEqualsIpopt) {
  const auto t0 = std::chrono::steady_clock::now();
  const int cases = 1000;
  auto ipopt = makeIpoptSolver();
  RtiSolver rti;  // one solver for all sizes: its buffers must follow the problem's
  int with_active = 0, active_bounds = 0, variables = 0;
  double worst_u = 0, worst_s = 0, worst_kkt = 0;
  for (int c = 0; c < cases; ++c) {
    RandomOcp r = randomLinearOcp(9000 + c);
    OcpProblem& p = r.p;
    const int nu = p.model->nu();
    // Bounds at a random fraction (10 % to 130 %) of the unconstrained torques' range, so
    // most cases have active bounds and a few none.
    const OcpResult free = rtiStep(rti, p, zeroIterate(p));
    ASSERT_EQ(free.status, OcpStatus::Solved) << "case " << c << ": " << free.message;
    std::mt19937 g(c);
    std::uniform_real_distribution<double> frac(0.1, 1.3);
    for (int i = 0; i < nu; ++i) {
      double range = 1e-3;
      for (const auto& u : free.solution.u) range = std::max(range, std::abs(u[i]));
      p.u_max[i] = frac(g) * range;
      p.u_min[i] = -frac(g) * range;
    }

    const OcpResult a = rtiStep(rti, p, zeroIterate(p));
    ASSERT_EQ(a.status, OcpStatus::Solved) << "case " << c << ": " << a.message;
    const OcpResult b = ipopt->solve(p, zeroIterate(p), OcpBudget{200, 1e4, kIpoptTolerance});
    ASSERT_EQ(b.status, OcpStatus::Solved) << "case " << c << ": " << b.message;

    const double scale = std::max(1.0, maxAbs(b.solution.u));
    const double du = maxDifference(a.solution.u, b.solution.u) / scale;
    const double ds = maxDifference(a.solution.s, b.solution.s) / std::max(1.0, maxAbs(b.solution.s));
    worst_u = std::max(worst_u, du);
    worst_s = std::max(worst_s, ds);
    EXPECT_LT(du, 1e-6) << "case " << c;
    EXPECT_LT(ds, 1e-6) << "case " << c;
    // And, independently of Ipopt's accuracy, optimal for the QP condensed by hand.
    const DenseQp dense = condenseByHand(*r.model, p);
    const int n = p.N * nu;
    VectorXd lo(n), hi(n);
    for (int k = 0; k < p.N; ++k) {
      lo.segment(k * nu, nu) = p.u_min;
      hi.segment(k * nu, nu) = p.u_max;
    }
    const double kkt = relativeKkt(dense, stack(a.solution.u), lo, hi);
    worst_kkt = std::max(worst_kkt, kkt);
    EXPECT_LT(kkt, 1e-12) << "case " << c;
    int active = 0;
    for (int k = 0; k < p.N; ++k)
      for (int i = 0; i < nu; ++i) {
        EXPECT_GE(a.solution.u[k][i], p.u_min[i]) << "case " << c;
        EXPECT_LE(a.solution.u[k][i], p.u_max[i]) << "case " << c;
        const double tol = 1e-7 * scale;
        active += b.solution.u[k][i] <= p.u_min[i] + tol || b.solution.u[k][i] >= p.u_max[i] - tol;
      }
    with_active += active > 0;
    active_bounds += active;
    variables += p.N * nu;
  }
  std::cout << "[ box qp  ] " << cases << " OCPs, " << with_active << " with active bounds, " << active_bounds << " of "
            << variables << " torques at a bound; worst |du| " << worst_u << ", |ds| " << worst_s
            << " (relative), KKT residual " << worst_kkt << ", "
            << secondsSince(t0) << " s\n";
  EXPECT_GT(with_active, cases / 2);         // the bounds matter in most cases
  EXPECT_GT(active_bounds, variables / 10);  // and many of them bind
  EXPECT_LT(with_active, cases);             // and the unconstrained path is covered too
}

// ---------------------------------------------------------------------------------------
// 2. The box QP's own contract.

TEST(BoxQp, FailuresAreReportedAndLeaveTheSolutionUnchanged) {
  BoxQp qp;
  const Eigen::Matrix2d H = (Eigen::Matrix2d() << 2, 0.5, 0.5, 1).finished();
  const Eigen::Vector2d g(1, -2), lo(-1, -1), hi(1, 1), marker(7.5, -3.25);
  ASSERT_EQ(qp.setHessian(H), QpStatus::Solved);
  auto expectUnchanged = [&](QpStatus st, QpStatus expected, const VectorXd& z, const char* what) {
    EXPECT_EQ(st, expected) << what << ": " << toString(st);
    EXPECT_EQ(z, VectorXd(marker)) << what;
  };
  VectorXd z = marker;
  expectUnchanged(qp.solve(g, lo, Eigen::Vector2d(1, -1.5), z), QpStatus::Infeasible, z, "lo > hi");
  expectUnchanged(qp.solve(Eigen::Vector2d(kNaN, 0), lo, hi, z), QpStatus::NonFinite, z, "NaN in g");
  expectUnchanged(qp.solve(Eigen::Vector2d(kInf, 0), lo, hi, z), QpStatus::NonFinite, z, "inf in g");
  expectUnchanged(qp.solve(g, Eigen::Vector2d(-1, kNaN), hi, z), QpStatus::NonFinite, z, "NaN in lo");
  expectUnchanged(qp.solve(g, lo, Eigen::Vector2d(kNaN, 1), z), QpStatus::NonFinite, z, "NaN in hi");
  // The iteration limit: this QP needs at least one active-set change.
  expectUnchanged(qp.solve(Eigen::Vector2d(-10, 10), lo, hi, z, 0), QpStatus::IterationLimit, z, "iteration limit");
  // Still usable after the failures.
  ASSERT_EQ(qp.solve(g, lo, hi, z), QpStatus::Solved);
  EXPECT_TRUE(z.allFinite());

  // An indefinite Hessian, a semi-definite one and a NaN one are refused, and so is every
  // solve until a good Hessian comes.
  const Eigen::Matrix2d indefinite = (Eigen::Matrix2d() << 1, 2, 2, 1).finished();
  const Eigen::Matrix2d singular = (Eigen::Matrix2d() << 1, 1, 1, 1).finished();
  Eigen::Matrix2d nan_h = H;
  nan_h(1, 0) = nan_h(0, 1) = kNaN;
  for (const auto& [bad, expected] : {std::make_pair(indefinite, QpStatus::NotConvex),
                                      std::make_pair(singular, QpStatus::NotConvex),
                                      std::make_pair(nan_h, QpStatus::NonFinite)}) {
    EXPECT_EQ(qp.setHessian(bad), expected);
    z = marker;
    const QpStatus st = qp.solve(g, lo, hi, z);
    // Without a valid factorisation solve refuses too (it says NotConvex after a NaN one).
    EXPECT_TRUE(st == QpStatus::NotConvex || st == QpStatus::NonFinite) << toString(st);
    EXPECT_EQ(z, VectorXd(marker));
  }
  EXPECT_EQ(qp.setHessian(MatrixXd::Identity(2, 3)), QpStatus::NotConvex);  // not square
  ASSERT_EQ(qp.setHessian(H), QpStatus::Solved);
  EXPECT_EQ(qp.solve(g, lo, hi, z), QpStatus::Solved);
}

TEST(BoxQp, DiagonalHessianGivesTheClippedNewtonPoint) {
  // Separable: each coordinate's minimiser is −g_i/h_i clipped to its interval.
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> u(-2, 2), pos(0.1, 10);
  BoxQp qp;
  for (int rep = 0; rep < 50; ++rep) {
    const int m = 1 + rep % 9;
    VectorXd h(m), g(m), lo(m), hi(m);
    for (int i = 0; i < m; ++i) {
      h[i] = pos(gen);
      g[i] = 3 * u(gen);
      lo[i] = -std::abs(u(gen));
      hi[i] = std::abs(u(gen));
    }
    if (rep % 5 == 0) lo[0] = -kInf;  // one-sided bounds are allowed
    ASSERT_EQ(qp.setHessian(MatrixXd(h.asDiagonal())), QpStatus::Solved);
    VectorXd z;
    ASSERT_EQ(qp.solve(g, lo, hi, z), QpStatus::Solved);
    const VectorXd expected = (-g.cwiseQuotient(h)).cwiseMax(lo).cwiseMin(hi);
    EXPECT_LT((z - expected).cwiseAbs().maxCoeff(), 1e-14) << "rep " << rep;
    for (int i = 0; i < m; ++i) {
      const int side = expected[i] == lo[i] ? -1 : expected[i] == hi[i] ? 1 : 0;
      EXPECT_EQ(qp.activeSet()[i], side) << "rep " << rep << " i " << i;
    }
  }
}

TEST(BoxQp, CornerOptimumOppositeTheClippedStart) {
  // Unconstrained minimiser (3, −1), clipped to the box [−½, ½]² it is the corner (½, −½);
  // with x1 = ½ the best x2 is 1.25 > ½, so the optimum is the other corner (½, ½), where
  // ∇ = H z + g = (−1.15, −0.75) ≤ 0 holds both upper bounds.
  const Eigen::Matrix2d H = (Eigen::Matrix2d() << 1, 0.9, 0.9, 1).finished();
  const Eigen::Vector2d g = -H * Eigen::Vector2d(3, -1);
  const Eigen::Vector2d lo(-0.5, -0.5), hi(0.5, 0.5);
  BoxQp qp;
  ASSERT_EQ(qp.setHessian(H), QpStatus::Solved);
  VectorXd z;
  ASSERT_EQ(qp.solve(g, lo, hi, z), QpStatus::Solved);
  EXPECT_LT((z - Eigen::Vector2d(0.5, 0.5)).norm(), 1e-15) << z.transpose();
  EXPECT_EQ(qp.activeSet(), (std::vector<int>{1, 1}));
  EXPECT_GE(qp.iterations(), 1);
  // No point of a fine grid over the box does better.
  const double f = 0.5 * z.dot(H * z) + g.dot(z);
  for (double a = -0.5; a <= 0.5; a += 0.01)
    for (double b = -0.5; b <= 0.5; b += 0.01) {
      const Eigen::Vector2d y(a, b);
      EXPECT_GE(0.5 * y.dot(H * y) + g.dot(y), f - 1e-12);
    }
}

TEST(BoxQp, EqualsExhaustiveActiveSetEnumeration) {
  // Small dense QPs (m ≤ 7) of random conditioning up to 1e6, against trying every active set.
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> u(-1, 1), logc(0, 6);
  BoxQp qp;
  int constrained = 0;
  for (int rep = 0; rep < 300; ++rep) {
    const int m = 1 + rep % 7;
    const MatrixXd H = randomSpd(m, gen, std::pow(10.0, logc(gen)));
    VectorXd g(m), lo(m), hi(m);
    for (int i = 0; i < m; ++i) {
      g[i] = 3 * u(gen);
      lo[i] = -0.1 - std::abs(u(gen));
      hi[i] = 0.1 + std::abs(u(gen));
    }
    if (rep % 4 == 0) lo[m - 1] = hi[m - 1];  // a fixed variable
    ASSERT_EQ(qp.setHessian(H), QpStatus::Solved);
    VectorXd z;
    ASSERT_EQ(qp.solve(g, lo, hi, z), QpStatus::Solved) << "rep " << rep;
    const VectorXd expected = enumerateBoxQp(H, g, lo, hi);
    ASSERT_EQ(expected.size(), m);
    const double scale = 1.0 + expected.cwiseAbs().maxCoeff();
    // The objectives agree to their rounding, whose bound is ε |z|ᵀ|H||z| + ε |g|ᵀ|z| (H's
    // entries reach 1e6 at that conditioning, even where zᵀHz is small); the points as the
    // conditioning allows.
    const double f = 0.5 * z.dot(H * z) + g.dot(z), fe = 0.5 * expected.dot(H * expected) + g.dot(expected);
    const VectorXd az = z.cwiseAbs();
    const double rounding = 1 + az.dot(H.cwiseAbs() * az) + g.cwiseAbs().dot(az);
    EXPECT_LE(f, fe + 1e-13 * rounding) << "rep " << rep;
    EXPECT_LT((z - expected).cwiseAbs().maxCoeff(), 1e-6 * scale) << "rep " << rep;
    EXPECT_LT(relativeKkt(DenseQp{H, g}, z, lo, hi), 1e-13) << "rep " << rep;
    EXPECT_TRUE(((z - lo).array() >= 0).all() && ((hi - z).array() >= 0).all()) << "rep " << rep;
    constrained += std::count_if(qp.activeSet().begin(), qp.activeSet().end(), [](int a) { return a != 0; }) > 0;
  }
  EXPECT_GT(constrained, 150);
}

// ---------------------------------------------------------------------------------------
// 3. Converged SQP and Ipopt on the paper's OCP.

TEST(Sqp, ConvergedSqpEqualsIpoptOnThePaperOcp) {
  Scenario s = paperSquare();
  auto* pair = new IpoptAndSqp(s);
  Simulation sim(s, std::unique_ptr<Controller>(pair));
  // The first instants (the cold start and the warm-started re-plans) and the first corner.
  while (sim.time() < 0.5 - 1e-9) sim.step();
  while (sim.time() < 5.3 - 1e-9) sim.step();
  ASSERT_FALSE(pair->plan.empty());
  double worst_first = 0, worst_plan = 0;
  for (size_t i = 0; i < pair->plan.size(); ++i) {
    EXPECT_LT(pair->first_torque[i], 1e-6) << "instant " << i;
    EXPECT_LT(pair->plan[i], 1e-6) << "instant " << i;
    worst_first = std::max(worst_first, pair->first_torque[i]);
    worst_plan = std::max(worst_plan, pair->plan[i]);
  }
  std::cout << "[ sqp     ] " << pair->plan.size() << " instants, worst first torque " << worst_first << ", plan "
            << worst_plan << " (relative)\n";
}

// ---------------------------------------------------------------------------------------
// 4. The real-time iteration's fixed point.

TEST(Rti, FixedPointOnAConstantReferenceIsTheConvergedSolution) {
  double loose_peak = 0, loose_step = 0;
  // Free, torque bounds active, torque-step bounds active.
  for (const int variant : {0, 1, 2}) {
    const bool tight = variant == 1, rate = variant == 2;
    ConstantTargetOcp ocp(Vector2d(0.01, -0.005));
    OcpProblem& p = ocp.p;
    if (tight) {
      // Limits at 40 % of the loose solution's peak torque: bounds active at the fixed point.
      p.u_max = VectorXd::Constant(p.model->nu(), 0.4 * loose_peak);
      p.u_min = -p.u_max;
    }
    if (rate) {
      // Steps limited to 30 % of the loose solution's steepest.
      p.du_max = VectorXd::Constant(p.model->nu(), 0.3 * loose_step);
    }
    // Everyone starts at rest at the initial state.
    OcpIterate rest = zeroIterate(p);
    for (auto& s : rest.s) s = p.x0;
    const OcpResult ipopt = makeIpoptSolver()->solve(p, rest, OcpBudget{200, 1e4, kIpoptTolerance});
    ASSERT_EQ(ipopt.status, OcpStatus::Solved) << ipopt.message;
    const OcpResult sqp = makeSqpSolver()->solve(p, rest, OcpBudget{200, 1e4, 1e-10});
    ASSERT_EQ(sqp.status, OcpStatus::Solved) << sqp.message;
    if (variant == 0) {
      loose_peak = maxAbs(ipopt.solution.u);
      for (int k = 0; k < p.N; ++k)
        loose_step = std::max(
            loose_step, (ipopt.solution.u[k] - (k ? ipopt.solution.u[k - 1] : p.u_prev)).cwiseAbs().maxCoeff());
    }

    // Real-time iterations on the unshifted previous solution with the same x0, starting from
    // a guess whose initial state is off (the feedback embeds the difference).
    RtiSolver rti;
    OcpIterate it = rest;
    it.s[0] = p.x0 + VectorXd::Constant(p.x0.size(), 0.01);
    for (int i = 0; i < 50; ++i) {
      ASSERT_EQ(rti.prepare(p, it), OcpStatus::Solved) << "iteration " << i;
      OcpResult r = rti.feedback(p, p.x0);
      ASSERT_EQ(r.status, OcpStatus::Solved) << "iteration " << i << ": " << r.message;
      it = std::move(r.solution);
    }
    EXPECT_LT(rti.lastStepNorm(), 1e-9) << "variant " << variant;
    const double scale = std::max(1.0, maxAbs(ipopt.solution.u));
    EXPECT_LT(maxDifference(it.u, ipopt.solution.u) / scale, 1e-6) << "variant " << variant;
    EXPECT_LT(maxDifference(it.u, sqp.solution.u) / scale, 1e-6) << "variant " << variant;
    EXPECT_LT(maxDifference(it.s, ipopt.solution.s) / std::max(1.0, maxAbs(ipopt.solution.s)), 1e-6)
        << "variant " << variant;
    // First-order optimal on the NLP itself (central differences of the simulated cost):
    // Ipopt at tol 1e-10 stops at ~7e-7 here.
    // (The projection test is for the torque bounds only.)
    const double kkt = rate ? 0.0 : kktResidual(p, it.u);
    EXPECT_LT(kkt, 1e-8) << "variant " << variant;
    int active = 0;
    for (int k = 0; k < p.N; ++k) {
      const VectorXd& u = it.u[k];
      if (rate) {
        const VectorXd step = (u - (k ? it.u[k - 1] : p.u_prev)).cwiseAbs();
        EXPECT_LE(step.maxCoeff(), p.du_max[0] * (1 + 1e-12)) << "k " << k;
        active += (step.array() >= p.du_max[0] * (1 - 1e-9)).count();
      } else {
        active += (u.cwiseAbs().array() >= p.u_max[0] - 1e-9).count();
      }
    }
    if (variant > 0) EXPECT_GT(active, 0);
    else EXPECT_EQ(active, 0);
    std::cout << "[ rti     ] " << (rate ? "step bounds" : tight ? "torque bounds" : "free") << ": peak torque " << maxAbs(it.u) << " N m, " << active
              << " at a bound, |u - ipopt| " << maxDifference(it.u, ipopt.solution.u) << ", |u - sqp| "
              << maxDifference(it.u, sqp.solution.u) << ", KKT " << kkt << ", sqp iterations " << sqp.iterations << "\n";
  }
}

// ---------------------------------------------------------------------------------------
// 5. Determinism of the real-time iteration under an iterations budget.

TEST(Rti, TwoRunsGiveIdenticalTimeSeries) {
  Scenario s = paperSquare();
  s.controller.nmpc.solver.method = "rti";
  s.controller.nmpc.solver.budget = "iterations";
  auto run = [&]() {
    Simulation sim(s);
    sim.run();
    return csvWithoutTimings(timeseriesCsv(sim.result()));
  };
  const auto a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_GT(a.size(), 400u);
  for (size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "row " << i;
}

// ---------------------------------------------------------------------------------------
// 6. Failures survived.

TEST(Rti, NonFiniteMeasurementAppliesTheShiftedPlanAndRecovers) {
  Scenario s = paperSquare();
  s.controller.nmpc.solver.method = "rti";
  NmpcController c(s.system, s.controller.nmpc);
  const auto ref = makeReference(s);
  const double period = s.simulation.control_period;  // one shooting interval here
  ASSERT_NEAR(period, s.controller.nmpc.horizon / s.controller.nmpc.intervals, 1e-12);
  State x = s.initial;
  std::vector<ReferencePoint> preview{ref->at(0)};
  ControlInput in{0.0, &x, &preview, period, ref.get()};
  const ControlOutput good = c.compute(in);
  ASSERT_EQ(good.status, ControlStatus::Ok) << good.message;
  const OcpIterate plan = c.lastSolution();

  x.v[3] = kNaN;
  in.t = period;
  const ControlOutput bad = c.compute(in);
  EXPECT_NE(bad.status, ControlStatus::Ok);
  EXPECT_NE(bad.message.find("shifted previous plan"), std::string::npos) << bad.message;
  ASSERT_TRUE(bad.torque.allFinite());
  // Shifted by one interval, the plan's torque for this instant is its second one.
  EXPECT_EQ(bad.torque, VectorXd(plan.u[1].cwiseMax(-s.system.torque_limit).cwiseMin(s.system.torque_limit)));
  EXPECT_TRUE(allFinite(c.lastSolution()));

  x = s.initial;
  in.t = 2 * period;
  const ControlOutput next = c.compute(in);
  EXPECT_EQ(next.status, ControlStatus::Ok) << next.message;
  EXPECT_TRUE(next.torque.allFinite());
  EXPECT_TRUE(allFinite(c.lastSolution()));
}

TEST(Rti, NonFiniteReferenceAppliesTheShiftedPlanAndRecovers) {
  // A reference that goes NaN makes the QP's gradient non-finite: the feedback refuses it.
  Scenario s = paperSquare();
  s.controller.nmpc.solver.method = "rti";
  NmpcController c(s.system, s.controller.nmpc);
  const auto inner = makeReference(s);
  SwitchableReference ref(*inner);
  const double period = s.simulation.control_period;
  State x = s.initial;
  std::vector<ReferencePoint> preview{inner->at(0)};
  ControlInput in{0.0, &x, &preview, period, &ref};
  ASSERT_EQ(c.compute(in).status, ControlStatus::Ok);
  const OcpIterate plan = c.lastSolution();
  ref.broken = true;
  in.t = period;
  const ControlOutput bad = c.compute(in);
  EXPECT_NE(bad.status, ControlStatus::Ok) << bad.message;
  EXPECT_NE(bad.message.find("shifted previous plan"), std::string::npos) << bad.message;
  EXPECT_EQ(bad.torque, VectorXd(plan.u[1]));
  EXPECT_TRUE(allFinite(c.lastSolution()));
  ref.broken = false;
  in.t = 2 * period;
  const ControlOutput next = c.compute(in);
  EXPECT_EQ(next.status, ControlStatus::Ok) << next.message;
  EXPECT_TRUE(next.torque.allFinite());
}

TEST(Rti, SolverFailuresReturnNothingNonFinite) {
  RandomOcp r = randomLinearOcp(77);
  FaultyModel faulty(*r.model);
  OcpProblem p = r.p;
  p.model = &faulty;
  p.u_min = VectorXd::Constant(faulty.nu(), -1.0);
  p.u_max = VectorXd::Constant(faulty.nu(), 1.0);
  const OcpIterate guess = zeroIterate(p);
  RtiSolver rti;
  auto expectNothingBack = [&](const OcpResult& res, const char* what) {
    EXPECT_NE(res.status, OcpStatus::Solved) << what;
    EXPECT_TRUE(res.solution.u.empty() || allFinite(res.solution)) << what;
  };

  for (auto fault : {FaultyModel::Fault::StepJacobian, FaultyModel::Fault::StepValue,
                     FaultyModel::Fault::OutputJacobian}) {
    faulty.fault = fault;
    EXPECT_EQ(rti.prepare(p, guess), OcpStatus::Failed);
    expectNothingBack(rti.feedback(p, p.x0), "feedback after a failed preparation");
    // SQP hands back the last finite iterate (here the guess) with the failure.
    const OcpResult sqp = makeSqpSolver()->solve(p, guess, OcpBudget{});
    EXPECT_EQ(sqp.status, OcpStatus::Failed) << sqp.message;
    EXPECT_TRUE(allFinite(sqp.solution));
  }
  faulty.fault = FaultyModel::Fault::None;

  // A non-finite guess, a non-finite measurement, a non-finite reference, crossed bounds.
  OcpIterate nan_guess = guess;
  nan_guess.u[1][0] = kNaN;
  EXPECT_EQ(rti.prepare(p, nan_guess), OcpStatus::NonFinite);
  expectNothingBack(rti.feedback(p, p.x0), "feedback after a non-finite guess");
  ASSERT_EQ(rti.prepare(p, guess), OcpStatus::Solved);
  VectorXd nan_x0 = p.x0;
  nan_x0[0] = kNaN;
  const OcpResult nan_state = rti.feedback(p, nan_x0);
  EXPECT_EQ(nan_state.status, OcpStatus::NonFinite);
  expectNothingBack(nan_state, "non-finite measurement");
  OcpProblem nan_ref = p;
  for (int k = 1; k <= p.N; ++k) nan_ref.wy[k].setConstant(1.0);  // every output weighted
  nan_ref.y_ref[p.N][0] = kNaN;
  ASSERT_EQ(rti.prepare(nan_ref, guess), OcpStatus::Solved);  // the Hessian does not see the reference
  const OcpResult bad_ref = rti.feedback(nan_ref, p.x0);
  EXPECT_EQ(bad_ref.status, OcpStatus::NonFinite) << bad_ref.message;
  expectNothingBack(bad_ref, "non-finite reference");
  OcpProblem crossed = p;
  crossed.u_min[0] = 0.5;
  crossed.u_max[0] = -0.5;
  ASSERT_EQ(rti.prepare(crossed, guess), OcpStatus::Solved);
  const OcpResult infeasible = rti.feedback(crossed, p.x0);
  EXPECT_EQ(infeasible.status, OcpStatus::Failed) << infeasible.message;
  expectNothingBack(infeasible, "crossed bounds");

  // And it recovers: the same solver then solves the problem as a fresh one does.
  const OcpResult ok = rtiStep(rti, p, guess);
  ASSERT_EQ(ok.status, OcpStatus::Solved) << ok.message;
  RtiSolver fresh;
  const OcpResult ref = rtiStep(fresh, p, guess);
  ASSERT_EQ(ref.status, OcpStatus::Solved);
  EXPECT_EQ(maxDifference(ok.solution.u, ref.solution.u), 0.0);
}

// ---------------------------------------------------------------------------------------
// 7. The real-time iteration tracks the paper's square as the converged NMPC does.

TEST(Rti, TracksThePaperSquareLikeTheConvergedNmpc) {
  Scenario s = paperSquare();
  s.controller.nmpc.solver.method = "rti";
  Simulation rti(s);
  rti.run();
  s.controller.nmpc.solver.method = "ipopt";
  s.controller.nmpc.solver.max_time_ms = 2000;  // results do not depend on the machine's load
  Simulation ipopt(s);
  ipopt.run();
  const Metrics m = rti.metrics(), mi = ipopt.metrics();
  EXPECT_TRUE(m.completed);
  EXPECT_EQ(m.failures, 0);
  EXPECT_EQ(mi.failures, 0);
  EXPECT_LT(m.rms_error_m, 0.05e-3);
  EXPECT_LT(m.max_error_m, 0.7e-3);
  EXPECT_LT(m.max_abs_torque_Nm.maxCoeff(), 3.0);
  EXPECT_NEAR(m.rms_error_m, mi.rms_error_m, 0.01 * mi.rms_error_m);
  std::cout << "[ rti     ] rms " << m.rms_error_m * 1e3 << " mm (ipopt " << mi.rms_error_m * 1e3 << "), max "
            << m.max_error_m * 1e3 << " mm, peak " << m.max_abs_torque_Nm.maxCoeff() << " N m, median prep "
            << m.ctrl_prep_median_ms << " ms, feedback " << m.ctrl_feedback_median_ms << " ms\n";
}

// ---------------------------------------------------------------------------------------
// 8. The torque-rate weight smooths the applied torques, re-planning every 2 ms.

TEST(Rti, TorqueRateWeightLowersTheTorqueRate) {
  Scenario s = replanningEvery2ms();
  double previous_rate = 0;
  const double weights[] = {0.0, 1e-11, 1e-10};
  for (const double w : weights) {
    s.controller.nmpc.weights.torque_rate = w;
    Simulation sim(s);
    sim.run();
    const Metrics m = sim.metrics();
    EXPECT_EQ(m.failures, 0) << w;
    // Each tenfold weight at least halves the steepest torque step; tracking stays well
    // inside a tenth of a millimetre after the start.
    if (w > 0) {
      EXPECT_LT(m.max_torque_rate, 0.5 * previous_rate) << w;
    }
    EXPECT_LT(m.late_rms_error_m, 0.1e-3) << w;
    std::cout << "[ rate    ] weight " << w << ": max torque rate " << m.max_torque_rate << " N m/s, rms after start "
              << m.late_rms_error_m * 1e3 << " mm\n";
    previous_rate = m.max_torque_rate;
  }
}

// ---------------------------------------------------------------------------------------
// 9. The box QP's iteration limit is the scenario's.

TEST(Rti, TheQpIterationLimitIsTheScenarios) {
  Scenario s = paperSquare();
  s.controller.nmpc.solver.method = "rti";
  s.system.torque_limit = VectorXd::Constant(2, 1.0);  // the start needs more: bounds bind
  s.simulation.duration = 1.0;
  int failures[2] = {0, 0}, limits = 0;
  const int qp_iterations[2] = {200, 1};
  for (int i = 0; i < 2; ++i) {
    s.controller.nmpc.solver.qp_max_iterations = qp_iterations[i];
    Simulation sim(s);
    sim.run();
    failures[i] = sim.metrics().failures;
    if (i == 1)
      for (const Sample& x : sim.samples()) limits += x.status == ControlStatus::IterationLimit;
  }
  EXPECT_EQ(failures[0], 0);
  EXPECT_GT(failures[1], 0);
  EXPECT_EQ(limits, failures[1]);  // every failure is the QP's iteration limit
}

// ---------------------------------------------------------------------------------------
// 10. Bounds on the torque steps (a torque-rate limit): the QP with difference bounds.

namespace {

double objective(const DenseQp& qp, const VectorXd& u) { return 0.5 * u.dot(qp.H * u) + qp.g.dot(u); }

}  // namespace

TEST(IncrementBoundQp, AnalyticProjectionOntoTheStepBound) {
  // min ½|z − c|² with z_1 − z_0 ≤ 1 and c = (0, 3): the projection onto the half-plane
  // moves c by (2/2)(1, −1) to (1, 2); with the step bound two-sided and c = (3, 0) it
  // binds from below: (1, 2) again mirrored, (2, 1).
  IncrementBoundQp qp;
  const MatrixXd H = MatrixXd::Identity(2, 2);
  const VectorXd wide = VectorXd::Constant(2, 10.0), one = VectorXd::Constant(1, 1.0);
  VectorXd z;
  ASSERT_EQ(qp.solve(H, -Eigen::Vector2d(0, 3), -wide, wide, 1, -one, one, z), QpStatus::Solved);
  EXPECT_LT((z - Eigen::Vector2d(1, 2)).cwiseAbs().maxCoeff(), 1e-9) << z.transpose();
  ASSERT_EQ(qp.solve(H, -Eigen::Vector2d(3, 0), -wide, wide, 1, -one, one, z), QpStatus::Solved);
  EXPECT_LT((z - Eigen::Vector2d(2, 1)).cwiseAbs().maxCoeff(), 1e-9) << z.transpose();
  // With the box binding too: z_0 ≤ 0.5 holds z_0 there and the step bound z_1 = 1.5.
  const Eigen::Vector2d hi(0.5, 10);
  ASSERT_EQ(qp.solve(H, -Eigen::Vector2d(0, 3), -wide, hi, 1, -one, one, z), QpStatus::Solved);
  EXPECT_LT((z - Eigen::Vector2d(0.5, 1.5)).cwiseAbs().maxCoeff(), 1e-9) << z.transpose();
  EXPECT_GT(qp.iterations(), 0);
}

TEST(IncrementBoundQp, WithoutStepBoundsItIsTheBoxQp) {
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> u(-1, 1), logc(0, 5);
  IncrementBoundQp ipm;
  BoxQp box;
  for (int rep = 0; rep < 200; ++rep) {
    const int stride = 1 + rep % 3, m = stride * (1 + rep % 6);
    const double condition = std::pow(10.0, logc(gen));
    const MatrixXd H = randomSpd(m, gen, condition);
    VectorXd g(m), lo(m), hi(m);
    for (int i = 0; i < m; ++i) {
      g[i] = 3 * u(gen);
      lo[i] = -0.1 - std::abs(u(gen));
      hi[i] = 0.1 + std::abs(u(gen));
    }
    const VectorXd none = VectorXd::Constant(m - stride, kInf);
    VectorXd a, b;
    ASSERT_EQ(box.setHessian(H), QpStatus::Solved);
    ASSERT_EQ(box.solve(g, lo, hi, b), QpStatus::Solved);
    ASSERT_EQ(ipm.solve(H, g, lo, hi, stride, -none, none, a), QpStatus::Solved) << "rep " << rep;
    // The interior point stops at a relative residual of 1e-10, which the conditioning
    // amplifies in the point; the objectives agree to that residual.
    const double fa = 0.5 * a.dot(H * a) + g.dot(a), fb = 0.5 * b.dot(H * b) + g.dot(b);
    EXPECT_LT(std::abs(fa - fb), 1e-9 * (1 + std::abs(fb))) << "rep " << rep;
    EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-10 * condition * (1 + b.cwiseAbs().maxCoeff())) << "rep " << rep;
    EXPECT_TRUE(((a - lo).array() >= -1e-10).all() && ((hi - a).array() >= -1e-10).all()) << "rep " << rep;
  }
}

TEST(IncrementBoundQp, FailuresAreReportedAndLeaveTheSolutionUnchanged) {
  IncrementBoundQp qp;
  const MatrixXd H = (Eigen::Matrix2d() << 2, 0.5, 0.5, 1).finished();
  const Eigen::Vector2d g(1, -2), lo(-1, -1), hi(1, 1), marker(7.5, -3.25);
  const VectorXd d = VectorXd::Constant(1, 0.5);
  auto expectUnchanged = [&](QpStatus st, QpStatus expected, const VectorXd& z, const char* what) {
    EXPECT_EQ(st, expected) << what << ": " << toString(st);
    EXPECT_EQ(z, VectorXd(marker)) << what;
  };
  VectorXd z = marker;
  expectUnchanged(qp.solve(H, g, lo, Eigen::Vector2d(1, -1.5), 1, -d, d, z), QpStatus::Infeasible, z, "lo > hi");
  expectUnchanged(qp.solve(H, g, lo, hi, 1, d, -d, z), QpStatus::Infeasible, z, "dlo > dhi");
  expectUnchanged(qp.solve(H, Eigen::Vector2d(kNaN, 0), lo, hi, 1, -d, d, z), QpStatus::NonFinite, z, "NaN in g");
  expectUnchanged(qp.solve(H, g, lo, hi, 1, VectorXd::Constant(1, kNaN), d, z), QpStatus::NonFinite, z, "NaN bound");
  MatrixXd nan_h = H;
  nan_h(0, 1) = kNaN;
  expectUnchanged(qp.solve(nan_h, g, lo, hi, 1, -d, d, z), QpStatus::NonFinite, z, "NaN in H");
  const MatrixXd indefinite = (Eigen::Matrix2d() << 1, 2, 2, 1).finished();
  expectUnchanged(qp.solve(indefinite, g, lo, hi, 1, -d, d, z), QpStatus::NotConvex, z, "indefinite H");
  // Box and step bounds each feasible, together not: z_0 ≥ 0.9, z_1 ≤ −0.9, |z_1 − z_0| ≤ ½.
  const QpStatus st = qp.solve(H, g, Eigen::Vector2d(0.9, -1), Eigen::Vector2d(1, -0.9), 1, -d, d, z, 60);
  EXPECT_NE(st, QpStatus::Solved) << toString(st);
  EXPECT_EQ(z, VectorXd(marker));
  ASSERT_EQ(qp.solve(H, g, lo, hi, 1, -d, d, z), QpStatus::Solved);
  EXPECT_TRUE(z.allFinite());
}

TEST(IncrementBoundQp, RtiOnRandomLinearOcpsWithStepBoundsEqualsIpopt) {
  const int cases = 400;
  auto ipopt = makeIpoptSolver();
  RtiSolver rti;
  int steps_bind = 0, first_only = 0;
  double worst_u = 0, worst_f = 0;
  for (int c = 0; c < cases; ++c) {
    RandomOcp r = randomLinearOcp(19000 + c);
    OcpProblem& p = r.p;
    const int nu = p.model->nu(), N = p.N;
    const OcpResult free = rtiStep(rti, p, zeroIterate(p));
    ASSERT_EQ(free.status, OcpStatus::Solved) << "case " << c << ": " << free.message;
    // Step bounds at 10 % to 130 % of the unconstrained steps' range, torque bounds in half
    // the cases; the first step's bound differs (a control period shorter than an interval).
    std::mt19937 g(c);
    std::uniform_real_distribution<double> frac(0.1, 1.3);
    p.du_max.resize(nu);
    p.du_max_first.resize(nu);
    for (int i = 0; i < nu; ++i) {
      double step = 1e-3, range = 1e-3;
      for (int k = 0; k < N; ++k) {
        step = std::max(step, std::abs(free.solution.u[k][i] - (k ? free.solution.u[k - 1][i] : p.u_prev[i])));
        range = std::max(range, std::abs(free.solution.u[k][i]));
      }
      p.du_max[i] = frac(g) * step;
      p.du_max_first[i] = frac(g) * step;
      if (c % 2) {
        p.u_max[i] = std::max(std::abs(p.u_prev[i]), frac(g) * range);
        p.u_min[i] = -std::max(std::abs(p.u_prev[i]), frac(g) * range);
      }
    }
    const OcpResult a = rtiStep(rti, p, zeroIterate(p));
    ASSERT_EQ(a.status, OcpStatus::Solved) << "case " << c << ": " << a.message;
    const OcpResult b = ipopt->solve(p, zeroIterate(p), OcpBudget{300, 1e4, kIpoptTolerance});
    ASSERT_EQ(b.status, OcpStatus::Solved) << "case " << c << ": " << b.message;
    const double scale = std::max(1.0, maxAbs(b.solution.u));
    const double du = maxDifference(a.solution.u, b.solution.u) / scale;
    worst_u = std::max(worst_u, du);
    EXPECT_LT(du, 1e-6) << "case " << c;
    // Feasible, and no worse than Ipopt on the QP condensed by hand.
    bool binds_later = false, binds_first = false;
    for (int k = 0; k < N; ++k)
      for (int i = 0; i < nu; ++i) {
        const double u = a.solution.u[k][i], before = k ? a.solution.u[k - 1][i] : p.u_prev[i];
        const double bound = p.incrementBound(k)[i], tol = 1e-9 * scale;
        EXPECT_LE(std::abs(u - before), bound + tol) << "case " << c << " k " << k;
        EXPECT_GE(u, p.u_min[i] - tol) << "case " << c;
        EXPECT_LE(u, p.u_max[i] + tol) << "case " << c;
        const bool at = std::abs(std::abs(u - before) - bound) <= 1e-7 * scale;
        (k ? binds_later : binds_first) |= at;
      }
    const DenseQp dense = condenseByHand(*r.model, p);
    const double fa = objective(dense, stack(a.solution.u)), fb = objective(dense, stack(b.solution.u));
    const double rel = (fa - fb) / (1.0 + std::abs(fb));
    worst_f = std::max(worst_f, rel);
    EXPECT_LT(rel, 1e-9) << "case " << c;
    steps_bind += binds_later;
    first_only += binds_first && !binds_later;
  }
  std::cout << "[ step qp ] " << cases << " OCPs, " << steps_bind << " with a later step at its bound, " << first_only
            << " with only the first; worst |du| " << worst_u << " (relative), objective over Ipopt's " << worst_f
            << "\n";
  EXPECT_GT(steps_bind, cases / 2);  // the interior-point path is exercised
  EXPECT_GT(first_only, 0);          // and the box-QP shortcut
}

TEST(Rti, TorqueRateLimitBoundsTheAppliedTorque) {
  Scenario s = replanningEvery2ms();
  Simulation free_run(s);
  free_run.run();
  const double free_rate = free_run.metrics().max_torque_rate;
  s.controller.nmpc.torque_rate_limit = 50.0;
  Simulation sim(s);
  sim.run();
  const Metrics m = sim.metrics();
  EXPECT_EQ(m.failures, 0);
  // The applied torque's steepest step is the limit (it binds at the start), and the
  // tracking after the start stays within a tenth of a millimetre.
  EXPECT_GT(free_rate, 10 * 50.0);
  EXPECT_LE(m.max_torque_rate, 50.0 * (1 + 1e-6));
  EXPECT_GT(m.max_torque_rate, 50.0 * (1 - 1e-3));
  EXPECT_LT(m.late_rms_error_m, 0.1e-3);
  std::cout << "[ rate    ] limit 50 N m/s: max torque rate " << m.max_torque_rate << " N m/s (free " << free_rate
            << "), rms after start " << m.late_rms_error_m * 1e3 << " mm\n";
  // QPs cut short (one iteration): the calls fail, the shifted previous plan stands in, and
  // the applied torque still keeps to the limit.
  s.controller.nmpc.solver.qp_max_iterations = 1;
  Simulation cut(s);
  cut.run();
  EXPECT_GT(cut.metrics().failures, 0);
  EXPECT_LE(cut.metrics().max_torque_rate, 50.0 * (1 + 1e-9));
}

TEST(Nmpc, IpoptHonoursTheTorqueRateLimit) {
  Scenario s = paperSquare();
  s.controller.nmpc.solver.method = "ipopt";
  s.controller.nmpc.torque_rate_limit = 20.0;  // binds at the start
  s.simulation.duration = 0.5;
  Simulation sim(s);
  sim.run();
  EXPECT_EQ(sim.metrics().failures, 0);
  EXPECT_LE(sim.metrics().max_torque_rate, 20.0 * (1 + 1e-9));
  EXPECT_GT(sim.metrics().max_torque_rate, 20.0 * (1 - 1e-3));
}

TEST(Nmpc, DelayCompensationPlansFromTheStateAtTheDelay) {
  // Model = plant, no noise: the plan's first state is the plant's state one delay later.
  Scenario s = paperSquare();
  s.controller.nmpc.solver.method = "rti";
  s.controller.nmpc.solver.prediction = "full";
  // RK4 steps of the plant's 1 ms, so the prediction integrates as the plant does.
  s.controller.nmpc.horizon = 0.2;
  s.controller.nmpc.solver.substeps = 10;
  s.simulation.control_period = 0.01;
  s.simulation.delay = "seconds";
  s.simulation.delay_seconds = 0.02;  // two periods: two torques in flight, none at first
  s.simulation.duration = 0.6;
  auto* nmpc = new NmpcController(s.system, s.controller.nmpc);
  std::vector<std::pair<double, VectorXd>> planned_from;
  struct Recorder : Controller {
    NmpcController* inner;
    std::vector<std::pair<double, VectorXd>>* out;
    std::string name() const override { return "recorder"; }
    ControlOutput compute(const ControlInput& in) override {
      ControlOutput o = inner->compute(in);
      out->emplace_back(in.t + in.delay, inner->lastSolution().s[0]);
      return o;
    }
    void reset() override { inner->reset(); }
    ~Recorder() override { delete inner; }
  };
  auto* rec = new Recorder;
  rec->inner = nmpc;
  rec->out = &planned_from;
  Simulation sim(s, std::unique_ptr<Controller>(rec));
  sim.run();
  int compared = 0;
  double worst = 0;
  for (const auto& [t, x] : planned_from)
    for (const Sample& smp : sim.samples())
      if (std::abs(smp.t - t) < 1e-9) {
        VectorXd actual(x.size());
        actual << smp.x.q, smp.x.v;
        worst = std::max(worst, (x - actual).cwiseAbs().maxCoeff());
        ++compared;
      }
  EXPECT_GT(compared, 40);
  EXPECT_LT(worst, 1e-9);
  std::cout << "[ delay   ] " << compared << " plans, worst |s_0 - x(t + delay)| " << worst << "\n";
}
