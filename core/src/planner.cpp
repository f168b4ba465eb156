// The optimal trajectory planner: checks the request, builds the multiple-shooting
// transcription and its starting point, solves it (planner_ipopt.cpp), and turns the
// solution into a reference, margins and result files.
#include <spacearm/files.hpp>
#include <spacearm/planner.hpp>

#include "planner_guess.hpp"
#include "planner_solution.hpp"
#include "planner_spatial.hpp"
#include "planner_text.hpp"
#include "planner_transcription.hpp"

#include <spacearm/dynamics_impl.hpp>
#include <spacearm/reach.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/spatial_simulation.hpp>

#include <nlohmann/json.hpp>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <iomanip>
#include <mutex>
#include <random>
#include <sstream>

namespace spacearm {

namespace {

namespace fs = std::filesystem;

using planning::fixed;
using planning::kPlannerKey;

/// The link segments [a_i, b_i] of configuration q.
std::vector<std::pair<Vector2d, Vector2d>> linkSegments(const SystemParams& sys, const VectorXd& q) {
  const Kinematics k = kinematics(sys, q);
  std::vector<std::pair<Vector2d, Vector2d>> seg;
  for (int i = 0; i < sys.joints(); ++i) seg.emplace_back(k.joints[i], i + 1 < sys.joints() ? k.joints[i + 1] : k.ee);
  return seg;
}

/// Refuses requests that cannot be met, naming the cause (InputError).
void checkRequest(const Scenario& s) {
  const SystemParams& sys = s.system;
  const PlannerSpec& P = s.reference.planner;
  const int n = sys.joints(), nv = sys.dofs();
  try {
    sys.validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("system: ") + e.what());
  }
  if (s.initial.q.size() != nv || s.initial.v.size() != nv)
    throw InputError("initial_state: expected " + std::to_string(nv) + " positions and velocities, got " +
                     std::to_string(s.initial.q.size()) + " and " + std::to_string(s.initial.v.size()));
  if (sys.torque_limit.size() != n)
    throw InputError("system.torque_limit: expected " + std::to_string(n) + " values, got " + std::to_string(sys.torque_limit.size()));
  if (!(P.duration > 0) || !std::isfinite(P.duration)) throw InputError(std::string(kPlannerKey) + ".duration: expected a positive number of seconds");
  if (P.intervals < 1) throw InputError(std::string(kPlannerKey) + ".intervals: expected at least 1");
  if (P.obstacle_margin < 0) throw InputError(std::string(kPlannerKey) + ".obstacle_margin: expected a non-negative clearance");
  const VectorXd& q0 = s.initial.q;
  if (P.target_is_ee) {
    // The arm is mounted on the satellite's surface: nearer its centre than the mount is
    // inside the body.
    const Vector2d base = q0.head<2>();
    const double body = sys.satellite.mount.norm();
    if ((P.target_ee - base).norm() < body)
      throw InputError(std::string(kPlannerKey) + ".target.ee: " + fixed(P.target_ee) + " m lies inside the satellite: it is " +
                       fixed((P.target_ee - base).norm()) + " m from the satellite's centre " + fixed(base) +
                       ", nearer than the arm's mount (" + fixed(body) + " m)");
    const Momentum p0 = momentum(sys, q0, s.initial.v);
    if (p0.linear.norm() < 1e-9 && std::abs(p0.angular) < 1e-9) {
      const Reach reach = computeReach(sys, q0);
      const double d = (P.target_ee - reach.centre).norm();
      if (!reach.contains(P.target_ee))
        throw InputError(std::string(kPlannerKey) + ".target.ee: " + fixed(P.target_ee) + " m is out of reach: it is " + fixed(d) +
                         " m from the system's centre of mass " + fixed(reach.centre) +
                         ", and the free-floating arm reaches only " + fixed(reach.r_min) + " to " + fixed(reach.r_max) + " m from it");
    }
  } else if (P.target_joints.size() != n) {
    throw InputError(std::string(kPlannerKey) + ".target.joints: expected " + std::to_string(n) + " joint angles, got " +
                     std::to_string(P.target_joints.size()));
  }
  const auto seg = linkSegments(sys, q0);
  for (size_t o = 0; o < P.obstacles.size(); ++o) {
    const Obstacle& ob = P.obstacles[o];
    const double R = ob.radius + P.obstacle_margin;
    const std::string key = std::string(kPlannerKey) + ".obstacles." + std::to_string(o);
    for (int i = 0; i < n; ++i) {
      const double d = pointSegmentDistance(seg[i].first, seg[i].second, ob.centre);
      if (d < R)
        throw InputError(key + ": the keep-out zone at " + fixed(ob.centre) + " (radius " + fixed(ob.radius) + " m + margin " +
                         fixed(P.obstacle_margin) + " m) covers link " + std::to_string(i + 1) +
                         " in the start configuration (" + fixed(d) + " m from its centre)");
    }
    if (P.target_is_ee && (P.target_ee - ob.centre).norm() < R)
      throw InputError(key + ": the target " + fixed(P.target_ee) + " m lies inside the keep-out zone at " + fixed(ob.centre) +
                       " (radius " + fixed(ob.radius) + " m + margin " + fixed(P.obstacle_margin) + " m)");
  }
  if (P.min_manipulability > 0) {
    const double w0 = manipulability(sys, q0);
    if (w0 < P.min_manipulability)
      throw InputError(std::string(kPlannerKey) + ".min_manipulability: " + fixed(P.min_manipulability, 4) +
                       " cannot be met: the start configuration's manipulability is only " + fixed(w0, 4));
    if (!P.target_is_ee) {
      VectorXd qT = q0;
      qT.tail(n) = P.target_joints;
      const double wT = manipulability(sys, qT);
      if (wT < P.min_manipulability)
        throw InputError(std::string(kPlannerKey) + ".min_manipulability: " + fixed(P.min_manipulability, 4) +
                         " cannot be met: the target configuration's manipulability is only " + fixed(wT, 4));
    }
  }
}

planning::ProblemSpec problemSpec(const Scenario& s, int substeps) {
  const PlannerSpec& P = s.reference.planner;
  planning::ProblemSpec p;
  p.duration = P.duration;
  p.intervals = P.intervals;
  p.substeps = substeps;
  p.target_is_ee = P.target_is_ee;
  p.target_ee = P.target_ee;
  p.target_joints = P.target_joints;
  p.obstacles = P.obstacles;
  for (Obstacle& o : p.obstacles) o.radius += P.obstacle_margin;
  p.min_manipulability = P.min_manipulability;
  return p;
}

/// The starting point: a joint-space path from the start (straight, or through one via point
/// if the straight path enters a keep-out zone or a low-manipulability region), its final
/// angles adjusted so that the end effector reaches an ee target, followed with a quintic
/// time law while the base moves so that the momentum stays zero; torques by inverse
/// dynamics along it.
VectorXd initialGuess(const Scenario& s, const planning::Transcription& tr, const planning::ProblemSpec& spec) {
  const SystemParams& sys = s.system;
  const PlannerSpec& P = s.reference.planner;
  const int n = sys.joints(), nv = sys.dofs(), K = tr.K();
  const double T = P.duration, h = tr.h();
  const VectorXd& q0 = s.initial.q;
  constexpr int S = 200;
  const std::vector<VectorXd> pts =
      planning::jointWaypoints(sys, spec, q0, P.target_is_ee, P.target_ee, P.target_joints, S);
  const planning::JointPath path(pts);
  const std::vector<VectorXd> qs = planning::followPath(sys, q0, path, S);
  auto configAt = [&](double sigma) {
    const double x = std::clamp(sigma, 0.0, 1.0) * S;
    const int i = std::min(S - 1, static_cast<int>(x));
    return VectorXd(qs[i] + (x - i) * (qs[i + 1] - qs[i]));
  };
  std::vector<VectorXd> nq(K + 1), nvel(K + 1);
  for (int k = 0; k <= K; ++k) {
    const TimeLawSample law = evaluateTimeLaw(TimeLaw::Quintic, std::clamp(k * h / T, 0.0, 1.0));
    nq[k] = configAt(law.s);
    nvel[k] = planning::zeroMomentumVelocity(sys, nq[k], path.tangent(std::min(law.s, 1.0 - 1e-9)) * (law.ds / T));
  }
  nq[0] = q0;
  nvel[0] = s.initial.v;
  if (!P.target_is_ee) nq[K].tail(n) = P.target_joints;
  nvel[K].setZero();
  VectorXd z = VectorXd::Zero(tr.variables());
  for (int k = 0; k <= K; ++k) {
    z.segment(tr.stateOffset(k), nv) = nq[k];
    z.segment(tr.stateOffset(k) + nv, nv) = nvel[k];
  }
  for (int k = 0; k < K; ++k) {
    const VectorXd qm = 0.5 * (nq[k] + nq[k + 1]), vm = 0.5 * (nvel[k] + nvel[k + 1]);
    const VectorXd acc = (nvel[k + 1] - nvel[k]) / h;
    const VectorXd Q = massMatrix(sys, qm) * acc + biasForces(sys, qm, vm);
    z.segment(tr.controlOffset(k), n) = Q.tail(n).cwiseMax(-sys.torque_limit).cwiseMin(sys.torque_limit);
  }
  return z;
}

/// ee acceleration d/dt v_ee(q, v) = ∂v_ee/∂q v + ∂v_ee/∂v q̈, by a one-direction dual number.
Vector2d endEffectorAcceleration(const SystemParams& sys, const VectorXd& q, const VectorXd& v, const VectorXd& qdd) {
  using D1 = ad::Dual<1>;
  const int nv = sys.dofs();
  detail::Workspace<D1> ws(sys.joints());
  detail::Vec<D1> qd(nv), vd(nv);
  for (int i = 0; i < nv; ++i) {
    qd[i] = D1(q[i]);
    qd[i].der[0] = v[i];
    vd[i] = D1(v[i]);
    vd[i].der[0] = qdd[i];
  }
  const detail::V2<D1> ve = detail::endEffectorVelocity(sys, ws, qd, vd);
  return Vector2d(ve.x().der[0], ve.y().der[0]);
}

}  // namespace

namespace planning {
Vector2d endPoint(const SystemParams& sys, const VectorXd& q) { return endEffector(sys, q); }

VectorXd zeroMomentumVelocity(const SystemParams& sys, const VectorXd& q, const VectorXd& dq) {
  // The base rows of M q̇: linear momentum and angular momentum about the base.
  const MatrixXd M = massMatrix(sys, q);
  const int n = sys.joints();
  VectorXd v(3 + n);
  v.head<3>() = -M.topLeftCorner<3, 3>().ldlt().solve(M.topRightCorner(3, n) * dq);
  v.tail(n) = dq;
  return v;
}

VectorXd advance(const SystemParams&, const VectorXd& q, const VectorXd& v, double ds) { return q + ds * v; }
}  // namespace planning

double manipulability(const SystemParams& sys, const VectorXd& q) { return planning::manipulabilityMeasure(sys, q); }

PlanResult planTrajectory(const Scenario& s, const PlannerOptions& options) {
  if (s.spatial) return planSpatialTrajectory(s, options);
  checkRequest(s);
  const SystemParams& sys = s.system;
  const PlannerSpec& P = s.reference.planner;
  const int n = sys.joints(), nv = sys.dofs();
  const int M = planning::defaultSubsteps(P, options.substeps);
  const planning::ProblemSpec spec = problemSpec(s, M);
  VectorXd x0(2 * nv);
  x0 << s.initial.q, s.initial.v;
  planning::Transcription tr(sys, spec, x0);
  const VectorXd z0 = initialGuess(s, tr, spec);

  PlanResult r = planning::solvePlan(tr, z0, s, options, static_cast<int>(spec.obstacles.size()) * n, sys.torque_limit, nv, M);
  r.margins = planMargins(s, r);
  return r;
}

PlanMargins planMargins(const Scenario& s, const PlanResult& plan, int refine) {
  if (s.spatial) return spatialPlanMargins(s, plan, refine);
  const SystemParams& sys = s.system;
  const PlannerSpec& P = s.reference.planner;
  const int n = sys.joints();
  PlanMargins mg;
  if (plan.states.empty()) return mg;
  mg.manipulability_min = INFINITY;
  ForwardDynamics fd(sys);
  auto check = [&](double t, const VectorXd& q) {
    const auto seg = linkSegments(sys, q);
    for (size_t o = 0; o < P.obstacles.size(); ++o)
      for (int i = 0; i < n; ++i) {
        const double c = pointSegmentDistance(seg[i].first, seg[i].second, P.obstacles[o].centre) - P.obstacles[o].radius;
        if (c < mg.obstacle_clearance_m) {
          mg.obstacle_clearance_m = c;
          mg.obstacle_index = static_cast<int>(o);
          mg.obstacle_link = i;
          mg.obstacle_time_s = t;
        }
      }
    const double w = manipulability(sys, q);
    if (w < mg.manipulability_min) {
      mg.manipulability_min = w;
      mg.manipulability_time_s = t;
    }
  };
  const int K = static_cast<int>(plan.torques.size());
  const int steps = std::max(1, plan.substeps) * std::max(1, refine);
  for (int k = 0; k < K; ++k) {
    const double h = plan.times[k + 1] - plan.times[k], dt = h / steps;
    State x = plan.states[k];
    for (int j = 0; j < steps; ++j) {
      check(plan.times[k] + j * dt, x.q);
      rk4Step(fd, x, plan.torques[k], dt);
    }
    const double gap = std::max((x.q - plan.states[k + 1].q).cwiseAbs().maxCoeff(),
                                (x.v - plan.states[k + 1].v).cwiseAbs().maxCoeff());
    mg.continuity_error = std::max(mg.continuity_error, gap);
  }
  const State& xT = plan.states.back();
  check(plan.times.back(), xT.q);
  mg.manipulability_margin = P.min_manipulability > 0 ? mg.manipulability_min - P.min_manipulability : INFINITY;
  mg.torque_margin_Nm = INFINITY;
  for (const VectorXd& u : plan.torques)
    for (int i = 0; i < n; ++i) {
      mg.torque_margin_Nm = std::min(mg.torque_margin_Nm, sys.torque_limit[i] - std::abs(u[i]));
      mg.max_abs_torque_Nm = std::max(mg.max_abs_torque_Nm, std::abs(u[i]));
    }
  if (P.target_is_ee) mg.terminal_position_error_m = (endEffector(sys, xT.q) - P.target_ee).norm();
  else if (P.target_joints.size() == n) mg.terminal_joint_error_rad = (xT.q.tail(n) - P.target_joints).cwiseAbs().maxCoeff();
  mg.terminal_velocity = xT.v.cwiseAbs().maxCoeff();
  return mg;
}

std::unique_ptr<Reference> plannedReference(const PlanResult& plan, const Scenario& s) {
  const SystemParams& sys = s.system;
  const int n = sys.joints(), K = static_cast<int>(plan.torques.size());
  if (plan.dense_states.size() < 2 || K < 1) throw InputError("reference: the plan is empty");
  ForwardDynamics fd(sys);
  std::vector<ReferencePoint> pts;
  pts.reserve(plan.dense_states.size() + 1);
  const double T = plan.times.back();
  int k = 0;
  VectorXd qdd;
  for (size_t i = 0; i < plan.dense_states.size(); ++i) {
    const double t = plan.dense_times[i];
    while (k + 1 < K && t >= plan.times[k + 1] - 1e-12) ++k;
    const bool last = i + 1 == plan.dense_states.size();
    const State& x = plan.dense_states[i];
    const VectorXd u = last ? VectorXd::Zero(n) : plan.torques[k];
    fd.compute(x.q, x.v, u, qdd);
    ReferencePoint p;
    p.t = t;
    p.has_ee = true;
    p.p = endEffector(sys, x.q);
    p.v = endEffectorVelocity(sys, x.q, x.v);
    p.a = last ? Vector2d::Zero() : endEffectorAcceleration(sys, x.q, x.v, qdd);
    p.has_joints = true;
    p.q = x.q.tail(n);
    p.dq = x.v.tail(n);
    p.ddq = last ? VectorXd::Zero(n) : VectorXd(qdd.tail(n));
    p.u_ff = u;
    pts.push_back(std::move(p));
  }
  if (s.reference.hold > 0) {
    ReferencePoint p = pts.back();
    p.t = T + s.reference.hold;
    p.v.setZero();
    p.dq.setZero();
    pts.push_back(std::move(p));
  }
  return std::make_unique<SampledReference>(std::move(pts));
}

std::string planCsv(const Scenario& s, const PlanResult& plan) {
  if (s.spatial) return spatialPlanCsv(s, plan);
  const SystemParams& sys = s.system;
  const int n = sys.joints(), K = static_cast<int>(plan.torques.size());
  std::ostringstream os;
  os << std::setprecision(10);
  os << stateCsvColumns(n) << ",x_ee,y_ee";
  for (int i = 1; i <= n; ++i) os << ",u" << i;
  os << "\n";
  for (size_t k = 0; k < plan.states.size(); ++k) {
    const State& x = plan.states[k];
    writeStateCsv(os, plan.times[k], x);
    const Vector2d ee = endEffector(sys, x.q);
    os << "," << ee.x() << "," << ee.y();
    for (int i = 0; i < n; ++i) os << "," << (static_cast<int>(k) < K ? plan.torques[k][i] : 0.0);
    os << "\n";
  }
  return os.str();
}

std::string planJson(const Scenario& s, const PlanResult& plan) {
  using nlohmann::json;
  const PlannerSpec& P = s.reference.planner;
  const PlanMargins& m = plan.margins;
  auto num = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
  json j;
  j["schema"] = "spacearm.plan/1";
  j["scenario"] = s.name;
  j["cost"] = plan.cost;
  j["effort"] = plan.effort;
  j["status"] = plan.status;
  j["converged"] = plan.converged;
  j["iterations"] = plan.iterations;
  j["solve_ms"] = plan.solve_ms;
  j["duration_s"] = plan.times.empty() ? 0.0 : plan.times.back();
  j["intervals"] = plan.intervals;
  j["substeps"] = plan.substeps;
  j["hessian"] = plan.hessian;
  const Vector3d& e3 = P.spatial_target_ee;
  const json ee = s.spatial ? json{e3.x(), e3.y(), e3.z()} : json{P.target_ee.x(), P.target_ee.y()};
  j["target"] = P.target_is_ee ? json{{"ee", ee}}
                               : json{{"joints", std::vector<double>(P.target_joints.data(), P.target_joints.data() + P.target_joints.size())}};
  json margins = {
      {"obstacle_clearance_m", num(m.obstacle_clearance_m)},
      {"obstacle_margin_required_m", P.obstacle_margin},
      {"manipulability_min", num(m.manipulability_min)},
      {"manipulability_bound", P.min_manipulability},
      {"manipulability_margin", num(m.manipulability_margin)},
      {"torque_margin_Nm", num(m.torque_margin_Nm)},
      {"max_abs_torque_Nm", m.max_abs_torque_Nm},
      {"terminal_position_error_m", m.terminal_position_error_m},
      {"terminal_joint_error_rad", m.terminal_joint_error_rad},
      {"terminal_velocity", m.terminal_velocity},
      {"continuity_error", m.continuity_error}};
  if (m.obstacle_index >= 0) {
    margins["obstacle_worst"] = {{"obstacle", m.obstacle_index}, {"link", m.obstacle_link + 1}, {"t_s", m.obstacle_time_s}};
  }
  margins["manipulability_worst_t_s"] = m.manipulability_time_s;
  j["margins"] = margins;
  return j.dump(2) + "\n";
}

void writePlan(const std::string& dir, const Scenario& s, const PlanResult& plan) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw InputError(dir + ": cannot create the results folder" + (ec ? ": " + ec.message() : ""));
  const std::string csv = planCsv(s, plan), js = planJson(s, plan);
  writeFileAtomic((fs::path(dir) / "plan.csv").string(), csv);
  writeFileAtomic((fs::path(dir) / "plan.json").string(), js);
}

namespace {

/// The last few plans, keyed by what determines them (system, start, planner settings).
struct PlanCache {
  std::mutex mutex;
  std::deque<std::pair<std::string, std::shared_ptr<const PlanResult>>> entries;
  static constexpr size_t kSize = 4;
};
PlanCache& planCache() {
  static PlanCache c;
  return c;
}

std::string planKey(const Scenario& s) {
  Scenario k;
  k.name = "";
  k.system = s.system;
  k.spatial = s.spatial;
  k.initial = s.initial;
  k.reference = s.reference;
  k.reference.hold = 0;
  k.reference.feedforward = true;
  return scenarioToJson(k);
}

/// Makes `plan` the one served for its key, replacing an earlier one.
void rememberPlan(const std::string& key, std::shared_ptr<const PlanResult> plan) {
  PlanCache& c = planCache();
  std::lock_guard<std::mutex> lock(c.mutex);
  c.entries.erase(std::remove_if(c.entries.begin(), c.entries.end(), [&](const auto& e) { return e.first == key; }),
                  c.entries.end());
  c.entries.emplace_back(key, std::move(plan));
  if (c.entries.size() > PlanCache::kSize) c.entries.pop_front();
}

/// The plan of s: the one remembered for its key, or a new one (then remembered).
std::shared_ptr<const PlanResult> cachedPlan(const Scenario& s) {
  const std::string key = planKey(s);
  PlanCache& c = planCache();
  {
    std::lock_guard<std::mutex> lock(c.mutex);
    for (const auto& e : c.entries)
      if (e.first == key) return e.second;
  }
  auto plan = std::make_shared<const PlanResult>(planTrajectory(s));
  rememberPlan(key, plan);
  return plan;
}

}  // namespace

void registerPlanner() {
  static std::once_flag once;
  std::call_once(once, [] {
    registerReference("planned", [](const Scenario& s) { return plannedReference(*cachedPlan(s), s); });
    registerSpatialReference("planned", [](const Scenario& s) { return spatialPlannedReference(*cachedPlan(s), s); });
  });
}

namespace {

/// A closed-loop run of s, its figures against the plan's end point; failures become the
/// row's note.
PlanComparisonRow trackedRow(const Scenario& s, const VectorXd& end_point) {
  if (s.spatial) return spatialTrackedRow(s, end_point);
  PlanComparisonRow row;
  row.tracked = true;
  try {
    Simulation sim(s);
    sim.run();
    const Metrics m = sim.metrics();
    row.control_failures = m.failures;
    if (!sim.fault().empty()) {
      row.ok = false;
      row.note = "the run stopped: " + sim.fault();
      return row;
    }
    row.effort = m.effort;
    row.max_abs_torque_Nm = m.max_abs_torque_Nm.size() ? m.max_abs_torque_Nm.maxCoeff() : 0.0;
    row.rms_error_m = m.rms_error_m;
    row.max_error_m = m.max_error_m;
    row.terminal_error_m = (endEffector(s.plantSystem(), sim.state().q) - end_point).norm();
    row.closest_approach_m = m.obstacle_clearance_m;
    row.control_period_s = sim.controlPeriod();
    if (m.failures > 0)
      row.note = "the controller failed at " + std::to_string(m.failures) + " of " + std::to_string(m.steps) + " control instants";
  } catch (const std::exception& e) {
    row.ok = false;
    row.note = std::string("the run could not be made: ") + e.what();
  }
  return row;
}

/// A figure for the table: "—" where the row has none.
std::string cell(double x, int digits = 4) {
  if (std::isnan(x)) return "—";
  if (std::isinf(x)) return x > 0 ? "no zones" : "−inf";
  std::ostringstream os;
  os << std::setprecision(digits) << x;
  return os.str();
}

/// A table cell holds no '|' (a failure message might).
std::string escapeCell(std::string text) {
  for (size_t i = 0; (i = text.find('|', i)) != std::string::npos; i += 2) text.replace(i, 1, "\\|");
  return text;
}

}  // namespace

PlanComparison comparePlanWithLine(const Scenario& planned, const PlanResult& plan) {
  if (planned.reference.type != "planned")
    throw InputError("reference.type: expected \"planned\" to compare a plan, got \"" + planned.reference.type + "\"");
  if (plan.states.size() < 2 || plan.torques.empty()) throw InputError("reference: the plan is empty");
  registerPlanner();
  const PlannerSpec& P = planned.reference.planner;

  PlanComparison c;
  c.scenario = planned.name;
  c.controller = controllerDisplayName(planned.controller);
  auto endOf = [&](const State& x) -> VectorXd {
    if (planned.spatial) return planning::endPoint(*planned.spatial, x.q);
    return planning::endPoint(planned.system, x.q);
  };
  c.line_start = endOf(plan.states.front());
  c.line_end = endOf(plan.states.back());
  c.duration_s = plan.times.back();
  c.hold_s = planned.reference.hold;
  c.obstacle_margin_m = P.obstacle_margin;
  for (const Obstacle& o : P.obstacles)
    c.line_path_clearance_m =
        std::min(c.line_path_clearance_m, pointSegmentDistance(c.line_start, c.line_end, o.centre) - o.radius);
  for (const SphereObstacle& o : P.spatial_obstacles)
    c.line_path_clearance_m = std::min(
        c.line_path_clearance_m, detail::segmentDistance<double, 3>(Vector3d(c.line_start), Vector3d(c.line_end), o.centre) - o.radius);

  c.open_loop.label = "plan's own torques (open loop, the free path)";
  c.open_loop.note = "the planner's figures: its torques applied without feedback";
  c.open_loop.effort = plan.effort;
  c.open_loop.max_abs_torque_Nm = plan.margins.max_abs_torque_Nm;
  c.open_loop.terminal_error_m = P.target_is_ee ? plan.margins.terminal_position_error_m : 0.0;
  c.open_loop.closest_approach_m = plan.margins.obstacle_clearance_m;

  // The tracked run follows this very plan, not a fresh solve of the same request.
  rememberPlan(planKey(planned), std::make_shared<const PlanResult>(plan));
  c.tracked_plan = trackedRow(planned, c.line_end);
  c.tracked_plan.label = "plan tracked by " + c.controller;

  // Like for like: the same controller, start, end point, duration, hold and run length;
  // only the path differs.
  Scenario line = planned;
  line.name = planned.name + "_straight_line";
  line.reference.type = "polyline";
  line.reference.start.reset();  // from the start's end effector
  if (planned.spatial) line.reference.spatial_waypoints = {c.line_end};
  else line.reference.waypoints = {c.line_end};
  line.reference.segment_durations = {c.duration_s};
  line.reference.time_law = TimeLaw::Quintic;
  line.reference.hold = planned.reference.hold;
  c.line_scenario = line;
  c.tracked_line = trackedRow(line, c.line_end);
  c.tracked_line.label = "straight line tracked by " + c.controller;

  if (c.comparable() && c.tracked_line.effort > 0)
    c.effort_change = (c.tracked_plan.effort - c.tracked_line.effort) / c.tracked_line.effort;
  return c;
}

std::string planComparisonMarkdown(const PlanComparison& c) {
  std::ostringstream os;
  os << "# " << (c.scenario.empty() ? std::string("plan") : c.scenario) << ": the plan against a straight line\n\n"
     << "From the start's end-effector position " << fixed(c.line_start) << " m to the plan's end point " << fixed(c.line_end)
     << " m in " << cell(c.duration_s) << " s, held " << cell(c.hold_s)
     << " s. Both tracked rows run the same controller (" << c.controller
     << ") for the same time; only the path differs.\n\n"
     << "| path | effort [N² m² s] | max abs(u) [N m] | rms error [m] | max error [m] | terminal error [m] | "
        "closest approach [m] | note |\n"
     << "|---|---:|---:|---:|---:|---:|---:|---|\n";
  for (const PlanComparisonRow* r : {&c.open_loop, &c.tracked_plan, &c.tracked_line}) {
    const bool figures = r->ok;
    os << "| " << escapeCell(r->label) << " | " << cell(r->effort) << " | " << cell(r->max_abs_torque_Nm) << " | "
       << cell(r->rms_error_m, 3) << " | " << cell(r->max_error_m, 3) << " | " << cell(r->terminal_error_m, 3) << " | "
       << (figures ? cell(r->closest_approach_m) : "—") << " | " << escapeCell(r->note) << " |\n";
  }
  const double period = c.tracked_plan.ok ? c.tracked_plan.control_period_s : c.tracked_line.control_period_s;
  if (!std::isinf(c.line_path_clearance_m) && std::isfinite(period))
    os << "\nClosest approach: of the links to the keep-out zones' rims, the open loop's on the planner's fine grid, the "
          "tracked runs' at their control instants (every "
       << cell(period) << " s).\n";
  os << "\n";
  if (c.comparable() && std::isfinite(c.effort_change)) {
    const bool plan_cheaper = c.tracked_plan.effort < c.tracked_line.effort;
    os << "Tracked by " << c.controller << ", the plan costs " << cell(c.tracked_plan.effort) << " N² m² s of effort and the "
       << "straight line " << cell(c.tracked_line.effort) << ": the plan costs " << fixed(std::abs(100 * c.effort_change), 1)
       << " % " << (plan_cheaper ? "less" : "more") << " than the straight line.";
  } else {
    os << "No like-for-like comparison: " << (c.tracked_plan.ok ? "" : "the tracked plan's run failed")
       << (!c.tracked_plan.ok && !c.tracked_line.ok ? " and " : "") << (c.tracked_line.ok ? "" : "the straight line's run failed")
       << ".";
  }
  if (std::isinf(c.line_path_clearance_m)) {
    os << " The scenario has no keep-out zones.\n";
  } else {
    os << " The straight end-effector line " << (c.line_path_clearance_m < 0 ? "passes through" : "stays out of")
       << " the keep-out zones (closest approach " << cell(c.line_path_clearance_m) << " m";
    if (c.obstacle_margin_m > 0) os << "; the planner keeps " << cell(c.obstacle_margin_m) << " m";
    os << ")";
    if (c.tracked_line.ok)
      os << "; tracking it, the arm's links " << (c.tracked_line.closest_approach_m < 0 ? "enter a keep-out zone" : "stay out of them")
         << " (closest approach " << cell(c.tracked_line.closest_approach_m) << " m)";
    os << ".\n";
  }
  return os.str();
}

void writePlanComparison(const std::string& dir, const PlanComparison& c) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw InputError(dir + ": cannot create the results folder" + (ec ? ": " + ec.message() : ""));
  writeFileAtomic((fs::path(dir) / "comparison.md").string(), planComparisonMarkdown(c));
}

}  // namespace spacearm
