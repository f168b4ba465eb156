#pragma once
/// The optimal planner's direct multiple-shooting transcription (internal to core):
///
///   min  Σ_k ½ h u_kᵀ u_k                                   (eq. 16, exact for piecewise-constant u)
///   s.t. s_0 = x̂                                            (the initial state, fixed)
///        s_{k+1} − F(s_k, u_k) = 0,  k = 0..K-1              (eq. 15, M RK4 substeps per interval)
///        ee(q_K) − r_target = 0  or  θ_K = θ_target           (terminal target)
///        θ̇_K = 0                                             (rest at the end; with zero momentum the
///                                                              base comes to rest with the joints)
///        −u_max ≤ u_k ≤ u_max
///        d(c_o, segment_i) − (r_o + margin) ≥ 0               (every obstacle o, every link i)
///        √det(J Jᵀ) − w_min ≥ 0                               (translational rows of J_Dyn, eq. 21)
///
/// The path constraints hold at every node k = 1..K and at the M − 1 substep states inside each
/// interval (functions of s_k and u_k through the integrator). All first derivatives are exact,
/// by forward AD (ad::Dual) through the templated dynamics. Variables are laid out
/// [s_0, u_0, s_1, u_1, …, s_K] like the NMPC's OCP. No solver header here: planner_ipopt.cpp
/// adapts this to Ipopt.
#include <spacearm/dynamics.hpp>
#include <spacearm/scenario.hpp>

#include <functional>
#include <string>
#include <vector>

namespace spacearm::planning {

/// The constraint set the transcription enforces.
struct ProblemSpec {
  double duration = 1.0;
  int intervals = 10;
  int substeps = 2;  ///< RK4 steps per interval (the path constraints are checked at each)
  bool target_is_ee = true;
  Vector2d target_ee = Vector2d::Zero();
  VectorXd target_joints;  ///< n
  std::vector<Obstacle> obstacles;  ///< radius already includes the margin
  double min_manipulability = 0;    ///< 0: no singularity constraint
};

/// Values of the path constraints at one configuration q (size nv): first one per obstacle and
/// link (distance minus radius, obstacle-major), then the manipulability minus its bound.
int pathConstraintCount(const SystemParams& sys, const ProblemSpec& spec);
void pathConstraints(const SystemParams& sys, const ProblemSpec& spec, const VectorXd& q, VectorXd& out);

/// Manipulability √det(J Jᵀ) of the translational rows J (2 x n) of the dynamic Jacobian
/// (√(JᵀJ) = |J| for one joint).
double manipulabilityMeasure(const SystemParams& sys, const VectorXd& q);

/// A nonlinear program with bounds, exact first derivatives and a sparse constraint
/// Jacobian, as the planner's Ipopt adapter sees it.
class Nlp {
 public:
  virtual ~Nlp() = default;
  virtual int variables() const = 0;
  virtual int constraints() const = 0;
  virtual int jacobianNonzeros() const = 0;
  virtual void bounds(double* xl, double* xu, double* gl, double* gu) const = 0;
  virtual double objective(const double* z) const = 0;
  virtual void objectiveGradient(const double* z, double* g) const = 0;
  /// false if a value is not finite.
  virtual bool constraintValues(const double* z, double* g) = 0;
  virtual void jacobianStructure(int* rows, int* cols) const = 0;
  virtual bool jacobianValues(const double* z, double* values) = 0;
  /// The Hessian of the Lagrangian σ f + Σ λ_r g_r, lower triangle: its number of
  /// entries (0: none, the solver approximates it), their places and values.
  virtual int hessianNonzeros() const { return 0; }
  virtual void hessianStructure(int* rows, int* cols) const {}
  virtual bool hessianValues(const double* z, double sigma, const double* lambda, double* values) { return false; }
};

/// The layout and the objective of both planners' transcriptions: the variables
/// [s_0, u_0, s_1, u_1, …, s_K], s = [q; v], u_k held on interval k of h, and the objective
/// Σ_k ½ h u_kᵀ u_k (eq. 16, exact for piecewise-constant u).
class ShootingLayout : public Nlp {
 public:
  int nx() const { return nx_; }
  int nu() const { return nu_; }
  int K() const { return K_; }
  double h() const { return h_; }
  int variables() const override { return K_ * (nx_ + nu_) + nx_; }
  int stateOffset(int k) const { return k * (nx_ + nu_); }
  int controlOffset(int k) const { return k * (nx_ + nu_) + nx_; }
  double objective(const double* z) const override;
  void objectiveGradient(const double* z, double* g) const override;

 protected:
  ShootingLayout(int nx, int nu, int K, double h) : nx_(nx), nu_(nu), K_(K), h_(h) {}
  /// The bounds both transcriptions have: s_0 = x0, −limit ≤ u_k ≤ limit, the joint rates of
  /// s_K zero (from `rate_offset` in the state) and, unless `target_joints` is null, its
  /// joint angles those (from `angle_offset`); of the constraint rows the first
  /// `equality_rows` equal to zero and the rest of `rows` non-negative.
  void shootingBounds(double* xl, double* xu, double* gl, double* gu, const VectorXd& x0, const VectorXd& limit,
                      int angle_offset, int rate_offset, const VectorXd* target_joints, int equality_rows, int rows) const;
  int nx_, nu_, K_;
  double h_;
};

class Transcription : public ShootingLayout {
 public:
  Transcription(const SystemParams& sys, const ProblemSpec& spec, const VectorXd& x0);
  ~Transcription() override;

  int nv() const { return nv_; }
  int constraints() const override { return rows_; }
  int jacobianNonzeros() const override { return nnz_; }

  /// Row ranges of the constraint groups.
  int continuityRows() const { return K_ * nx_; }
  int terminalRow() const { return K_ * nx_; }
  int terminalRows() const { return spec_.target_is_ee ? 2 : 0; }
  int pathRow() const { return terminalRow() + terminalRows(); }
  int pathPerPoint() const { return P_; }

  void bounds(double* xl, double* xu, double* gl, double* gu) const override;
  bool constraintValues(const double* z, double* g) override;
  void jacobianStructure(int* rows, int* cols) const override;
  bool jacobianValues(const double* z, double* values) override;

  /// Integrates interval k from s with torque u: the state after each of the M substeps
  /// (M states; the last is F(s, u)).
  void integrateInterval(const VectorXd& s, const VectorXd& u, std::vector<VectorXd>& substates) const;

 private:
  struct Impl;
  SystemParams sys_;
  ProblemSpec spec_;
  VectorXd x0_;
  int nv_, M_, P_;
  int rows_ = 0, nnz_ = 0;
  std::unique_ptr<Impl> impl_;
};

/// Settings of one NLP solve.
struct SolveSettings {
  int max_iterations = 500;
  double max_time_s = 120.0;
  double tolerance = 1e-8;
  /// Called after each iteration with (iteration, objective, primal infeasibility);
  /// returning false stops the solve.
  std::function<bool(int, double, double)> progress;
};

struct SolveOutcome {
  VectorXd z;
  std::string status;          ///< Ipopt's status name
  bool converged = false;      ///< Solve_Succeeded or Solved_To_Acceptable_Level
  bool stopped_for_time = false;
  int iterations = 0;
  double objective = 0;
  double solve_ms = 0;
};

/// Ipopt (interior point, MUMPS) on the program from the starting point z0.
SolveOutcome solveIpopt(Nlp& problem, const VectorXd& z0, const SolveSettings& settings);

}  // namespace spacearm::planning
