#include <spacearm/controller.hpp>
#include <spacearm/parameter_declarer.hpp>
#include <spacearm/parameters.hpp>

#include <cmath>
#include <deque>
#include <mutex>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

namespace spacearm {

namespace {

using Type = Parameter::Type;
constexpr double kInf = std::numeric_limits<double>::infinity();


using Declare = ParameterDeclarer;
Parameter& doc(Parameter& p, const std::string& text) { return documented(p, text); }

std::function<bool(const Scenario&)> referenceIs(std::vector<std::string> types) {
  return [types](const Scenario& s) {
    for (const auto& t : types)
      if (s.reference.type == t) return true;
    return false;
  };
}

void declareController(Declare& d) {
  // The type's choices are the registered controllers', then the two the simulator serves.
  std::vector<std::string> types, labels;
  std::string described;
  for (const ControllerType& t : registeredControllerTypes()) {
    types.push_back(t.type);
    labels.push_back(t.label);
    described += t.type + " (" + t.doc + "), ";
  }
  types.insert(types.end(), {"open_loop", "none"});
  labels.insert(labels.end(), {"Open loop (CSV)", "None (zero torque)"});
  doc(d.text([](Scenario& s) -> std::string& { return s.controller.type; }, "controller.type", "Controller",
             "Controller", types, labels),
      described + "open_loop (torques from controller.torques, a CSV file t,u1,...,un) or none");
  // Each type's own section, declared with its factory, applies to that type alone.
  for (const ControllerType& t : registeredControllerTypes()) {
    if (!t.parameters) continue;
    std::vector<Parameter> own;
    Declare section(own);
    t.parameters(section);
    for (Parameter& p : own) {
      p.applies = [type = t.type, also = p.applies](const Scenario& s) {
        return s.controller.type == type && (!also || also(s));
      };
      d.adopt(std::move(p));
    }
  }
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
  doc(nonNegative(d.number("simulation.singularity_warning", gs, "Singularity warning below", "m/rad",
                           [](Scenario& s) -> double& { return s.simulation.singularity_warning; })),
      "Warn before a run whose reference leads the free-floating arm's σ_min(J*) below this (a dynamic "
      "singularity ahead); 0: never");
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

  auto joints = [](const Scenario& s) { return s.joints(); };
  Parameter& target = doc(d.vectorAt("reference.target.*", gr, "Target θ_{i}", "rad", joints,
                                     [](Scenario& s) -> VectorXd& { return s.reference.target_joints; }),
                          "Joint motion: the target angles");
  target.applies = referenceIs({"joint"});
  target.required = true;

  const std::string gp = "Planner";
  const auto planned = referenceIs({"planned"});
  auto toPoint = [planned](bool ee) {
    return [planned, ee](const Scenario& s) { return planned(s) && s.reference.planner.target_is_ee == ee; };
  };
  // A spatial target has a third coordinate, z.
  for (int k = 0; k < 3; ++k) {
    const std::string axis(1, "xyz"[k]);
    Parameter& p = doc(d.number("reference.planner.target.ee." + axis, gp, "Target " + axis, "m",
                                [k](Scenario& s) -> double& {
                                  PlannerSpec& P = s.reference.planner;
                                  return s.spatial ? P.spatial_target_ee[k] : P.target_ee[k];
                                }),
                       k < 2 ? "The end effector's target (or, instead, target.joints: the joint angles)"
                             : "A spatial system's target: its third coordinate");
    p.applies = [k, point = toPoint(true)](const Scenario& s) { return point(s) && (k < 2 || s.spatial.has_value()); };
    p.required = true;
  }
  Parameter& target_joints = doc(d.vectorAt("reference.planner.target.joints.*", gp, "Target θ_{i}", "rad", joints,
                                            [](Scenario& s) -> VectorXd& { return s.reference.planner.target_joints; }),
                                 "The joint angles to reach (instead of target.ee)");
  target_joints.applies = toPoint(false);
  target_joints.required = true;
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

/// The model's (`system`) or the plant's parameters: the same keys, the plant's only when
/// it differs from the model and each defaulting to the model's value.
void declareSystem(Declare& d, bool plant) {
  const std::string prefix = plant ? "plant" : "system";
  const std::string gsat = plant ? "Plant mismatch" : "Satellite", glink = plant ? "Plant mismatch" : "Link {i}";
  const std::string who = plant ? "Plant " : "", whose = plant ? "Plant link {i} " : "";
  auto sys = [plant](Scenario& s) -> SystemParams& { return plant ? *s.plant : s.system; };
  // The satellite's and the links' masses and the torque limits are the same quantities in
  // a spatial system: the model's declarations serve both dimensions.
  auto joints = [plant](const Scenario& s) {
    if (plant) return s.plant ? s.plant->joints() : s.spatial_plant ? s.spatial_plant->joints() : 0;
    return s.joints();
  };
  // The spatial system (or plant) of a spatial scenario, for the quantities both dimensions have.
  auto spatialOf = [plant](Scenario& s) -> SpatialSystem* {
    if (plant) return s.spatial_plant ? &*s.spatial_plant : nullptr;
    return s.spatial ? &*s.spatial : nullptr;
  };
  std::function<bool(const Scenario&)> applies;
  if (plant) applies = [](const Scenario& s) { return s.plant.has_value() || s.spatial_plant.has_value(); };
  auto finish = [&](Parameter& p, const std::string& text, const std::string& def = {}) -> Parameter& {
    p.doc = text;
    p.applies = applies;
    p.default_text = plant ? "the model's" : def;
    return p;
  };
  finish(positive(d.number(prefix + ".satellite.mass", gsat, who + (plant ? "satellite mass m_s" : "Satellite mass m_s"), "kg",
                           [sys, spatialOf](Scenario& s) -> double& {
                             SpatialSystem* spatial = spatialOf(s);
                             return spatial ? spatial->satellite.mass : sys(s).satellite.mass;
                           })),
         plant ? "The satellite's mass" : "The satellite's mass (required in a spatial system)");
  finish(positive(d.number(prefix + ".satellite.inertia", gsat,
                           who + (plant ? "satellite inertia I_s" : "Satellite inertia I_s"), "kg·m²",
                           [sys](Scenario& s) -> double& { return sys(s).satellite.inertia; })),
         "About the satellite's centre of mass");
  finish(d.number(prefix + ".satellite.mount.x", gsat, who + (plant ? "mount r_g x" : "Mount r_g x"), "m",
                  [sys](Scenario& s) -> double& { return sys(s).satellite.mount.x(); }),
         "The first joint in the satellite frame");
  finish(d.number(prefix + ".satellite.mount.y", gsat, who + (plant ? "mount r_g y" : "Mount r_g y"), "m",
                  [sys](Scenario& s) -> double& { return sys(s).satellite.mount.y(); }),
         "The first joint in the satellite frame");
  auto link = [&](const std::string& name, const std::string& label, const std::string& unit, double LinkParams::*field,
                  const std::string& text, double SpatialLink::*spatial = nullptr) -> Parameter& {
    // A field a spatial link has too (`spatial`) is the spatial system's in a spatial scenario.
    auto at = [sys, field, spatial, spatialOf](Scenario& s, int i) -> double& {
      if (spatial && spatialOf(s)) return spatialOf(s)->links[i].*spatial;
      return sys(s).links[i].*field;
    };
    Parameter& p = finish(
        positive(d.numberAt(
            prefix + ".links.*." + name, glink, whose + label, unit, joints,
            [at](const Scenario& s, int i) { return at(const_cast<Scenario&>(s), i); },
            [at](Scenario& s, int i, double v) { at(s, i) = v; })),
        text);
    p.required = !plant;
    return p;
  };
  link("mass", "mass m_{i}", "kg", &LinkParams::mass, "The link's mass", &SpatialLink::mass);
  link("inertia", "inertia I_{i}", "kg·m²", &LinkParams::inertia, "About the link's centre of mass");
  link("length", "length l_{i}", "m", &LinkParams::length, "Joint to the next joint (or the end effector)");
  Parameter& com = link("com", "centre of mass c_{i}", "m", &LinkParams::com,
                        "Distance of the centre of mass from the link's own joint, at most its length");
  com.min_exclusive = false;
  com.required = false;
  if (!plant) com.default_text = "l/2";
  Parameter& limit = finish(positive(d.numberAt(
                                prefix + ".torque_limit.*", glink, whose + "torque limit |u_{i}|", "N·m", joints,
                                [sys, spatialOf](const Scenario& s, int i) {
                                  SpatialSystem* spatial = spatialOf(const_cast<Scenario&>(s));
                                  const VectorXd& l = spatial ? spatial->torque_limit
                                                              : sys(const_cast<Scenario&>(s)).torque_limit;
                                  return i < l.size() ? l[i] : 50.0;
                                },
                                [sys, plant, spatialOf](Scenario& s, int i, double v) {
                                  if (SpatialSystem* spatial = spatialOf(s)) {
                                    VectorXd& l = spatial->torque_limit;
                                    if (l.size() != spatial->joints()) l = VectorXd::Constant(spatial->joints(), 50.0);
                                    l[i] = v;
                                    if (!plant && s.spatial_plant && s.spatial_plant->torque_limit.size() == l.size())
                                      s.spatial_plant->torque_limit[i] = v;
                                    return;
                                  }
                                  VectorXd& l = sys(s).torque_limit;
                                  if (l.size() != sys(s).joints()) l = VectorXd::Constant(sys(s).joints(), 50.0);
                                  l[i] = v;
                                  // The plant's actuators are the model's: a limit set on the
                                  // model holds for the plant the simulator clamps with.
                                  if (!plant && s.plant && s.plant->torque_limit.size() == l.size()) s.plant->torque_limit[i] = v;
                                })),
                            "The bound on the joint's torque; one number for every joint", "50");
  limit.fills = true;
}

/// A spatial configuration at rest: origin, identity attitude, joints at 0.
VectorXd spatialRest(int joints) {
  VectorXd q = VectorXd::Zero(7 + joints);
  q[3] = 1.0;
  return q;
}

void declareInitialState(Declare& d) {
  const std::string g = "Initial state";
  auto q = [](Scenario& s) -> VectorXd& { return s.initial.q; };
  auto v = [](Scenario& s) -> VectorXd& { return s.initial.v; };
  const char* base[3] = {"Satellite x_s", "Satellite y_s", "Satellite Θ_s"};
  const char* rates[3] = {"Satellite velocity ẋ_s", "Satellite velocity ẏ_s", "Satellite rate ω_s"};
  for (int k = 0; k < 3; ++k)
    doc(d.component("initial_state.base." + std::to_string(k), g, base[k], k < 2 ? "m" : "rad", 3, k, q),
        "The satellite's centre of mass and attitude at t = 0")
        .default_text = "0";
  // The joint angles and rates serve both dimensions.
  auto joints = [](const Scenario& s) { return s.joints(); };
  // The joints' entries of q and v follow the base's: three planar, seven (q) or six (v)
  // spatial.
  auto jointAt = [](std::function<VectorXd&(Scenario&)> x, bool is_q) {
    auto offset = [is_q](const Scenario& s) { return s.spatial ? (is_q ? 7 : 6) : 3; };
    return std::pair{[x, offset](const Scenario& s, int i) {
                       const VectorXd& v = x(const_cast<Scenario&>(s));
                       return offset(s) + i < v.size() ? v[offset(s) + i] : 0.0;
                     },
                     [x, offset, is_q](Scenario& s, int i, double value) {
                       VectorXd& v = x(s);
                       if (s.spatial) {
                         const int size = is_q ? s.spatial->configurations() : s.spatial->dofs();
                         if (v.size() != size) v = is_q ? spatialRest(s.spatial->joints()) : VectorXd::Zero(size);
                       } else if (v.size() != s.system.dofs()) {
                         v = VectorXd::Zero(s.system.dofs());
                       }
                       v[offset(s) + i] = value;
                     }};
  };
  auto [qget, qset] = jointAt(q, true);
  doc(d.numberAt("initial_state.joints.*", g, "Joint angle θ_{i}", "rad", joints, qget, qset), "The joint angles at t = 0")
      .default_text = "0";
  for (int k = 0; k < 3; ++k)
    doc(d.component("initial_state.base_velocity." + std::to_string(k), g, rates[k], k < 2 ? "m/s" : "rad/s", 3, k, v),
        "The satellite's velocity and angular rate at t = 0")
        .default_text = "0";
  auto [vget, vset] = jointAt(v, false);
  doc(d.numberAt("initial_state.joint_velocity.*", g, "Joint rate θ̇_{i}", "rad/s", joints, vget, vset),
      "The joint rates at t = 0")
      .default_text = "0";
}

void declareDisturbances(Declare& d) {
  const std::string g = "Disturbances";
  auto joints = [](const Scenario& s) { return s.joints(); };
  auto dofs = [](const Scenario& s) { return s.spatial ? s.spatial->dofs() : s.system.dofs(); };
  auto optional = [&](const std::string& name, const std::string& label, const std::string& unit,
                      std::function<int(const Scenario&)> entries, VectorXd DisturbanceSpec::*field,
                      const std::string& text) -> Parameter& {
    Parameter& p = doc(d.vectorAt("disturbances." + name + ".*", g, label, unit, entries,
                                  [field](Scenario& s) -> VectorXd& { return s.disturbances.*field; }),
                       text);
    p.present = [field](const Scenario& s) { return (s.disturbances.*field).size() > 0; };
    p.default_text = "none";
    return p;
  };
  nonNegative(optional("torque_noise_std", "torque noise σ_{i}", "N·m", joints, &DisturbanceSpec::torque_noise_std,
                       "White noise on each joint's torque, held over each plant step (standard deviation)"));
  positive(optional("torque_rate_limit", "actuator slew limit {i}", "N·m/s", joints, &DisturbanceSpec::torque_rate_limit,
                    "The fastest each actuator changes its torque: the command is reached at this slew rate"));
  nonNegative(optional("measurement_noise_std", "measurement noise σ_{i}", "", [dofs](const Scenario& s) { return 2 * dofs(s); },
                       &DisturbanceSpec::measurement_noise_std,
                       "Noise on q and v as the controller sees them (standard deviations in each coordinate's unit, q's then v's; "
                       "a spatial system's attitude noise is a rotation vector in the satellite frame, rad)"));
  Parameter& seed = doc(d.integer("disturbances.seed", g, "Noise seed",
                                  // an int may name an unsigned object
                                  [](Scenario& s) -> int& { return reinterpret_cast<int&>(s.disturbances.seed); }),
                        "Seed of the noise's random numbers");
  seed.min = 0;
  // Without a disturbance there is nothing the seed draws.
  seed.present = [](const Scenario& s) { return s.disturbances.any() || s.disturbances.seed != DisturbanceSpec().seed; };
}

bool isSpatial(const Scenario& s) { return s.spatial.has_value(); }

/// A spatial system's own parameters: the model's (`system`, required) or the plant's
/// (`plant`, each defaulting to the model's).
void declareSpatialSystem(Declare& d, bool plant) {
  const std::string prefix = plant ? "plant" : "system";
  const std::string gs = plant ? "Spatial plant mismatch" : "Spatial system",
                    gl = plant ? "Spatial plant mismatch" : "Spatial link {i}";
  const std::string who = plant ? "Plant " : "";
  const char* xyz[3] = {"x", "y", "z"};
  const char* tensor[6] = {"Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"};
  auto of = [plant](Scenario& s) -> SpatialSystem* {
    if (plant) return s.spatial_plant ? &*s.spatial_plant : nullptr;
    return s.spatial ? &*s.spatial : nullptr;
  };
  auto required = [plant](Parameter& p, const std::string& text) -> Parameter& {
    p.doc = text;
    p.required = !plant;
    if (plant) p.default_text = "the model's";
    p.applies = plant ? std::function<bool(const Scenario&)>([](const Scenario& s) { return s.spatial_plant.has_value(); })
                      : std::function<bool(const Scenario&)>(isSpatial);
    return p;
  };
  const std::string inertia_doc =
      "[Ixx, Iyy, Izz, Ixy, Ixz, Iyz] of the symmetric inertia tensor (Ixy = −∫ x y dm), positive definite, its "
      "principal moments within the triangle inequality";
  for (int k = 0; k < 6; ++k) {
    Parameter& p = required(d.numberIn(prefix + ".satellite.inertia." + std::to_string(k), gs,
                                       who + "Satellite inertia " + tensor[k], "kg·m²",
                                       [k, of](Scenario& s) { return of(s) ? &of(s)->satellite.inertia[k] : nullptr; }),
                            "About the satellite's centre of mass in the satellite frame: " + inertia_doc);
    if (k < 3) positive(p);
  }
  for (int k = 0; k < 3; ++k)
    required(d.numberIn(prefix + ".ee." + std::to_string(k), gs, who + "End effector " + xyz[k], "m",
                        [k, of](Scenario& s) { return of(s) ? &of(s)->ee[k] : nullptr; }),
             "The end-effector point in the last link's frame");

  auto joints = [of](const Scenario& s) {
    const SpatialSystem* sys = of(const_cast<Scenario&>(s));
    return sys ? sys->joints() : 0;
  };
  // Component k of a link's vector field.
  auto field = [&](const std::string& name, const std::string& label, const std::string& unit, int k,
                   std::function<double&(SpatialLink&, int)> at, const std::string& text) -> Parameter& {
    return required(d.numberAt(
                        prefix + ".links.*." + name + "." + std::to_string(k), gl, who + label, unit, joints,
                        [at, k, of](const Scenario& s, int i) {
                          SpatialSystem* sys = of(const_cast<Scenario&>(s));
                          return sys && i < sys->joints() ? at(sys->links[i], k) : 0.0;
                        },
                        [at, k, of](Scenario& s, int i, double v) {
                          SpatialSystem* sys = of(s);
                          if (sys && i < sys->joints()) at(sys->links[i], k) = v;
                        }),
                    text);
  };
  for (int k = 0; k < 3; ++k)
    field("joint_origin", std::string("Link {i} joint origin ") + xyz[k], "m", k,
          [](SpatialLink& l, int c) -> double& { return l.joint_origin[c]; },
          "The link frame's origin, on its joint, in the parent's frame (link 1's parent is the satellite: "
          "from its centre of mass, so link 1's joint origin is the arm's mount)");
  for (int k = 0; k < 3; ++k)
    field("joint_axis", std::string("Link {i} joint axis ") + xyz[k], "", k,
          [](SpatialLink& l, int c) -> double& { return l.joint_axis[c]; },
          "The joint's axis, a unit vector (within 1e-9), the same in the parent's and the link's frame");
  for (int k = 0; k < 3; ++k)
    field("com", std::string("Link {i} centre of mass ") + xyz[k], "m", k,
          [](SpatialLink& l, int c) -> double& { return l.com[c]; }, "The link's centre of mass in the link frame");
  for (int k = 0; k < 6; ++k) {
    Parameter& p = field("inertia", std::string("Link {i} inertia ") + tensor[k], "kg·m²", k,
                         [](SpatialLink& l, int c) -> double& { return l.inertia[c]; },
                         "About the link's centre of mass in the link frame: " + inertia_doc);
    if (k < 3) positive(p);
  }
  Parameter& armature = nonNegative(d.numberAt(
      prefix + ".links.*.armature", gl, who + "Link {i} drive inertia", "kg·m²", joints,
      [of](const Scenario& s, int i) {
        SpatialSystem* sys = of(const_cast<Scenario&>(s));
        return sys && i < sys->joints() ? sys->links[i].armature : 0.0;
      },
      [of](Scenario& s, int i, double v) {
        SpatialSystem* sys = of(s);
        if (sys && i < sys->joints()) sys->links[i].armature = v;
      }));
  armature.doc = "The joint drive's inertia about its axis (rotor inertia × gear ratio²), added to M's diagonal";
  armature.default_text = plant ? "the model's" : "0";
  armature.applies = plant ? std::function<bool(const Scenario&)>([](const Scenario& s) { return s.spatial_plant.has_value(); })
                           : std::function<bool(const Scenario&)>(isSpatial);
}

/// The spatial system (system.dimension "spatial"), its plant and its initial state. Its
/// satellite has no mount: link 1's joint_origin places joint 1 in the satellite frame.
void declareSpatial(Declare& d) {
  declareSpatialSystem(d, false);
  declareSpatialSystem(d, true);
  const std::string gi = "Spatial initial state";
  const char* xyz[3] = {"x", "y", "z"};
  auto spatial = [](Parameter& p) -> Parameter& {
    p.applies = isSpatial;
    return p;
  };
  // q = [x, y, z, qw, qx, qy, qz, θ…], v = [v, ω_body, θ̇…] (spatial.hpp).
  auto state = [&](const std::string& key, const std::string& label, const std::string& unit, bool is_q, int index,
                   const std::string& text, const std::string& def) {
    Parameter& p = spatial(d.numberIn(key, gi, label, unit, [is_q, index](Scenario& s) -> double* {
      VectorXd& x = is_q ? s.initial.q : s.initial.v;
      return s.spatial && index < x.size() ? &x[index] : nullptr;
    }));
    p.doc = text;
    p.default_text = def;
  };
  for (int k = 0; k < 3; ++k)
    state("initial_state.base." + std::to_string(k), std::string("Satellite position ") + xyz[k], "m", true, k,
          "The satellite's centre of mass in the world frame at t = 0", "0");
  const char* quaternion[4] = {"qw", "qx", "qy", "qz"};
  for (int k = 0; k < 4; ++k)
    state("initial_state.attitude." + std::to_string(k), std::string("Satellite attitude ") + quaternion[k], "", true,
          3 + k,
          "The unit quaternion [qw, qx, qy, qz] (within 1e-9) that rotates satellite-frame vectors into the world "
          "frame at t = 0",
          k == 0 ? "1" : "0");
  for (int k = 0; k < 3; ++k)
    state("initial_state.base_velocity." + std::to_string(k), std::string("Satellite velocity ") + xyz[k], "m/s", false,
          k, "The velocity of the satellite's centre of mass in the world frame at t = 0", "0");
  for (int k = 0; k < 3; ++k)
    state("initial_state.base_rate." + std::to_string(k), std::string("Satellite rate ω_") + xyz[k], "rad/s", false,
          3 + k, "The satellite's angular velocity in its own (body) frame at t = 0", "0");

  // The plane a spatial square or circle lies in.
  const std::string gr = "Spatial reference";
  auto inPlane = [](const Scenario& s) {
    return s.spatial && (s.reference.type == "square" || s.reference.type == "circle");
  };
  for (int k = 0; k < 3; ++k) {
    Parameter& c = d.numberIn("reference.centre." + std::to_string(k), gr, std::string("Path centre ") + xyz[k], "m",
                              [k](Scenario& s) -> double* {
                                if (!s.spatial) return nullptr;
                                if (!s.reference.centre) s.reference.centre = Vector3d::Zero();
                                return &(*s.reference.centre)[k];
                              });
    c.get = [k](const Scenario& s) { return s.reference.centre ? (*s.reference.centre)[k] : 0.0; };
    c.applies = inPlane;
    c.present = [](const Scenario& s) { return s.reference.centre.has_value(); };
    c.default_text = "the path starts at the initial end effector";
    c.doc = "The square's or circle's centre in the world frame";
  }
  for (int a = 0; a < 2; ++a)
    for (int k = 0; k < 3; ++k) {
      Parameter& p = d.numberIn(std::string(a ? "reference.second_axis." : "reference.first_axis.") + std::to_string(k),
                                gr, std::string(a ? "Second axis " : "First axis ") + xyz[k], "",
                                [a, k](Scenario& s) -> double* {
                                  if (!s.spatial) return nullptr;
                                  return &(a ? s.reference.second_axis : s.reference.first_axis)[k];
                                });
      p.applies = inPlane;
      p.default_text = a == k ? "1" : "0";
      p.doc = a ? "A second direction in the plane, not parallel to the first: the square's second side and the "
                  "circle's first heading run along its part orthogonal to first_axis"
                : "The plane's first direction (scaled to unit length): the square's first side runs along it, the "
                  "circle starts at centre + radius·first_axis";
    }
}

std::vector<Parameter> declareAll() {
  std::vector<Parameter> out;
  Declare d(out);
  declareSystem(d, false);
  declareSystem(d, true);
  declareInitialState(d);
  declareController(d);
  declareSimulation(d);
  declareReference(d);
  declareDisturbances(d);
  // These describe a planar scenario, but for the quantities a spatial one shares: in a
  // spatial file the others are unknown keys.
  std::set<std::string> shared = {"system.satellite.mass", "system.links.*.mass", "system.torque_limit.*",
                                  "plant.satellite.mass", "plant.links.*.mass", "plant.torque_limit.*",
                                  "initial_state.joints.*", "initial_state.joint_velocity.*", "reference.type",
                                  "reference.hold", "reference.side", "reference.side_duration", "reference.radius",
                                  "reference.period", "reference.duration", "reference.speed", "reference.time_law",
                                  "reference.target.*", "reference.planner.target.ee.x", "reference.planner.target.ee.y",
                                  "reference.planner.target.ee.z", "reference.planner.target.joints.*",
                                  "reference.planner.duration", "reference.planner.intervals",
                                  "reference.planner.max_iterations", "reference.planner.min_manipulability",
                                  "reference.planner.obstacle_margin",
                                  "controller.type", "simulation.duration", "simulation.step",
                                  "simulation.control_period", "simulation.corner_window",
                                  "disturbances.torque_noise_std.*", "disturbances.torque_rate_limit.*",
                                  "disturbances.measurement_noise_std.*", "disturbances.seed"};
  // The sections of the controller types that have a spatial form serve both dimensions.
  for (const ControllerType& t : registeredControllerTypes()) {
    if (!t.spatial_factory || !t.parameters) continue;
    std::vector<Parameter> own;
    Declare section(own);
    t.parameters(section);
    for (const Parameter& p : own) shared.insert(p.key);
  }
  for (Parameter& p : out)
    if (!shared.count(p.key))
      p.applies = [planar = p.applies](const Scenario& s) { return !s.spatial && (!planar || planar(s)); };
  declareSpatial(d);
  return out;
}

std::string number(double v) {
  if (v == kInf) return "∞";
  std::ostringstream os;
  os << std::setprecision(10) << v;
  return os.str();
}

}  // namespace

namespace {
/// The key without a vector's component or an array's "*" (the file's key of the value).
std::string fileKey(const Parameter& p) {
  if (p.isArray()) return p.key.substr(0, p.key.size() - 2);
  if (p.component() >= 0) return p.key.substr(0, p.key.rfind('.'));
  return p.key;
}
std::string replaceAll(std::string text, const std::string& from, const std::string& to) {
  for (auto pos = text.find(from); pos != std::string::npos; pos = text.find(from, pos + to.size()))
    text.replace(pos, from.size(), to);
  return text;
}
}  // namespace

std::string Parameter::name() const {
  const std::string k = fileKey(*this);
  return k.substr(k.rfind('.') + 1);
}

std::string Parameter::section() const {
  const std::string k = fileKey(*this);
  const auto dot = k.rfind('.');
  return dot == std::string::npos ? std::string() : k.substr(0, dot);
}

int Parameter::component() const {
  const auto dot = key.rfind('.');
  if (type != Type::Number || dot == std::string::npos || dot + 1 == key.size()) return -1;
  const std::string tail = key.substr(dot + 1);
  if (tail == "x") return 0;
  if (tail == "y") return 1;
  if (tail == "z") return 2;
  if (tail.find_first_not_of("0123456789") != std::string::npos || tail.size() > 6) return -1;
  return std::stoi(tail);
}

Parameter Parameter::entry(int i) const {
  Parameter e = *this;
  e.key = replaceAll(key, "*", std::to_string(i));
  e.label = replaceAll(label, "{i}", std::to_string(i + 1));
  e.group = replaceAll(group, "{i}", std::to_string(i + 1));
  if (get_at) e.get = [get = get_at, i](const Scenario& s) { return get(s, i); };
  if (set_at) e.set = [set = set_at, i](Scenario& s, double v) { set(s, i, v); };
  e.entries = nullptr;
  e.get_at = nullptr;
  e.set_at = nullptr;
  return e;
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
  if (isTemplate()) return default_text;
  switch (type) {
    case Type::Choice: return get_text(s);
    case Type::Boolean: return get(s) > 0.5 ? "true" : "false";
    default: return number(get(s));
  }
}

namespace {
/// The declarations as of the controller registry's last change. Every earlier set is
/// kept, so that references handed out stay valid when a controller registers later.
struct Schema {
  std::vector<Parameter> all;
  std::map<std::string, const Parameter*> index;
};
const Schema& currentSchema() {
  static std::mutex mutex;
  static std::deque<Schema> generations;
  static int built_for = -1;
  const int generation = controllerRegistryGeneration();
  std::lock_guard<std::mutex> lock(mutex);
  if (generation != built_for) {
    Schema& next = generations.emplace_back();
    next.all = declareAll();
    for (const Parameter& p : next.all) next.index.emplace(p.key, &p);  // a key's first
    built_for = generation;
  }
  return generations.back();
}
}  // namespace

std::vector<ParameterChange> parameterChanges(const Scenario& base, const Scenario& s) {
  const std::vector<Parameter> a = parametersOf(base), b = parametersOf(s);
  std::map<std::string, const Parameter*> in_base;
  for (const Parameter& p : a) in_base[p.key] = &p;
  std::vector<ParameterChange> out;
  std::set<std::string> seen;
  for (const Parameter& p : b) {
    seen.insert(p.key);
    const auto it = in_base.find(p.key);
    const std::string from = it == in_base.end() ? "—" : it->second->valueText(base), to = p.valueText(s);
    if (from != to) out.push_back({p.key, p.label, p.unit, from, to});
  }
  for (const Parameter& p : a)
    if (!seen.count(p.key)) out.push_back({p.key, p.label, p.unit, p.valueText(base), "—"});
  return out;
}

std::string changesSummary(const std::vector<ParameterChange>& changes, int most) {
  std::string out;
  int shown = 0;
  for (const ParameterChange& c : changes) {
    // A setting that came or went with another controller type is said by the type.
    if (c.key == "controller.type" || c.key == "controller.jacobian" || c.from == "—" || c.to == "—") continue;
    if (shown == most) return out + ", …";
    const std::string name = c.key.substr(c.key.find('.') + 1);
    out += (shown++ ? ", " : "") + name + " " + c.to + (c.unit.empty() ? "" : " " + c.unit);
  }
  return out;
}

const std::vector<Parameter>& scenarioParameters() { return currentSchema().all; }

const Parameter* findParameter(const std::string& key) {
  const auto& index = currentSchema().index;
  auto it = index.find(key);
  return it == index.end() ? nullptr : it->second;
}

std::vector<Parameter> parametersOf(const Scenario& s) {
  std::vector<Parameter> out;
  const std::vector<Parameter>& all = scenarioParameters();
  auto holds = [&s](const Parameter& p) { return p.appliesTo(s) && p.presentIn(s); };
  for (std::size_t k = 0; k < all.size();) {
    if (!all[k].isTemplate()) {
      if (holds(all[k])) out.push_back(all[k]);
      ++k;
      continue;
    }
    // A run of templates of one group: entry by entry, each entry's fields together.
    std::size_t end = k + 1;
    while (end < all.size() && all[end].isTemplate() && all[end].group == all[k].group) ++end;
    int entries = 0;
    for (std::size_t j = k; j < end; ++j)
      if (holds(all[j])) entries = std::max(entries, all[j].entries(s));
    for (int i = 0; i < entries; ++i)
      for (std::size_t j = k; j < end; ++j)
        if (holds(all[j]) && i < all[j].entries(s)) out.push_back(all[j].entry(i));
    k = end;
  }
  return out;
}

std::optional<Parameter> findParameter(const Scenario& s, const std::string& key) {
  for (Parameter& p : parametersOf(s))
    if (p.key == key) return std::move(p);
  return std::nullopt;
}

std::string parametersMarkdown() {
  std::ostringstream os;
  os << "# Scenario parameters\n\n"
        "Generated by `spacearm-cli schema` from the parameters' declarations; do not edit by hand.\n\n"
        "Each key is a path in the scenario file (`\"schema\": \"spacearm.scenario/1\"`) and in\n"
        "`--set key.path=value`. A key that does not apply to the scenario (an NMPC weight under\n"
        "MSAC, say) is an unknown key. The default is the value taken when the key is absent;\n"
        "`.x`, `.y` (or `.0`, `.1`, `.2`) are the entries of an array `[x, y]` (`[x, y, z]`),\n"
        "and `*` stands for an index: `system.links.*.mass` is the `mass` of each object of the\n"
        "array `system.links` (one per joint, `--set system.links.1.mass=2`), and\n"
        "`system.torque_limit.*` an array of numbers, one per joint. `plant` holds the same keys\n"
        "as `system`, each defaulting to the model's. Keep-out zones, waypoints, impulses, the\n"
        "delay and the uncertainty section are described in the README.\n\n"
        "`system.dimension` is `\"planar\"` (the default) or `\"spatial\"`. A spatial file holds\n"
        "`schema`, `name`, `system`, `plant`, `initial_state`, `reference` (a square or circle in\n"
        "a plane, a polyline through `waypoints` [x, y, z], or a joint motion), `controller`\n"
        "(NMPC, MSAC, PD, open_loop or none), `simulation` and `disturbances` (an impulse's\n"
        "`force` and `torque` as [x, y, z]): the keys below that serve both dimensions (the masses,\n"
        "torque limits, joint angles and rates, the square's and circle's sizes and times, the\n"
        "controllers' settings that have a spatial form, the simulation's times, the noise) and\n"
        "those of the sections \"Spatial …\". The planar keys are unknown keys there (and the\n"
        "spatial ones in a planar file).\n";
  const Scenario defaults;
  std::string group;
  for (const Parameter& p : scenarioParameters()) {
    if (p.group != group) {
      group = p.group;
      os << "\n## " << replaceAll(group, "{i}", "i") << "\n\n| key | type | unit | range | default | |\n|---|---|---|---|---|---|\n";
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
    const std::string def = p.required                           ? "required"
                            : !p.default_text.empty()            ? p.default_text
                            : p.type == Parameter::Type::Choice ? "`" + p.valueText(defaults) + "`"
                                                                 : p.valueText(defaults);
    os << "| `" << p.key << "` | " << type << " | " << p.unit << " | " << p.rangeText() << " | " << def << " | "
       << p.doc << " |\n";
  }
  return os.str();
}

}  // namespace spacearm
