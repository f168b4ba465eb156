#include <spacearm/controller.hpp>
#include <spacearm/dynamics.hpp>
#include <spacearm/files.hpp>
#include <spacearm/parameters.hpp>
#include <spacearm/reference.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/urdf.hpp>

#include "declared_json.hpp"

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <unistd.h>

namespace spacearm {

using nlohmann::json;
using namespace detail;
namespace fs = std::filesystem;

namespace {

const char* const kSpatialOnlyModel =
    "this needs a planar scenario; spatial ones work with `spacearm-cli run`, `compare`, `sweep`, `montecarlo`, "
    "`tune`, `report`, `snapshot`, `model` and `plan`, and in the studio, so far";
const char* const kSpatialNote = "system.dimension is \"spatial\"";

/// Reads a spatial `system` into s.spatial. Link 1's joint_origin is the mount: the
/// satellite has no key for it.
void readSpatialSystem(ObjectReader& r, Scenario& s);

/// A spatial `system` from a URDF file: `urdf` (its path, against the scenario's folder),
/// `base_link` (the satellite) and `tip_link`, with `ee` in the tip link's URDF frame and
/// `torque_limit` (else the joints' <limit effort>, else 50 N m).
void readUrdfSystem(ObjectReader& r, Scenario& s) {
  for (const char* k : {"satellite", "links"})
    if (r.has(k))
      ObjectReader::fail(r.key(k), "not with system.urdf: the URDF file describes the satellite and the links");
  const std::string file = r.string("urdf", "");
  const fs::path path = fs::path(file).is_absolute() ? fs::path(file) : fs::path(s.base_dir) / file;
  std::ifstream in(path, std::ios::binary);
  if (file.empty() || !in) ObjectReader::fail(r.key("urdf"), "cannot open the URDF file " + path.string());
  std::stringstream text;
  text << in.rdbuf();
  const std::string base = r.string("base_link", ""), tip = r.string("tip_link", "");
  if (base.empty()) ObjectReader::fail(r.key("base_link"), "missing (expected the URDF link that is the satellite)");
  if (tip.empty()) ObjectReader::fail(r.key("tip_link"), "missing (expected the URDF link that is the arm's last)");
  UrdfArm arm;
  try {
    arm = urdfArm(text.str(), base, tip);
  } catch (const InputError& e) {
    ObjectReader::fail(r.key("urdf"), path.string() + ": " + e.what());
  }
  s.spatial = arm.system;
  const bool limits = r.has("torque_limit");
  readDeclared(r, s);
  s.spatial->ee = arm.tip_rotation * s.spatial->ee;
  if (!limits && arm.effort_limits.size()) s.spatial->torque_limit = arm.effort_limits;
}

void readSpatialSystem(ObjectReader& r, Scenario& s) {
  r.note(kSpatialNote);
  if (r.has("urdf")) return readUrdfSystem(r, s);
  SpatialSystem& sys = s.spatial.emplace();
  sys.links.clear();
  if (!r.has("satellite")) ObjectReader::fail(r.key("satellite"), "missing (expected the satellite's mass and inertia)");
  r.object("satellite", [&](ObjectReader& sr) {
    // Its declaration serves the planar satellite too, whose mass has a default.
    if (!sr.has("mass")) ObjectReader::fail(sr.key("mass"), "missing (expected a number)");
    readDeclared(sr, s);
  });
  const json* links = r.get("links");
  if (!links) ObjectReader::fail(r.key("links"), "missing (expected an array of links)");
  if (!links->is_array() || links->empty())
    ObjectReader::fail(r.key("links"), "expected a non-empty array of links, got " + typeName(*links));
  sys.links.resize(links->size());
  for (size_t i = 0; i < links->size(); ++i) {
    ObjectReader l((*links)[i], r.key("links") + "." + std::to_string(i));
    l.note(kSpatialNote);
    readDeclared(l, s);
    l.finish();
  }
  if (sys.torque_limit.size() != sys.joints()) sys.torque_limit = VectorXd::Constant(sys.joints(), 50.0);
  readDeclared(r, s);
}

/// A spatial `plant` section: the model's values where it gives none; as many links.
void readSpatialPlant(ObjectReader& r, Scenario& s) {
  r.note(kSpatialNote);
  if (r.has("urdf")) ObjectReader::fail(r.key("urdf"), "a plant is the model's values with the ones it changes, not a URDF file");
  s.spatial_plant = *s.spatial;
  r.object("satellite", [&](ObjectReader& sr) { readDeclared(sr, s); });
  if (const json* links = r.get("links")) {
    if (!links->is_array() || static_cast<int>(links->size()) != s.spatial->joints())
      ObjectReader::fail(r.key("links"), "expected " + std::to_string(s.spatial->joints()) + " links (as in system), got " +
                                             (links->is_array() ? std::to_string(links->size()) : typeName(*links)));
    for (size_t i = 0; i < links->size(); ++i) {
      ObjectReader l((*links)[i], r.key("links") + "." + std::to_string(i));
      l.note(kSpatialNote);
      readDeclared(l, s);
      l.finish();
    }
  }
  readDeclared(r, s);
}

/// Reads a `system` (or, with `plant`, a `plant` section, whose values default to the
/// system's).
void readSystem(ObjectReader& r, Scenario& s, bool plant) {
  const std::string dim = r.string("dimension", plant && s.spatial ? "spatial" : "planar", {"planar", "spatial"});
  if (plant && (dim == "spatial") != s.spatial.has_value())
    ObjectReader::fail(r.key("dimension"), std::string("expected \"") + (s.spatial ? "spatial" : "planar") +
                                               "\", as the system's");
  if (plant && s.spatial) return readSpatialPlant(r, s);
  if (dim == "spatial") {
    try {
      readSpatialSystem(r, s);
    } catch (const InputError& e) {
      // A value of the planar system's shape (a scalar inertia, say): say which system is read.
      const std::string what = e.what();
      if (what.find(kSpatialNote) != std::string::npos) throw;
      throw InputError(what + " (" + kSpatialNote + ")");
    }
    return;
  }
  SystemParams& sys = plant ? *s.plant : s.system;
  r.object("satellite", [&](ObjectReader& sr) { readDeclared(sr, s); });
  if (r.has("links")) {
    const json* links = r.get("links");
    if (!links->is_array() || links->empty())
      ObjectReader::fail(r.key("links"), "expected a non-empty array of links, got " + typeName(*links));
    if (plant && static_cast<int>(links->size()) != sys.joints())
      ObjectReader::fail(r.key("links"), "expected " + std::to_string(sys.joints()) + " links (as in system), got " +
                                             std::to_string(links->size()));
    sys.links.resize(links->size());
    for (size_t i = 0; i < links->size(); ++i) {
      ObjectReader l((*links)[i], r.key("links") + "." + std::to_string(i));
      readDeclared(l, s);
      LinkParams& L = sys.links[i];
      if (!plant && !l.has("com")) L.com = L.length / 2;
      if (L.com > L.length)
        ObjectReader::fail(l.key("com"), "expected a distance within the link [0, " + show(json(L.length)) + "], got " +
                                             show(json(L.com)));
      l.finish();
    }
  } else if (!plant) {
    ObjectReader::fail(r.key("links"), "missing (expected an array of links)");
  }
  if (sys.torque_limit.size() != sys.joints()) sys.torque_limit = VectorXd::Constant(sys.joints(), 50.0);
  readDeclared(r, s);
}

void readReference(ObjectReader& r, Scenario& s) {
  ReferenceSpec& ref = s.reference;
  readDeclared(r, s);
  // The waypoints visited after the start, each of `size` coordinates, and the segments' durations.
  auto readWaypoints = [&](int size, auto& out) {
    const char* form = size == 2 ? "[x, y]" : "[x, y, z]";
    const json* w = r.get("waypoints");
    if (!w) ObjectReader::fail(r.key("waypoints"), std::string("missing (expected an array of ") + form + ")");
    if (!w->is_array() || w->empty()) ObjectReader::fail(r.key("waypoints"), std::string("expected a non-empty array of ") + form);
    out.clear();
    for (size_t i = 0; i < w->size(); ++i)
      out.push_back(ObjectReader::toVector((*w)[i], r.key("waypoints") + "." + std::to_string(i), size, Range::Any));
    if (r.has("segment_durations")) {
      const VectorXd d = r.vector("segment_durations", VectorXd(), static_cast<int>(out.size()), Range::Positive);
      ref.segment_durations.assign(d.data(), d.data() + d.size());
    }
  };
  auto readObstacles = [&s](ObjectReader& owner, PlannerSpec& out) {
    out.obstacles.clear();
    out.spatial_obstacles.clear();
    owner.objects("obstacles", [&](ObjectReader& o) {
      if (s.spatial)
        out.spatial_obstacles.push_back({o.vec3("center", Vector3d::Zero()), o.requiredNumber("radius", Range::Positive)});
      else
        out.obstacles.push_back({o.vec2("center", Vector2d::Zero()), o.requiredNumber("radius", Range::Positive)});
    });
  };
  // The planner's settings: a target (an end-effector point or joint angles) and keep-out zones.
  auto readPlanner = [&] {
    bool have_planner = false;
    r.object("planner", [&](ObjectReader& p) {
      have_planner = true;
      PlannerSpec& ps = ref.planner;
      readDeclared(p, s);
      bool have_target = false;
      p.object("target", [&](ObjectReader& t) {
        have_target = true;
        if (t.has("ee") == t.has("joints")) ObjectReader::fail(t.key("ee"), "expected exactly one of \"ee\" or \"joints\"");
        ps.target_is_ee = t.has("ee");
        readDeclared(t, s);
      });
      if (!have_target)
        ObjectReader::fail(p.key("target"), std::string("missing (expected { \"ee\": ") + (s.spatial ? "[x, y, z]" : "[x, y]") +
                                                " } or { \"joints\": [...] })");
      readObstacles(p, ps);
    });
    if (!have_planner) ObjectReader::fail(r.key("planner"), "missing (expected the planner's settings)");
  };
  if (s.spatial) {
    // The planar paths laid into a plane (reference.centre and the two axes), a polyline
    // from the initial end effector through world points, a joint motion, or a plan.
    if (ref.type != "square" && ref.type != "circle" && ref.type != "polyline" && ref.type != "joint" &&
        ref.type != "planned")
      ObjectReader::fail(r.key("type"), "\"" + ref.type + "\" is not available for spatial scenarios yet (" +
                                            kSpatialNote + "): expected \"square\", \"circle\", \"polyline\", \"joint\" or \"planned\"");
    if (ref.type == "polyline") readWaypoints(3, ref.spatial_waypoints);
    if (ref.type == "planned") readPlanner();
    return;
  }
  auto readStart = [&] {
    if (r.has("start")) ref.start = r.vec2("start", Vector2d::Zero());
  };
  // Keep-out zones: the planner's constraints with a planned reference, otherwise drawn in
  // the scene and checked after the run (the metrics' obstacle clearance).
  if (ref.type != "planned") readObstacles(r, ref.planner);
  if (ref.type == "square" || ref.type == "circle") {
    readStart();
  } else if (ref.type == "polyline") {
    readStart();
    readWaypoints(2, ref.waypoints);
  } else if (ref.type == "planned") {
    readPlanner();
  }
}

/// The objects under "controller" that the declarations applying to s live in, in the
/// order of the declarations.
std::vector<std::string> controllerSubsections(const Scenario& s) {
  std::vector<std::string> out;
  const std::string prefix = "controller.";
  for (const Parameter& p : scenarioParameters()) {
    const std::string section = p.section();
    if (section.rfind(prefix, 0) != 0 || !p.appliesTo(s)) continue;
    const std::string sub = section.substr(prefix.size());
    if (sub.find('.') == std::string::npos && std::find(out.begin(), out.end(), sub) == out.end()) out.push_back(sub);
  }
  return out;
}

void readController(ObjectReader& r, Scenario& s, const std::string& base_dir) {
  ControllerSpec& c = s.controller;
  readDeclared(r, s);
  // A type without a spatial form has no keys here; its run is refused by name (makeSpatialController).
  if (s.spatial) r.note(kSpatialNote);
  if (c.type == "open_loop") {
    const std::string f = r.string("torques", "");
    if (f.empty()) ObjectReader::fail(r.key("torques"), "missing (expected the path of a CSV file t,u1,...,un)");
    c.torques_file = fs::path(f).is_absolute() ? f : (fs::path(base_dir) / f).lexically_normal().string();
  }
  // The objects of the type's own section ("weights", "solver", "gains", "pd", …).
  for (const std::string& sub : controllerSubsections(s))
    r.object(sub, [&](ObjectReader& o) { readDeclared(o, s); });
  // The second derivatives are those of the full model's integrator: the reduced
  // prediction has none to offer.
  const NmpcSolverSpec& S = c.nmpc.solver;
  if (c.type == "nmpc" && S.hessian == "exact" && S.prediction == "reduced")
    ObjectReader::fail("controller.solver.hessian", "\"exact\" needs the full model's second derivatives, but "
                                                    "controller.solver.prediction is \"reduced\"; set prediction to "
                                                    "\"full\" or use \"gauss_newton\"");
}

/// simulation.delay: "none", "one_period" or a non-negative number of seconds (0 is none),
/// a whole multiple of simulation.step so that it falls on a plant step.
void readDelay(ObjectReader& r, SimulationSpec& S) {
  const json* d = r.get("delay");
  if (!d) return;
  const std::string key = r.key("delay");
  const std::string expected = "expected \"none\", \"one_period\" or a non-negative number of seconds";
  if (d->is_string()) {
    const std::string v = d->get<std::string>();
    if (v != "none" && v != "one_period") ObjectReader::fail(key, expected + ", got \"" + v + "\"");
    S.delay = v;
    S.delay_seconds = 0.0;
    return;
  }
  if (!d->is_number()) ObjectReader::fail(key, expected + ", got " + typeName(*d) + " " + show(*d));
  const double x = ObjectReader::toNumber(*d, key, Range::NonNegative);
  const double ratio = x / S.step;
  if (std::abs(ratio - std::round(ratio)) > 1e-6)
    ObjectReader::fail(key, "expected a whole multiple of simulation.step (" + show(json(S.step)) + " s), got " +
                                show(json(x)) + " s");
  S.delay = x > 0 ? "seconds" : "none";
  S.delay_seconds = x > 0 ? x : 0.0;
}

}  // namespace

void checkControllerTiming(const Scenario& s) {
  if (s.controller.type != "nmpc") return;
  const NmpcSettings& C = s.controller.nmpc;
  const double period = s.simulation.control_period;
  const double interval = C.horizon / C.intervals;
  // NMPC re-plans every control period and holds the plan's first torque meanwhile: that
  // torque is only planned for one shooting interval.
  if (period > interval * (1 + 1e-9))
    ObjectReader::fail("simulation.control_period",
                       "NMPC holds the plan's first torque for one control period, which may not exceed its shooting "
                       "interval controller.horizon / controller.intervals = " + show(json(C.horizon)) + " / " +
                           std::to_string(C.intervals) + " = " + show(json(interval)) + " s; got " + show(json(period)) +
                           " s (shorten the control period, lengthen the horizon or use fewer intervals)");
  // An arm with more joints than the weighted position-like outputs (the end effector's two
  // coordinates, and the attitude if weighted) leaves torque directions that no term of the
  // cost sees: the optimal torques are not unique and the solvers wander along them.
  const NmpcWeights& W = C.weights;
  // A spatial end effector has three coordinates (its attitude is not weighed).
  const int determined = s.spatial ? 3 : 2 + (W.base_attitude > 0 ? 1 : 0);
  const int joints = s.joints();
  if (s.reference.type != "joint" && joints > determined && !W.weighsEveryTorque())
    ObjectReader::fail("controller.weights",
                       "an arm of " + std::to_string(joints) + " joints tracking " +
                           std::to_string(determined) +
                           " weighted coordinates leaves torque directions unweighted; set weights.torques, "
                           "weights.torque_increments, weights.torque_rate or weights.joint_rates above zero");
  if (C.solver.budget == "wall_clock" && C.solver.max_time_ms > 1e3 * period * (1 + 1e-9))
    ObjectReader::fail("controller.solver.max_time_ms",
                       "with budget \"wall_clock\" the solver must return within the control period (" +
                           show(json(1e3 * period)) + " ms), got " + show(json(C.solver.max_time_ms)) + " ms");
}

namespace {

void applyOverride(json& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set " + assignment + ": expected key.path=value");
  const std::string path = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  json value;
  try {
    value = json::parse(text);
  } catch (const json::out_of_range&) {
    throw InputError(path + ": expected a finite number, got " + text);
  } catch (const json::exception&) {
    value = text;  // a bare word is a string
    try {
      (void)value.dump();
    } catch (const json::type_error&) {
      throw InputError(path + ": expected a value in UTF-8 text, got bytes that are not");
    }
  }
  json* node = &root;
  std::stringstream ss(path);
  std::string part, done;
  std::vector<std::string> parts;
  while (std::getline(ss, part, '.')) parts.push_back(part);
  for (size_t i = 0; i < parts.size(); ++i) {
    const std::string& p = parts[i];
    const bool last = i + 1 == parts.size();
    const std::string here = done.empty() ? p : done + "." + p;
    if (p.empty()) throw InputError("--set " + path + ": empty key in the path");
    if (node->is_array()) {
      char* end = nullptr;
      const long idx = std::strtol(p.c_str(), &end, 10);
      if (*end || idx < 0 || idx >= static_cast<long>(node->size()))
        throw InputError("--set " + path + ": " + here + ": expected an index below " + std::to_string(node->size()));
      node = &(*node)[idx];
    } else if (node->is_object()) {
      if (!last && !node->contains(p)) (*node)[p] = json::object();
      node = &(*node)[p];
    } else {
      throw InputError("--set " + path + ": " + done + " is not an object or an array");
    }
    done = here;
  }
  *node = value;
}

json vec2(const Vector2d& v) { return json::array({v.x(), v.y()}); }
json vec3(const Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

/// The `system` (or, with `plant`, the `plant`) section.
json systemJson(const Scenario& s, bool plant) {
  const std::string prefix = plant ? "plant" : "system";
  const bool spatial = s.spatial.has_value();
  const int joints = plant ? (spatial ? s.spatial_plant->joints() : s.plant->joints())
                           : s.joints();
  json j = {{"dimension", spatial ? "spatial" : "planar"}, {"satellite", json::object()}};
  writeDeclared(j["satellite"], prefix + ".satellite", s);
  json links = json::array();
  for (int i = 0; i < joints; ++i) {
    json link = json::object();
    writeDeclared(link, prefix + ".links.*", s, i);
    links.push_back(link);
  }
  j["links"] = links;
  writeDeclared(j, prefix, s);
  return j;
}

std::string readFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path + ": cannot open the file");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// The initial state of a spatial scenario, and the sections a spatial run does not have yet.
void readSpatialInitialState(ObjectReader& r, Scenario& s) {
  const SpatialSystem& sys = *s.spatial;
  s.initial.q = VectorXd::Zero(sys.configurations());
  s.initial.q[3] = 1.0;  // the identity attitude
  s.initial.v = VectorXd::Zero(sys.dofs());
  r.object("initial_state", [&](ObjectReader& ir) {
    ir.note(kSpatialNote);
    readDeclared(ir, s);
  });
  requireUnitQuaternion("initial_state.attitude", s.initial.q.segment<4>(3));
}

/// The plane of a spatial reference: two directions, neither zero, not parallel.
void checkReferencePlane(const ReferenceSpec& R) {
  if (!(R.first_axis.norm() > 1e-9)) ObjectReader::fail("reference.first_axis", "expected a non-zero vector");
  if (!(R.first_axis.normalized().cross(R.second_axis).norm() > 1e-6 * R.second_axis.norm()) ||
      !(R.second_axis.norm() > 1e-9))
    ObjectReader::fail("reference.second_axis", "expected a vector not parallel to reference.first_axis (the two "
                                                "span the path's plane)");
}
}  // namespace

Scenario parseScenario(const std::string& text, const std::string& base_dir, const std::vector<std::string>& overrides) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {  // syntax errors and numbers out of range (1e999)
    throw InputError(std::string("malformed JSON: ") + e.what());
  }
  for (const auto& o : overrides) applyOverride(root, o);

  Scenario s;
  s.base_dir = base_dir;
  ObjectReader r(root, "");
  const std::string schema = r.string("schema", "");
  if (schema != "spacearm.scenario/1")
    ObjectReader::fail("schema", "expected \"spacearm.scenario/1\", got \"" + schema + "\"");
  s.name = r.string("name", s.name);
  if (!r.has("system")) ObjectReader::fail("system", "missing (expected the system's parameters)");
  s.system.links.clear();
  r.object("system", [&](ObjectReader& sr) { readSystem(sr, s, false); });
  if (s.spatial) {
    r.object("plant", [&](ObjectReader& pr) { readSystem(pr, s, true); });
    readSpatialInitialState(r, s);
  } else {
    const int n = s.system.joints();
    r.object("plant", [&](ObjectReader& pr) {
      s.plant = s.system;
      readSystem(pr, s, true);
    });
    s.initial.q = VectorXd::Zero(3 + n);
    s.initial.v = VectorXd::Zero(3 + n);
    r.object("initial_state", [&](ObjectReader& ir) { readDeclared(ir, s); });
  }
  r.object("reference", [&](ObjectReader& rr) { readReference(rr, s); });
  if (s.spatial) checkReferencePlane(s.reference);
  r.object("controller", [&](ObjectReader& cr) { readController(cr, s, base_dir); });
  r.object("simulation", [&](ObjectReader& sr) {
    SimulationSpec& S = s.simulation;
    readDeclared(sr, s);
    const double ratio = S.control_period / S.step;
    if (ratio < 1 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-6)
      ObjectReader::fail("simulation.control_period", "expected a whole multiple of simulation.step (" +
                                                          show(json(S.step)) + "), got " + show(json(S.control_period)));
    readDelay(sr, S);
  });
  r.object("disturbances", [&](ObjectReader& dr) {
    DisturbanceSpec& D = s.disturbances;
    readDeclared(dr, s);
    // A spatial impulse's force and torque are [x, y, z]; a planar one's force [x, y] and
    // its torque the number about z.
    dr.objects("impulses", [&](ObjectReader& ir) {
      Impulse im;
      im.t = ir.requiredNumber("t", Range::NonNegative);
      im.duration = ir.number("duration", im.duration, Range::Positive);
      if (s.spatial) {
        im.force = ir.vec3("force", im.force);
        im.torque = ir.vec3("torque", im.torque);
      } else {
        im.force.head<2>() = ir.vec2("force", Vector2d::Zero());
        im.torque.z() = ir.number("torque", 0.0);
      }
      D.impulses.push_back(im);
    });
  });
  r.object("uncertainty", [&](ObjectReader& ur) {
    UncertaintySpec& U = s.uncertainty;
    U.runs = ur.integer("runs", U.runs, 1);
    U.seed = static_cast<unsigned>(ur.integer("seed", static_cast<int>(U.seed), 0));
    U.noise_seed = ur.boolean("noise_seed", U.noise_seed);
    ur.objects("parameters", [&](ObjectReader& pr) {
      UncertainParameter p;
      p.key = pr.string("key", "");
      if (p.key.empty()) ObjectReader::fail(pr.key("key"), "missing (expected a key path, e.g. plant.links.*.mass)");
      p.distribution = pr.string("distribution", p.distribution, {"uniform", "normal", "lognormal"});
      p.relative = pr.boolean("relative", p.relative);
      if (p.distribution == "uniform") {
        p.low = pr.requiredNumber("low");
        p.high = pr.requiredNumber("high");
        if (p.low > p.high)
          ObjectReader::fail(pr.key("high"), "expected high >= low (" + show(json(p.low)) + "), got " + show(json(p.high)));
      } else {
        p.mean = pr.number("mean", p.mean);
        p.std = pr.requiredNumber("std", Range::NonNegative);
      }
      if (p.relative && p.distribution == "uniform" && p.low <= -1)
        ObjectReader::fail(pr.key("low"), "a relative spread must stay above -1 (the value would change sign), got " +
                                              show(json(p.low)));
      U.parameters.push_back(p);
    });
    if (U.parameters.empty()) ObjectReader::fail(ur.key("parameters"), "expected at least one uncertain parameter");
  });
  r.finish();
  try {
    if (s.spatial) {
      s.spatial->validate();
    } else {
      s.system.validate();
      if (s.plant) s.plant->validate();
    }
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("system.") + e.what());
  }
  try {
    if (s.spatial_plant) s.spatial_plant->validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("plant.") + e.what());
  }
  // A spatial scenario's are checked when it runs (SpatialSimulation): a file of its model
  // alone defaults to an NMPC its arm may not admit.
  if (!s.spatial) checkControllerTiming(s);
  return s;
}

Scenario loadScenario(const std::string& path, const std::vector<std::string>& overrides) {
  if (!fs::exists(path)) throw InputError(path + ": no such file");
  const std::string text = readFile(path);
  const std::string dir = fs::absolute(path).parent_path().string();
  try {
    return parseScenario(text, dir, overrides);
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
}

std::string scenarioToJson(const Scenario& s) {
  json j;
  j["schema"] = "spacearm.scenario/1";
  j["name"] = s.name;
  j["system"] = systemJson(s, false);
  if ((s.plant && !s.spatial) || s.spatial_plant) j["plant"] = systemJson(s, true);
  j["initial_state"] = json::object();
  writeDeclared(j["initial_state"], "initial_state", s);
  const ReferenceSpec& R = s.reference;
  json ref = json::object();
  writeDeclared(ref, "reference", s);
  if (R.type == "polyline") {
    json w = json::array();
    if (s.spatial)
      for (const auto& p : R.spatial_waypoints) w.push_back(vec3(p));
    else
      for (const auto& p : R.waypoints) w.push_back(vec2(p));
    ref["waypoints"] = w;
    if (!R.segment_durations.empty()) ref["segment_durations"] = R.segment_durations;
  } else if (R.type == "planned") {
    const PlannerSpec& P = R.planner;
    json obstacles = json::array();
    for (const auto& o : P.obstacles) obstacles.push_back({{"center", vec2(o.centre)}, {"radius", o.radius}});
    for (const auto& o : P.spatial_obstacles) obstacles.push_back({{"center", vec3(o.centre)}, {"radius", o.radius}});
    json planner = {{"target", json::object()}, {"obstacles", obstacles}};
    writeDeclared(planner["target"], "reference.planner.target", s);
    writeDeclared(planner, "reference.planner", s);
    ref["planner"] = planner;
  }
  if (R.start && (R.type == "square" || R.type == "circle" || R.type == "polyline")) ref["start"] = vec2(*R.start);
  if (R.type != "planned" && !R.planner.obstacles.empty()) {
    json obstacles = json::array();
    for (const auto& o : R.planner.obstacles) obstacles.push_back({{"center", vec2(o.centre)}, {"radius", o.radius}});
    ref["obstacles"] = obstacles;
  }
  j["reference"] = ref;
  const ControllerSpec& C = s.controller;
  json c = json::object();
  writeDeclared(c, "controller", s);
  if (C.type == "open_loop") c["torques"] = C.torques_file;
  for (const std::string& section : controllerSubsections(s)) {
    json sub = json::object();
    writeDeclared(sub, "controller." + section, s);
    if (!sub.empty()) c[section] = sub;
  }
  j["controller"] = c;
  const SimulationSpec& S = s.simulation;
  // The delay as the reader takes it: a word for none and one_period, else the seconds.
  const json delay = S.delay == "seconds" && S.delay_seconds > 0 ? json(S.delay_seconds)
                     : S.delay == "one_period"                   ? json("one_period")
                                                                 : json("none");
  json sim = {{"delay", delay}};
  writeDeclared(sim, "simulation", s);
  j["simulation"] = sim;
  const DisturbanceSpec& D = s.disturbances;
  if (D.any() || D.seed != DisturbanceSpec().seed) {
    json d = json::object();
    writeDeclared(d, "disturbances", s);
    json imp = json::array();
    for (const auto& i : D.impulses) {
      if (s.spatial)
        imp.push_back({{"t", i.t}, {"duration", i.duration}, {"force", vec3(i.force)}, {"torque", vec3(i.torque)}});
      else
        imp.push_back({{"t", i.t}, {"duration", i.duration}, {"force", vec2(i.force.head<2>())}, {"torque", i.torque.z()}});
    }
    if (!D.impulses.empty()) d["impulses"] = imp;
    j["disturbances"] = d;
  }
  const UncertaintySpec& U = s.uncertainty;
  if (U.any()) {
    json params = json::array();
    for (const auto& p : U.parameters) {
      json q = {{"key", p.key}, {"distribution", p.distribution}, {"relative", p.relative}};
      if (p.distribution == "uniform") q.update({{"low", p.low}, {"high", p.high}});
      else q.update({{"mean", p.mean}, {"std", p.std}});
      params.push_back(q);
    }
    j["uncertainty"] = {{"runs", U.runs}, {"seed", U.seed}, {"noise_seed", U.noise_seed}, {"parameters", params}};
  }
  return j.dump(2) + "\n";
}

void saveScenario(const Scenario& s, const std::string& path) { writeFileAtomic(path, scenarioToJson(s)); }

Scenario otherAdmissibleSquare(Scenario s) {
  if (s.reference.type != "square")
    throw InputError("reference.type: \"" + s.reference.type + "\" is not a square; only a square has another admissible one");
  if (s.spatial) {
    // The square's first corner and its centre are symmetric in e₁ and e₂: exchanging them
    // keeps the start and the corners and reverses the order.
    const Vector3d e1 = s.reference.first_axis.normalized();
    const Vector3d e2 = s.reference.second_axis - s.reference.second_axis.dot(e1) * e1;
    s.reference.first_axis = e2.normalized();
    s.reference.second_axis = e1;
    return s;
  }
  // The corners s, s+a, s+a+b, s+b with b = a turned by ±90°: the other way round, the first
  // side is b, and b's heading is a's turned towards the first turn.
  s.reference.heading_deg = std::fmod(s.reference.heading_deg + (s.reference.ccw ? 90.0 : 270.0), 360.0);
  s.reference.ccw = !s.reference.ccw;
  return s;
}

Scenario paperScenario() {
  Scenario s;
  s.name = "paper_square";
  s.system.satellite = SatelliteParams{12.9, 0.208, Vector2d(0.327, 0.0)};
  s.system.links = {LinkParams{4.5, 0.32, 0.62, 0.31}, LinkParams{1.5, 0.049, 0.60, 0.30}};
  s.system.torque_limit = Eigen::Vector2d(50.0, 50.0);
  s.initial.q = VectorXd::Zero(5);
  s.initial.q[3] = 0.4;
  s.initial.q[4] = -0.2;
  s.initial.v = VectorXd::Zero(5);
  // As resources/scenarios/paper_square.json: the paper's W on the end-effector position,
  // plus a light weight on its velocity that damps the node-only problem's alternating
  // torques, solved by the real-time iteration.
  s.controller.nmpc.weights.ee_velocity = Vector2d(0.005, 0.005);
  s.controller.nmpc.solver.method = "rti";
  return s;
}

namespace {
/// Resizes every per-joint quantity of a scenario to n joints; new entries copy the last
/// link, with zero joint angle and rate.
/// Keeps a vector of torque limits' first n entries, the new ones at the last limit (50 N·m
/// for none).
void resizeTorqueLimits(VectorXd& limits, int n) {
  const double last = limits.size() ? limits[limits.size() - 1] : 50.0;
  VectorXd tl = VectorXd::Constant(n, last);
  tl.head(std::min<int>(n, limits.size())) = limits.head(std::min<int>(n, limits.size()));
  limits = tl;
}

Scenario resizeJoints(Scenario s, int n) {
  auto resizeSystem = [n](SystemParams& sys) {
    const LinkParams last = sys.links.back();
    sys.links.resize(n, last);
    resizeTorqueLimits(sys.torque_limit, n);
  };
  // A spatial link added is a copy of the last with its joint at the last one's end-effector
  // point, so the arm reaches on by that link and the end effector sits at the same place
  // on the new last link; removing a link puts the end effector where it was attached.
  auto resizeSpatial = [n](SpatialSystem& sys) {
    if (n > sys.joints()) {
      SpatialLink next = sys.links.back();
      next.joint_origin = sys.ee;
      sys.links.resize(n, next);
    } else if (n < sys.joints()) {
      sys.ee = sys.links[n].joint_origin;
      sys.links.resize(n);
    }
    resizeTorqueLimits(sys.torque_limit, n);
  };
  auto resizeVector = [n](VectorXd& v, double fill) {
    if (v.size() == 0) return;
    VectorXd r = VectorXd::Constant(n, fill);
    r.head(std::min<int>(n, v.size())) = v.head(std::min<int>(n, v.size()));
    v = r;
  };
  const int old = s.joints();
  // The base's coordinates ahead of the joints': in q (a spatial attitude is a quaternion)
  // and in v (and in a measurement noise's halves).
  const int base_q = s.spatial ? 7 : 3, base_v = s.spatial ? 6 : 3;
  if (s.spatial) {
    resizeSpatial(*s.spatial);
    if (s.spatial_plant) resizeSpatial(*s.spatial_plant);
  } else {
    resizeSystem(s.system);
    if (s.plant) resizeSystem(*s.plant);
  }
  auto resizeState = [&](VectorXd& x, int base) {
    VectorXd r = VectorXd::Zero(base + n);
    r.head(base + std::min(n, old)) = x.head(base + std::min(n, old));
    x = r;
  };
  resizeState(s.initial.q, base_q);
  resizeState(s.initial.v, base_v);
  resizeVector(s.disturbances.torque_noise_std, s.disturbances.torque_noise_std.size() ? s.disturbances.torque_noise_std[old - 1] : 0.0);
  resizeVector(s.disturbances.torque_rate_limit,
               s.disturbances.torque_rate_limit.size() ? s.disturbances.torque_rate_limit[old - 1] : 0.0);
  if (s.disturbances.measurement_noise_std.size()) {
    const VectorXd& m = s.disturbances.measurement_noise_std;
    VectorXd q = m.head(base_v + old), v = m.tail(base_v + old);
    resizeState(q, base_v);
    resizeState(v, base_v);
    s.disturbances.measurement_noise_std.resize(2 * (base_v + n));
    s.disturbances.measurement_noise_std << q, v;
  }
  resizeVector(s.reference.target_joints, 0.0);
  resizeVector(s.reference.planner.target_joints, 0.0);
  return s;
}
}  // namespace

void requireUnitQuaternion(const std::string& key, const Eigen::Vector4d& q) {
  const double norm = q.norm();
  if (std::abs(norm - 1.0) > 1e-9)
    ObjectReader::fail(key, "expected a unit quaternion [qw, qx, qy, qz] (norm 1 within 1e-9), got norm " + show(json(norm)));
}

const Scenario& requirePlanar(const Scenario& s) {
  if (s.spatial) throw InputError(std::string("system.dimension: ") + kSpatialOnlyModel);
  return s;
}

Scenario withLinkAdded(const Scenario& s) {
  Scenario r = resizeJoints(s, s.joints() + 1);
  // Beyond the end effector's coordinates (two in the plane, three in space) the arm is
  // redundant: with only end-effector weights NMPC's torques would be undetermined
  // (checkControllerTiming refuses that), so the new link brings a light torque weight, far
  // below the position weight's effect.
  NmpcWeights& W = r.controller.nmpc.weights;
  if (r.controller.type == "nmpc" && r.joints() > (r.spatial ? 3 : 2) && !W.weighsEveryTorque())
    W.torques = kRedundancyTorqueWeight;
  return r;
}

Scenario withLastLinkRemoved(const Scenario& s) {
  if (s.joints() <= 1) throw InputError("system.links: the arm needs at least one link");
  return resizeJoints(s, s.joints() - 1);
}

}  // namespace spacearm
