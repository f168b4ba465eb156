#pragma once
/// Nonlinear model predictive control (paper §3.3): at each control instant a
/// least-squares OCP over the horizon T with N intervals by direct multiple shooting,
/// RK4 of the full nonlinear model on each interval, piecewise-constant torques within
/// the limits, the reference previewed over the whole horizon, warm-started from the
/// shifted previous solution.
#include <spacearm/controller.hpp>
#include <spacearm/controller_settings.hpp>
#include <spacearm/ocp.hpp>

#include <chrono>
#include <deque>
#include <memory>

namespace spacearm {

/// The satellite-manipulator as a shooting model: x = [q; v] (2 nv), u = joint torques (n),
/// outputs y = [r_ee (2), v_ee (2), Θ_s, ω_s, θ̇ (n), θ (n)].
class SatelliteShootingModel : public ShootingModel {
 public:
  SatelliteShootingModel(const SystemParams& sys, double interval, int substeps, bool need_ee_velocity);
  ~SatelliteShootingModel() override;
  int nx() const override;
  int nu() const override;
  int ny() const override;
  void step(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd* Fx, MatrixXd* Fu) override;
  void output(const VectorXd& x, VectorXd& y, MatrixXd& Jy) override;

  /// Exact second derivatives, by second-order AD (up to nx + nu = 12: two links).
  static constexpr int kMaxExactInputs = 12;
  bool supportsExactHessian() const { return nx() + nu() <= kMaxExactInputs; }
  /// H = ∇²_{(x,u)} (λᵀ F(x, u)), (nx+nu) x (nx+nu).
  void stepCurvature(const VectorXd& x, const VectorXd& u, const VectorXd& lambda, MatrixXd& H);
  /// H = Σ_i w_i ∇²_x y_i(x) for the weighted errors w (ny): only r_ee and v_ee are curved.
  void outputCurvature(const VectorXd& x, const VectorXd& weighted_error, MatrixXd& H);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class ReducedShootingModel;

/// One call's budget: the settings', ten times the iterations and time for the first (cold) call.
OcpBudget nmpcBudget(const NmpcSolverSpec& solver, bool first);
/// One NMPC call's solve: the real-time iteration's preparation and feedback (rti, after the
/// first call; its phases timed from t_start) or a converged solve by `solver`. Fills out's
/// status, message, iterations and cost; the plan is the solution, or the guess (the shifted
/// previous plan) when the solve failed.
void solveNmpcCall(RtiSolver* rti, OcpSolver& solver, bool first, const OcpProblem& p, const OcpIterate& guess,
                   const VectorXd& x0, const OcpBudget& budget, std::chrono::steady_clock::time_point t_start,
                   ControlOutput& out, OcpIterate& plan);
/// The controller's status of a solver's outcome.
ControlStatus controlStatus(OcpStatus s);
/// Shifts a plan forward by `intervals` shooting intervals (any non-negative real): whole
/// intervals move the nodes, the tail is extended by holding the last control and
/// integrating the model; a fraction interpolates the states between nodes.
void shiftPlan(OcpIterate& it, double intervals, ShootingModel& model);

/// The NMPC re-plans at every control instant (the scenario's control period) on a
/// shooting grid of T/N, warm-started from the previous plan shifted by the elapsed time.
/// The solver method picks Ipopt (converged), converged SQP, or the real-time
/// iteration (one Gauss-Newton SQP step per call, split into preparation and feedback).
class NmpcController : public Controller {
 public:
  /// \param model the controller's model of the system; \param settings its horizon,
  /// weights and solver; \param use_feedforward track the reference's torques as u_ref
  /// (eq. 13). Throws InputError (spacearm/scenario.hpp) for settings the model cannot serve.
  NmpcController(const SystemParams& model, const NmpcSettings& settings, bool use_feedforward = true);
  ~NmpcController() override;
  std::string name() const override { return "nmpc"; }
  ControlOutput compute(const ControlInput& in) override;
  void reset() override;
  std::vector<std::string> extraNames() const override { return {}; }

  /// Warm starting from the shifted previous solution (on by default).
  void setWarmStart(bool on) { warm_start_ = on; }
  /// The last OCP solution (states and torques over the horizon), in the prediction
  /// model's states.
  const OcpIterate& lastSolution() const { return previous_; }
  /// The prediction model's state of a full state.
  VectorXd predictionState(const State& x) const;

 private:
  void buildProblem(double t, const ControlInput& in, OcpProblem& p);
  /// The centre of mass's motion and the angular momentum of a measured state, for the
  /// reduced prediction.
  void takeMomenta(const State& measured, double t);
  OcpIterate initialGuess(const VectorXd& x0, const std::vector<VectorXd>& u_ref);
  void warmGuess(double t, const VectorXd& x0, const OcpProblem& p, OcpIterate& guess);
  /// The state at t + delay: the model from the measured state, driven by the torques sent
  /// earlier that act over [t, t + delay).
  State predictAcrossDelay(const State& measured, double t, double delay);
  SystemParams sys_;
  NmpcSettings settings_;
  bool feedforward_;
  bool warm_start_ = true;
  std::unique_ptr<ShootingModel> model_;
  ReducedShootingModel* reduced_model_ = nullptr;  ///< model_, when the prediction is reduced
  std::unique_ptr<OcpSolver> solver_;  ///< ipopt or sqp; for rti, its first (cold) call
  std::unique_ptr<RtiSolver> rti_;     ///< rti
  OcpIterate previous_;
  // Reused every call, so their vectors keep their storage.
  OcpProblem problem_;
  OcpIterate guess_;
  bool have_previous_ = false;
  double previous_time_ = 0;
  VectorXd u_applied_;
  double attitude_ref_ = 0;
  // The momenta the reduced prediction holds, from the last finite measurement.
  Vector2d com_ = Vector2d::Zero(), com_velocity_ = Vector2d::Zero();
  double angular_momentum_ = 0, momenta_time_ = 0;
  // The torques sent and when, as long as they can still act within a delay.
  std::deque<std::pair<double, VectorXd>> sent_;
  struct DelayPredictor;
  std::unique_ptr<DelayPredictor> delay_predictor_;
};

}  // namespace spacearm
