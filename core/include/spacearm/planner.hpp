#pragma once
/// The optimal trajectory planner (paper §3.2, eqs. 14-17): the minimum-effort motion
///
///   min ∫₀ᵀ ½ uᵀu dt
///
/// under the full free-floating dynamics (eq. 15) from the initial state to a terminal target
/// (an end-effector position, or a joint configuration, at rest), within the torque limits,
/// with every link segment outside circular keep-out zones and the manipulability
/// √det(J Jᵀ) of the dynamic Jacobian's translational rows (eq. 21) above a bound.
///
/// Direct multiple shooting over K intervals of h = T/K with piecewise-constant torques,
/// M RK4 substeps per interval; the path constraints hold at every node and at every substep
/// state in between. Solved by Ipopt with exact first derivatives (forward AD through the
/// templated dynamics) and a limited-memory quasi-Newton Hessian. The plan's state
/// trajectory is the reference of the controllers, its torques their feed-forward u_ref (eq. 13).
///
/// A spatial scenario is planned the same way on the spatial model, around keep-out
/// spheres, its path constraints at the nodes, by Newton steps on the Hessian of the
/// Lagrangian from differences of the exact first derivatives (planner_spatial.hpp).
#include <spacearm/model.hpp>
#include <spacearm/reference.hpp>
#include <spacearm/scenario.hpp>

#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace spacearm {

/// How close the plan comes to each constraint, over the whole motion (nodes and a fine grid
/// in between). Positive margins mean the constraint holds.
struct PlanMargins {
  /// min over time, links and obstacles of (distance to the centre − radius) [m]; the
  /// planner enforces ≥ obstacle_margin. +inf without obstacles.
  double obstacle_clearance_m = INFINITY;
  int obstacle_index = -1;  ///< the obstacle at the worst clearance
  int obstacle_link = -1;   ///< the link (0-based) at the worst clearance
  double obstacle_time_s = 0;
  /// min over time of √det(J Jᵀ) [m², m for one joint] and its margin over the bound.
  double manipulability_min = 0;
  double manipulability_margin = INFINITY;  ///< manipulability_min − min_manipulability (+inf if no bound)
  double manipulability_time_s = 0;
  /// min over intervals and joints of (limit − |u|) [N m].
  double torque_margin_Nm = 0;
  double max_abs_torque_Nm = 0;
  /// Terminal errors: end-effector position [m] (ee target), joint angles [rad] (joint target),
  /// and the largest |v| component at the end (all of v, base included).
  double terminal_position_error_m = 0;
  double terminal_joint_error_rad = 0;
  double terminal_velocity = 0;
  /// Largest gap between a node and the integration of the previous interval (dynamics residual).
  double continuity_error = 0;
};

/// Solver and discretization settings beyond the scenario's PlannerSpec.
struct PlannerOptions {
  int substeps = 0;              ///< RK4 substeps per interval; 0: enough for steps of ≤ 0.04 s (at least 2)
  double max_time_s = 120.0;     ///< wall-time budget of the solve
  double tolerance = 1e-8;       ///< Ipopt's tol
  /// Progress after each Ipopt iteration (iteration, objective, primal infeasibility);
  /// return false to stop. For the GUI; the planner never prints.
  std::function<bool(int, double, double)> progress;
};

struct PlanResult {
  std::vector<double> times;      ///< K + 1 node times t_k = k T/K [s]
  std::vector<State> states;      ///< K + 1 node states
  std::vector<VectorXd> torques;  ///< K torques, u_k held on [t_k, t_{k+1}) [N m]
  /// The states at every RK4 substep (K M + 1, the nodes among them), the grid the path
  /// constraints are enforced on and the reference is sampled from.
  std::vector<double> dense_times;
  std::vector<State> dense_states;
  double cost = 0;    ///< ∫ ½ uᵀu dt [N² m² s] (eq. 16)
  double effort = 0;  ///< ∫ uᵀu dt, as in metrics.json's "effort"
  std::string status;        ///< Ipopt's status name
  bool converged = false;    ///< Ipopt converged (to tolerance or to its acceptable level)
  int iterations = 0;
  double solve_ms = 0;       ///< Ipopt wall time [ms]
  int intervals = 0, substeps = 0;
  std::string hessian = "limited-memory";  ///< or "finite-difference" (a spatial plan's)
  PlanMargins margins;
};

/// Plans the scenario's "planned" reference (s.reference.planner) for its planar or spatial
/// system from s.initial. Throws InputError naming the cause when the request cannot be met: a target
/// outside the free-floating reach (computeReach), a target configuration of the wrong size,
/// an obstacle over the start configuration or over the target point, a manipulability
/// bound above the start's (or the target joint configuration's), or Ipopt finding no
/// feasible point (e.g. a torque limit too low for the duration).
PlanResult planTrajectory(const Scenario& s, const PlannerOptions& options = {});

/// The constraints' worst margins of a plan against the scenario's planner settings (which
/// may differ from the ones it was planned with, e.g. to show that an unconstrained plan
/// enters an obstacle), checked at the plan's nodes and `refine` points per substep.
PlanMargins planMargins(const Scenario& s, const PlanResult& plan, int refine = 8);

/// The plan as a reference: end-effector position, velocity and acceleration, joint angles,
/// rates and accelerations at every substep, the torques u_k as feed-forward; it holds the
/// final point (at rest, zero torque) for s.reference.hold seconds.
std::unique_ptr<Reference> plannedReference(const PlanResult& plan, const Scenario& s);

/// plan.csv (one row per node: t, the state, x_ee, y_ee, u1..un, with timeseries.csv's
/// column names; the last row's torque is zero, the arm at rest).
std::string planCsv(const Scenario& s, const PlanResult& plan);
/// plan.json: cost, effort, Ipopt status, iterations, solve time, the worst margins.
std::string planJson(const Scenario& s, const PlanResult& plan);
/// Writes plan.csv and plan.json into dir (created if missing), atomically. Throws InputError.
void writePlan(const std::string& dir, const Scenario& s, const PlanResult& plan);

/// Serves "planned" references to makeReference and makeSpatialReference. Idempotent and thread
/// safe: call it from every entry point. The hook remembers its last few plans, so building
/// several simulations of the same planned scenario (e.g. NMPC and MSAC) plans once.
void registerPlanner();

/// One way from the start to the plan's end point and what it took. NaN marks a figure
/// the row does not have (a tracking error of the open-loop plan, anything of a run that
/// could not be made).
struct PlanComparisonRow {
  std::string label;
  /// False when the run could not be set up or stopped early (then `note` says why and
  /// the figures are NaN).
  bool ok = true;
  std::string note;
  bool tracked = false;            ///< a closed-loop run: tracking errors are measured
  double effort = NAN;             ///< ∫uᵀu dt [N² m² s]
  double max_abs_torque_Nm = NAN;  ///< over joints and time
  double rms_error_m = NAN, max_error_m = NAN;  ///< end effector against the tracked reference
  /// End effector at the end against the plan's final end-effector position [m] (the
  /// open-loop row: the planner's terminal error against its target).
  double terminal_error_m = NAN;
  /// min over time, links and keep-out zones of (segment-to-centre distance − radius) [m];
  /// negative: a link enters a zone. +inf without zones. The open-loop row's on the
  /// planner's fine grid, the tracked rows' at their control instants.
  double closest_approach_m = INFINITY;
  double control_period_s = NAN;  ///< of the tracked runs
  int control_failures = 0;  ///< control instants whose status was not Ok
};

/// The plan against the straight end-effector line to the same end point, both tracked by
/// the scenario's controller over the same duration from the same start.
struct PlanComparison {
  std::string scenario;    ///< the planned scenario's name
  std::string controller;  ///< the tracking controller's name ("NMPC", …)
  PlanComparisonRow open_loop;     ///< the plan's own torques, as the planner reports them
  PlanComparisonRow tracked_plan;  ///< the scenario as is, its controller tracking the plan
  PlanComparisonRow tracked_line;  ///< the same controller tracking the straight line
  /// The straight line's scenario as it ran: the planned scenario with a quintic polyline
  /// from the start to `line_end` in the planner's duration, the same hold and controller.
  Scenario line_scenario;
  /// The start's and the plan's final end-effector position [m] (two or three coordinates).
  VectorXd line_start, line_end;
  double duration_s = 0, hold_s = 0;
  /// The straight end-effector segment's own closest approach to the keep-out zones [m].
  double line_path_clearance_m = INFINITY;
  double obstacle_margin_m = 0;  ///< the clearance the planner keeps beyond each radius [m]
  /// (tracked plan − tracked line) / tracked line effort; NaN unless both runs completed.
  double effort_change = NAN;
  bool comparable() const { return tracked_plan.ok && tracked_line.ok; }
};

/// Runs the comparison for a plan of `planned` (reference.type "planned"): the tracked-plan
/// run follows exactly this plan (it becomes the one the "planned" hook serves for the
/// scenario). A run that cannot be set up or faults is reported in its row, never thrown.
/// Throws InputError if `planned` is not a planned scenario or the plan is empty.
PlanComparison comparePlanWithLine(const Scenario& planned, const PlanResult& plan);

/// comparison.md: the three rows as a table and a sentence on which path costs less effort
/// tracked by the same controller and whether the line enters a keep-out zone.
std::string planComparisonMarkdown(const PlanComparison& c);
/// Writes comparison.md into dir (created if missing), atomically. Throws InputError.
void writePlanComparison(const std::string& dir, const PlanComparison& c);

/// √det(J Jᵀ) of the translational rows J (2 x n) of the dynamic Jacobian at q (size nv);
/// |J| for a single joint.
double manipulability(const SystemParams& sys, const VectorXd& q);

}  // namespace spacearm
