#include <spacearm/parameters.hpp>

#include <cmath>
#include <iomanip>
#include <map>
#include <sstream>

namespace spacearm {

namespace {

using Type = Parameter::Type;
constexpr double kInf = std::numeric_limits<double>::infinity();


/// A declaration under construction: key, group, label, unit and the accessors, then the
/// range, choices, documentation and applicability.
class Declare {
 public:
  explicit Declare(std::vector<Parameter>& out) : out_(out) {}

  Parameter& number(const std::string& key, const std::string& group, const std::string& label,
                    const std::string& unit, std::function<double&(Scenario&)> field) {
    Parameter& p = add(key, Type::Number, group, label, unit);
    p.get = [field](const Scenario& s) { return field(const_cast<Scenario&>(s)); };
    p.set = [field](Scenario& s, double v) { field(s) = v; };
    return p;
  }
  Parameter& integer(const std::string& key, const std::string& group, const std::string& label,
                     std::function<int&(Scenario&)> field) {
    Parameter& p = add(key, Type::Integer, group, label, "");
    p.get = [field](const Scenario& s) { return double(field(const_cast<Scenario&>(s))); };
    p.set = [field](Scenario& s, double v) { field(s) = static_cast<int>(v); };
    p.min = 1;
    return p;
  }
  Parameter& boolean(const std::string& key, const std::string& group, const std::string& label,
                     std::function<bool&(Scenario&)> field) {
    Parameter& p = add(key, Type::Boolean, group, label, "");
    p.get = [field](const Scenario& s) { return field(const_cast<Scenario&>(s)) ? 1.0 : 0.0; };
    p.set = [field](Scenario& s, double v) { field(s) = v > 0.5; };
    p.min = 0;
    p.max = 1;
    return p;
  }
  Parameter& choice(const std::string& key, const std::string& group, const std::string& label,
                    std::vector<std::string> values, std::vector<std::string> labels,
                    std::function<std::string(const Scenario&)> get, std::function<void(Scenario&, const std::string&)> set) {
    Parameter& p = add(key, Type::Choice, group, label, "");
    p.choices = std::move(values);
    p.choice_labels = std::move(labels);
    p.get_text = std::move(get);
    p.set_text = std::move(set);
    return p;
  }
  Parameter& text(std::function<std::string&(Scenario&)> field, const std::string& key, const std::string& group,
                  const std::string& label, std::vector<std::string> values, std::vector<std::string> labels) {
    return choice(key, group, label, std::move(values), std::move(labels),
                  [field](const Scenario& s) { return field(const_cast<Scenario&>(s)); },
                  [field](Scenario& s, const std::string& v) { field(s) = v; });
  }

 private:
  Parameter& add(const std::string& key, Type type, const std::string& group, const std::string& label,
                 const std::string& unit) {
    out_.emplace_back();
    Parameter& p = out_.back();
    p.key = key;
    p.type = type;
    p.group = group;
    p.label = label;
    p.unit = unit;
    return p;
  }
  std::vector<Parameter>& out_;
};

Parameter& positive(Parameter& p) {
  p.min = 0;
  p.min_exclusive = true;
  return p;
}
Parameter& nonNegative(Parameter& p) {
  p.min = 0;
  return p;
}
Parameter& doc(Parameter& p, const std::string& text) {
  p.doc = text;
  return p;
}

bool isNmpc(const Scenario& s) { return s.controller.type == "nmpc"; }
bool isMsac(const Scenario& s) { return s.controller.type == "msac"; }
std::function<bool(const Scenario&)> referenceIs(std::vector<std::string> types) {
  return [types](const Scenario& s) {
    for (const auto& t : types)
      if (s.reference.type == t) return true;
    return false;
  };
}

void declareController(Declare& d) {
  doc(d.text([](Scenario& s) -> std::string& { return s.controller.type; }, "controller.type", "Controller",
             "Controller", {"nmpc", "msac", "open_loop", "none"},
             {"NMPC", "MSAC", "Open loop (CSV)", "None (zero torque)"}),
      "nmpc, msac, open_loop (torques from controller.torques, a CSV file t,u1,...,un) or none");

  const std::string gn = "NMPC";
  auto nmpc = [](Parameter& p) -> Parameter& {
    p.applies = isNmpc;
    return p;
  };
  nmpc(doc(positive(d.number("controller.horizon", gn, "Horizon T", "s",
                             [](Scenario& s) -> double& { return s.controller.nmpc.horizon; })),
           "Prediction horizon (the paper: 1 s)"));
  nmpc(doc(d.integer("controller.intervals", gn, "Intervals N", [](Scenario& s) -> int& { return s.controller.nmpc.intervals; }),
           "Shooting intervals over the horizon (the paper: 20)"));
  auto weight = [&](const std::string& name, const std::string& label, const std::string& unit,
                    std::function<double&(Scenario&)> field, const std::string& text) {
    nmpc(doc(nonNegative(d.number("controller.weights." + name, gn, label, unit, std::move(field))), text));
  };
  weight("ee_position.x", "Weight e.e. position x", "1/m²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.ee_position.x(); }, "The paper's W (10)");
  weight("ee_position.y", "Weight e.e. position y", "1/m²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.ee_position.y(); }, "The paper's W (10)");
  weight("ee_velocity.x", "Weight e.e. velocity x", "s²/m²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.ee_velocity.x(); },
         "On the end effector's velocity error; damps the torques' alternation between nodes");
  weight("ee_velocity.y", "Weight e.e. velocity y", "s²/m²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.ee_velocity.y(); },
         "On the end effector's velocity error; damps the torques' alternation between nodes");
  weight("base_attitude", "Weight satellite attitude", "1/rad²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.base_attitude; },
         "On the satellite's attitude, held at its initial value");
  weight("base_rate", "Weight satellite rate", "s²/rad²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.base_rate; }, "On the satellite's angular rate");
  weight("joint_rates", "Weight joint rates", "s²/rad²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.joint_rates; },
         "On the joint rates (their reference's, for a joint motion)");
  weight("torques", "Weight torques", "1/(N·m)²", [](Scenario& s) -> double& { return s.controller.nmpc.weights.torques; },
         "On the torques' departure from the plan's feed-forward (zero without a plan)");
  weight("torque_increments", "Weight torque increments", "1/(N·m)²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.torque_increments; },
         "On each step of the torques, u_k − u_{k−1}, the first from the torque applied before");
  weight("torque_rate", "Weight torque rate", "s²/(N·m)²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.torque_rate; },
         "On ((u_k − u_{k−1})/Δt_k)²: Δt is the control period for the applied torque's step, T/N after it");
  weight("terminal", "Terminal weight factor", "",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.terminal; },
         "Factor on the last node's position and velocity weights");
  nmpc(doc(nonNegative(d.number("controller.torque_rate_limit", gn, "Torque rate limit", "N·m/s",
                                [](Scenario& s) -> double& { return s.controller.nmpc.torque_rate_limit; })),
           "Hard bound on each joint torque's rate, an actuator's slew limit (0: none): the applied torque's "
           "step over a control period and the plan's over T/N"));

  nmpc(doc(d.text([](Scenario& s) -> std::string& { return s.controller.nmpc.solver.method; }, "controller.solver.method",
                  gn, "Solver method", {"ipopt", "rti", "sqp"}, {"Ipopt", "RTI", "SQP"}),
           "ipopt: interior point, each call to convergence; rti: one Gauss–Newton SQP iteration per call, split "
           "into a preparation before the state is measured and a feedback once it is; sqp: the same QP iterated "
           "to convergence"));
  nmpc(doc(d.text([](Scenario& s) -> std::string& { return s.controller.nmpc.solver.budget; }, "controller.solver.budget",
                  gn, "Solver budget", {"iterations", "wall_clock"}, {"Iterations", "Wall clock"}),
           "iterations: max_iterations bounds a call and its time is only measured, so a run does not depend on "
           "the machine; wall_clock: max_time_ms is enforced (at most the control period)"));
  nmpc(doc(d.text([](Scenario& s) -> std::string& { return s.controller.nmpc.solver.prediction; },
                  "controller.solver.prediction", gn, "Prediction model", {"reduced", "full"}, {"Reduced", "Full"}),
           "reduced: base attitude, joint angles and rates with the momenta held (exact for a free-floating "
           "system); full: all 2(n+3) states. The exact Hessian needs full"));
  nmpc(doc(d.integer("controller.solver.max_iterations", gn, "Solver iterations per call",
                     [](Scenario& s) -> int& { return s.controller.nmpc.solver.max_iterations; }),
           "Iteration limit of one call"));
  nmpc(doc(d.integer("controller.solver.qp_max_iterations", gn, "QP iterations per call",
                     [](Scenario& s) -> int& { return s.controller.nmpc.solver.qp_max_iterations; }),
           "Active-set iterations of the box QP that RTI and SQP solve when a torque bound is active"));
  nmpc(doc(positive(d.number("controller.solver.max_time_ms", gn, "Solver time per call", "ms",
                             [](Scenario& s) -> double& { return s.controller.nmpc.solver.max_time_ms; })),
           "Enforced with the wall-clock budget, else only measured"));
  nmpc(doc(d.text([](Scenario& s) -> std::string& { return s.controller.nmpc.solver.hessian; }, "controller.solver.hessian",
                  gn, "Hessian", {"gauss_newton", "exact"}, {"Gauss–Newton", "Exact"}),
           "Ipopt's Hessian: Gauss–Newton, or exact (with prediction full)"));
  nmpc(doc(d.integer("controller.solver.substeps", gn, "RK4 substeps per interval",
                     [](Scenario& s) -> int& { return s.controller.nmpc.solver.substeps; }),
           "RK4 steps of the prediction model per shooting interval"));
  nmpc(doc(positive(d.number("controller.solver.tolerance", gn, "Solver tolerance", "",
                             [](Scenario& s) -> double& { return s.controller.nmpc.solver.tolerance; })),
           "Convergence tolerance of Ipopt and SQP"));
  nmpc(doc(d.boolean("controller.solver.delay_compensation", gn, "Delay compensation",
                     [](Scenario& s) -> bool& { return s.controller.nmpc.solver.delay_compensation; }),
           "With simulation.delay, plan from the state predicted at t + delay by the model driven by the "
           "torques already sent, instead of from the measured state"));

  const std::string gm = "MSAC";
  auto msac = [](Parameter& p) -> Parameter& {
    p.applies = isMsac;
    return p;
  };
  msac(doc(d.text([](Scenario& s) -> std::string& { return s.controller.msac.jacobian; }, "controller.jacobian", gm,
                  "Jacobian variant", {"dynamic_inverse", "dynamic_transpose", "geometric_inverse", "geometric_transpose"},
                  {"J_Dyn⁻¹  dynamic, inverse", "J_Dynᵀ  dynamic, transpose", "J_M⁻¹  geometric, inverse",
                   "J_Mᵀ  geometric, transpose"}),
           "Which Jacobian maps the task-space law to joint torques"));
  auto gain = [&](const std::string& name, const std::string& label, const std::string& unit,
                  std::function<double&(Scenario&)> field, const std::string& text) {
    msac(doc(nonNegative(d.number("controller.gains." + name, gm, label, unit, std::move(field))), text));
  };
  gain("kp0", "K_p0", "", [](Scenario& s) -> double& { return s.controller.msac.gains.kp0; }, "Fixed proportional gain");
  gain("kd0", "K_d0", "", [](Scenario& s) -> double& { return s.controller.msac.gains.kd0; }, "Fixed derivative gain");
  gain("alpha", "α (y_e = e_v + α e_p)", "1/s", [](Scenario& s) -> double& { return s.controller.msac.gains.alpha; },
       "Weight of the position error in the adaptation's output error");
  gain("sigma", "σ-modification", "1/s", [](Scenario& s) -> double& { return s.controller.msac.gains.sigma; },
       "Leakage that keeps the adaptive gains bounded");
  gain("gamma_pp", "Γ_pP", "", [](Scenario& s) -> double& { return s.controller.msac.gains.gamma_pp; },
       "Proportional adaptation of K_p");
  gain("gamma_pi", "Γ_pI", "", [](Scenario& s) -> double& { return s.controller.msac.gains.gamma_pi; },
       "Integral adaptation of K_p");
  gain("gamma_dp", "Γ_dP", "", [](Scenario& s) -> double& { return s.controller.msac.gains.gamma_dp; },
       "Proportional adaptation of K_d");
  gain("gamma_di", "Γ_dI", "", [](Scenario& s) -> double& { return s.controller.msac.gains.gamma_di; },
       "Integral adaptation of K_d");
  gain("damping", "DLS damping", "m", [](Scenario& s) -> double& { return s.controller.msac.gains.damping; },
       "Damped least squares near singularities");
  msac(doc(positive(d.number("controller.gains.period", gm, "MSAC period", "s",
                             [](Scenario& s) -> double& { return s.controller.msac.gains.period; })),
           "MSAC's own update period (it runs faster than the control period)"));
}

void declareSimulation(Declare& d) {
  const std::string gs = "Simulation";
  doc(positive(d.number("simulation.duration", gs, "Duration", "s", [](Scenario& s) -> double& { return s.simulation.duration; })),
      "Simulated time");
  doc(positive(d.number("simulation.step", gs, "Plant step (RK4)", "s", [](Scenario& s) -> double& { return s.simulation.step; })),
      "The plant's integration step");
  doc(positive(d.number("simulation.control_period", gs, "Control period", "s",
                        [](Scenario& s) -> double& { return s.simulation.control_period; })),
      "Zero-order hold between controller calls, a whole multiple of the plant step; NMPC re-plans every period");
  doc(positive(d.number("simulation.corner_window", gs, "Corner window", "s",
                        [](Scenario& s) -> double& { return s.simulation.corner_window; })),
      "Half-width of the windows around the reference's corners where the corner error is measured; also the "
      "start transient left out of the error after the start");
  doc(d.boolean("simulation.allow_unreachable", gs, "Allow unreachable reference",
                [](Scenario& s) -> bool& { return s.simulation.allow_unreachable; }),
      "Run (with a warning) even if the reference leaves the reachable annulus");
}

void declareReference(Declare& d) {
  const std::string gr = "Reference";
  doc(d.text([](Scenario& s) -> std::string& { return s.reference.type; }, "reference.type", gr, "Reference type",
             {"square", "circle", "polyline", "joint", "planned"},
             {"Square", "Circle", "Polyline", "Joint motion", "Optimal plan"}),
      "The end effector's path (square, circle, polyline), a joint motion, or the optimal planner's plan");
  doc(nonNegative(d.number("reference.hold", gr, "Hold at the end", "s", [](Scenario& s) -> double& { return s.reference.hold; })),
      "Time the reference rests at its end point");
  const auto square = referenceIs({"square"}), circle = referenceIs({"circle"});
  doc(positive(d.number("reference.side", gr, "Side", "m", [](Scenario& s) -> double& { return s.reference.side; })),
      "Square: side length")
      .applies = square;
  doc(positive(d.number("reference.side_duration", gr, "Time per side", "s",
                        [](Scenario& s) -> double& { return s.reference.side_duration; })),
      "Square: time along each side, at constant speed")
      .applies = square;
  doc(d.number("reference.heading_deg", gr, "First side heading", "deg",
               [](Scenario& s) -> double& { return s.reference.heading_deg; }),
      "Square: direction of the first side (180 = along −x)")
      .applies = square;
  doc(positive(d.number("reference.radius", gr, "Radius", "m", [](Scenario& s) -> double& { return s.reference.radius; })),
      "Circle: radius")
      .applies = circle;
  doc(positive(d.number("reference.period", gr, "Period", "s", [](Scenario& s) -> double& { return s.reference.period; })),
      "Circle: time per turn")
      .applies = circle;
  doc(d.number("reference.centre_deg", gr, "Centre direction", "deg",
               [](Scenario& s) -> double& { return s.reference.centre_deg; }),
      "Circle: direction from the start point to the centre")
      .applies = circle;
  doc(d.choice(
          "reference.direction", gr, "Direction", {"ccw", "cw"}, {"Counter-clockwise", "Clockwise"},
          [](const Scenario& s) { return std::string(s.reference.ccw ? "ccw" : "cw"); },
          [](Scenario& s, const std::string& v) { s.reference.ccw = v == "ccw"; }),
      "Square and circle: the sense of travel")
      .applies = referenceIs({"square", "circle"});
  doc(positive(d.number("reference.speed", gr, "Speed", "m/s", [](Scenario& s) -> double& { return s.reference.speed; })),
      "Polyline: each segment takes its length over this speed (unless segment_durations are given)")
      .applies = referenceIs({"polyline"});
  doc(positive(d.number("reference.duration", gr, "Motion time", "s", [](Scenario& s) -> double& { return s.reference.duration; })),
      "Joint motion: time to the target angles")
      .applies = referenceIs({"joint"});
  doc(d.choice(
          "reference.time_law", gr, "Time law", {"constant", "trapezoidal", "quintic"},
          {"Constant", "Trapezoidal", "Quintic"}, [](const Scenario& s) { return toString(s.reference.time_law); },
          [](Scenario& s, const std::string& v) { s.reference.time_law = timeLawFromString(v); }),
      "Polyline and joint motion: the progress along each segment in time")
      .applies = referenceIs({"polyline", "joint"});

  const std::string gp = "Planner";
  const auto planned = referenceIs({"planned"});
  doc(d.boolean("reference.feedforward", gp, "Feed-forward u_ref", [](Scenario& s) -> bool& { return s.reference.feedforward; }),
      "Add the plan's torques to the controller's (eq. 13)")
      .applies = planned;
  doc(positive(d.number("reference.planner.duration", gp, "Manoeuvre time", "s",
                        [](Scenario& s) -> double& { return s.reference.planner.duration; })),
      "Time of the planned manoeuvre")
      .applies = planned;
  doc(d.integer("reference.planner.intervals", gp, "Intervals", [](Scenario& s) -> int& { return s.reference.planner.intervals; }),
      "Collocation intervals of the plan")
      .applies = planned;
  doc(d.integer("reference.planner.max_iterations", gp, "Planner iterations",
                [](Scenario& s) -> int& { return s.reference.planner.max_iterations; }),
      "Ipopt's iteration limit for the plan")
      .applies = planned;
  doc(nonNegative(d.number("reference.planner.min_manipulability", gp, "Min. manipulability", "",
                           [](Scenario& s) -> double& { return s.reference.planner.min_manipulability; })),
      "Lower bound on the generalized Jacobian's manipulability along the plan")
      .applies = planned;
  doc(nonNegative(d.number("reference.planner.obstacle_margin", gp, "Obstacle margin", "m",
                           [](Scenario& s) -> double& { return s.reference.planner.obstacle_margin; })),
      "Clearance added to every keep-out zone's radius")
      .applies = planned;
}

std::vector<Parameter> declareAll() {
  std::vector<Parameter> out;
  Declare d(out);
  declareController(d);
  declareSimulation(d);
  declareReference(d);
  return out;
}

std::string number(double v) {
  if (v == kInf) return "∞";
  std::ostringstream os;
  os << std::setprecision(10) << v;
  return os.str();
}

}  // namespace

std::string Parameter::name() const {
  const int c = component();
  const std::string k = c >= 0 ? key.substr(0, key.size() - 2) : key;
  return k.substr(k.rfind('.') + 1);
}

std::string Parameter::section() const {
  const int c = component();
  const std::string k = c >= 0 ? key.substr(0, key.size() - 2) : key;
  const auto dot = k.rfind('.');
  return dot == std::string::npos ? std::string() : k.substr(0, dot);
}

int Parameter::component() const {
  if (type != Type::Number || key.size() < 2) return -1;
  const std::string tail = key.substr(key.size() - 2);
  return tail == ".x" ? 0 : tail == ".y" ? 1 : -1;
}

std::string Parameter::checkRange(double v) const {
  const bool low = min_exclusive ? !(v > min) : v < min;
  if (!low && !(v > max)) return {};
  if (max == kInf && min == 0) return min_exclusive ? "a positive number" : "a non-negative number";
  if (max == kInf) return std::string("a number ") + (min_exclusive ? "> " : ">= ") + number(min);
  return "a number in " + std::string(min_exclusive ? "(" : "[") + number(min) + ", " + number(max) + "]";
}

std::string Parameter::rangeText() const {
  if (type == Type::Choice || type == Type::Boolean) return "";
  if (min == -kInf && max == kInf) return "any";
  if (max == kInf) return (min_exclusive ? "> " : "≥ ") + number(min);
  return number(min) + " … " + number(max);
}

std::string Parameter::valueText(const Scenario& s) const {
  switch (type) {
    case Type::Choice: return get_text(s);
    case Type::Boolean: return get(s) > 0.5 ? "true" : "false";
    default: return number(get(s));
  }
}

const std::vector<Parameter>& scenarioParameters() {
  static const std::vector<Parameter> all = declareAll();
  return all;
}

const Parameter* findParameter(const std::string& key) {
  static const std::map<std::string, const Parameter*> index = [] {
    std::map<std::string, const Parameter*> m;
    for (const Parameter& p : scenarioParameters()) m[p.key] = &p;
    return m;
  }();
  auto it = index.find(key);
  return it == index.end() ? nullptr : it->second;
}

std::string parametersMarkdown() {
  std::ostringstream os;
  os << "# Scenario parameters\n\n"
        "Generated by `spacearm-cli schema` from the parameters' declarations; do not edit by hand.\n\n"
        "Each key is a path in the scenario file (`\"schema\": \"spacearm.scenario/1\"`) and in\n"
        "`--set key.path=value`. A key that does not apply to the scenario (an NMPC weight under\n"
        "MSAC, say) is an unknown key. The default is the value taken when the key is absent;\n"
        "`.x` and `.y` are the two entries of an array `[x, y]`. The system, plant, initial state,\n"
        "keep-out zones, waypoints, delay and disturbances are described in the README.\n";
  const Scenario defaults;
  std::string group;
  for (const Parameter& p : scenarioParameters()) {
    if (p.group != group) {
      group = p.group;
      os << "\n## " << group << "\n\n| key | type | unit | range | default | |\n|---|---|---|---|---|---|\n";
    }
    std::string type;
    switch (p.type) {
      case Parameter::Type::Number: type = "number"; break;
      case Parameter::Type::Integer: type = "integer"; break;
      case Parameter::Type::Boolean: type = "boolean"; break;
      case Parameter::Type::Choice: {
        for (const auto& c : p.choices) type += (type.empty() ? "" : ", ") + ("`" + c + "`");
        break;
      }
    }
    os << "| `" << p.key << "` | " << type << " | " << p.unit << " | " << p.rangeText() << " | "
       << (p.type == Parameter::Type::Choice ? "`" + p.valueText(defaults) + "`" : p.valueText(defaults)) << " | "
       << p.doc << " |\n";
  }
  return os.str();
}

}  // namespace spacearm
