#pragma once
/// A least-squares optimal control problem by direct multiple shooting, independent of
/// the solver and of the model:
///
///   min  Σ_{k=1..N} ½ (y(s_k) − r_k)ᵀ W_k (y(s_k) − r_k)
///      + Σ_{k=0..N-1} ½ (u_k − ū_k)ᵀ W_u (u_k − ū_k) + ½ (u_k − u_{k−1})ᵀ W_Δu (u_k − u_{k−1})
///   s.t. s_0 = x̂,  s_{k+1} = F(s_k, u_k),  u_min ≤ u_k ≤ u_max
///
/// with F one interval of an explicit integrator (paper eq. 15 for the satellite) and
/// u_{−1} the torque applied before. Solvers sit behind OcpSolver: one file knows Ipopt.
#include <Eigen/Core>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace spacearm {

using Eigen::MatrixXd;
using Eigen::VectorXd;

/// The discrete-time model of one shooting interval and the tracked outputs.
class ShootingModel {
 public:
  virtual ~ShootingModel() = default;
  virtual int nx() const = 0;
  virtual int nu() const = 0;
  virtual int ny() const = 0;
  /// next = F(x, u); Fx (nx x nx) and Fu (nx x nu) when not null.
  virtual void step(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd* Fx, MatrixXd* Fu) = 0;
  /// y = h(x) and its Jacobian Jy (ny x nx).
  virtual void output(const VectorXd& x, VectorXd& y, MatrixXd& Jy) = 0;
  /// step() with both Jacobians and output() at the same x; models whose outputs fall out
  /// of the step's first stage override it to share the work.
  virtual void stepWithOutput(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd& Fx, MatrixXd& Fu,
                              VectorXd& y, MatrixXd& Jy) {
    step(x, u, next, &Fx, &Fu);
    output(x, y, Jy);
  }
};

struct OcpProblem {
  ShootingModel* model = nullptr;
  /// More instances of `model`, the same in every setting, for the RTI and SQP solvers to
  /// linearise the intervals on as many more threads: each thread takes a contiguous run
  /// of intervals with its own instance. The results are those of `model` alone, to the bit.
  std::vector<ShootingModel*> more_models;
  int N = 20;
  VectorXd x0;                  ///< nx, the measured state
  std::vector<VectorXd> y_ref;  ///< N + 1 references (index 0 unused), each ny
  std::vector<VectorXd> wy;     ///< N + 1 diagonal output weights W_k (index 0 unused; W_N carries the terminal factor)
  VectorXd wu, wdu;             ///< nu diagonal weights on torques and increments
  /// nu weights on the first increment u_0 − u_prev, the step of the applied torque (empty:
  /// wdu); they differ when the plan is re-made more often than its intervals last.
  VectorXd wdu_first;
  std::vector<VectorXd> u_ref;  ///< N feed-forward torques ū_k (zero without a plan)
  VectorXd u_prev;              ///< nu, the torque applied before
  VectorXd u_min, u_max;        ///< nu

  /// Bounds on the torque steps, |u_k − u_{k−1}| ≤ du_max (nu; empty: none), and on the
  /// first one, |u_0 − u_prev| ≤ du_max_first (a rate limit times the control period).
  VectorXd du_max, du_max_first;

  /// The weight on u_k − u_{k−1}.
  const VectorXd& incrementWeight(int k) const { return k == 0 && wdu_first.size() > 0 ? wdu_first : wdu; }
  bool hasIncrementBounds() const { return du_max.size() > 0; }
  /// The bound on u_k − u_{k−1} (with increment bounds).
  const VectorXd& incrementBound(int k) const { return k == 0 && du_max_first.size() > 0 ? du_max_first : du_max; }
};

/// A primal-dual point of the OCP.
struct OcpIterate {
  std::vector<VectorXd> s;  ///< N + 1 states
  std::vector<VectorXd> u;  ///< N controls
  VectorXd lambda;          ///< multipliers of the continuity constraints (N·nx)
  VectorXd z_lower, z_upper;  ///< bound multipliers (all variables)
  bool has_multipliers = false;
};

enum class OcpStatus { Solved, Acceptable, IterationLimit, TimeLimit, Failed, NonFinite };
std::string toString(OcpStatus s);

struct OcpBudget {
  int max_iterations = 50;
  double max_time_ms = 40.0;
  double tolerance = 1e-8;
  int max_qp_iterations = 200;  ///< active-set iterations of one box QP (RTI and SQP)
  /// Stop at max_time_ms (a wall-clock budget, as on a flight computer); otherwise only
  /// iterations are counted and the results never depend on the machine's load.
  bool enforce_time = false;
};

struct OcpResult {
  OcpIterate solution;
  OcpStatus status = OcpStatus::Failed;
  std::string message;  ///< the solver's own status name
  double cost = 0;
  int iterations = 0;
  double solve_ms = 0;
};

/// Hessian used by the solver: Gauss-Newton (Σ Jᵀ W J, constraint curvature left out)
/// or exact (the Lagrangian's, with the integrator's second derivatives).
enum class HessianKind { GaussNewton, Exact };

/// Second derivatives of λᵀF(x, u) for the exact Hessian: returns the (nx+nu)² matrix.
using StepCurvature = std::function<void(const VectorXd& x, const VectorXd& u, const VectorXd& lambda, MatrixXd& H)>;
/// Second derivatives of ½ (y(x) − r)ᵀ W (y(x) − r) minus its Gauss-Newton part: Σ_i w_i e_i ∇²y_i.
using OutputCurvature = std::function<void(const VectorXd& x, const VectorXd& weighted_error, MatrixXd& H)>;

class OcpSolver {
 public:
  virtual ~OcpSolver() = default;
  virtual OcpResult solve(const OcpProblem& problem, const OcpIterate& guess, const OcpBudget& budget) = 0;
};

/// Ipopt (interior point, MUMPS) through its C++ TNLP interface, exact sparse first
/// derivatives. Reuses its application and structures between calls of the same size.
std::unique_ptr<OcpSolver> makeIpoptSolver(HessianKind hessian = HessianKind::GaussNewton,
                                           StepCurvature step_curvature = {}, OutputCurvature output_curvature = {});

/// Gauss-Newton SQP in two phases per iteration, as a real-time iteration (RTI) splits them:
///  - prepare(): linearise F and the outputs around a guess (the shifted previous plan,
///    gaps allowed: multiple shooting; on 1 + more_models.size() threads) and run the
///    Riccati recursion of the QP in the steps (δs, δu), backward, which needs everything
///    in the problem but x0.
///  - feedback(): embed the measured x0 and sweep the Riccati gains forward (linear in N).
///    If that step would cross a torque bound, the QP is condensed onto the torques
///    (½ δuᵀ H δu + (g0 + G δx0)ᵀ δu) and solved by BoxQp instead. The new iterate is the
///    full Gauss-Newton step.
/// Iterating both to convergence is SQP, whose fixed point is the OCP's solution.
class RtiSolver {
 public:
  RtiSolver();
  ~RtiSolver();
  /// Returns Failed if the model's values or derivatives are not finite, NonFinite for
  /// a non-finite guess, Solved otherwise.
  OcpStatus prepare(const OcpProblem& problem, const OcpIterate& guess);
  /// \param x0 the measured state (nx). The result's solution is the new iterate; its
  /// cost is the Gauss-Newton model's value there. Never returns a non-finite iterate as
  /// a success.
  /// The result lives in the solver until the next feedback.
  const OcpResult& feedback(const OcpProblem& problem, const VectorXd& x0, int max_qp_iterations = 200);
  /// Largest |step| of the last feedback, over states and controls.
  double lastStepNorm() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// SQP iterated to convergence (step below the tolerance), behind the OcpSolver seam.
std::unique_ptr<OcpSolver> makeSqpSolver();

/// The NLP exactly as the Ipopt adaptor evaluates it at z (for checks of its derivatives):
/// objective, gradient, continuity residuals, their Jacobian and the Lagrangian's Hessian
/// (σ = 1, multipliers lambda), dense.
struct NlpEvaluation {
  double f = 0;
  VectorXd grad, g;
  MatrixXd jac, hess;
};
NlpEvaluation evaluateShootingNlp(const OcpProblem& problem, const VectorXd& z, const VectorXd& lambda,
                                  HessianKind hessian = HessianKind::GaussNewton, StepCurvature step_curvature = {},
                                  OutputCurvature output_curvature = {});

/// Evaluations of the OCP shared by every solver (objective, gradient, residuals).
namespace ocp {
/// Number of decision variables N(nx+nu) + nx and their offsets: s_k at k(nx+nu), u_k after s_k.
inline int variables(int N, int nx, int nu) { return N * (nx + nu) + nx; }
inline int stateOffset(int k, int nx, int nu) { return k * (nx + nu); }
inline int controlOffset(int k, int nx, int nu) { return k * (nx + nu) + nx; }
/// Packs an iterate into the flat variable vector and back.
VectorXd pack(const OcpIterate& it, int nx, int nu);
void unpack(const VectorXd& z, int N, int nx, int nu, OcpIterate& it);
/// The objective at z (and the outputs' Jacobians are the caller's business).
double objective(const OcpProblem& p, const VectorXd& z);
}  // namespace ocp

}  // namespace spacearm
