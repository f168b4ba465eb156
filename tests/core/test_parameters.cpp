// The declared parameters against the reader, the writer and the reference page: every
// declaration is read, range-checked and written as it says, and docs/scenario.md is the
// page the declarations make.
#include <spacearm/parameters.hpp>
#include <spacearm/scenario.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "test_support.hpp"

using namespace spacearm;
using spacearm::test::sourcePath;

namespace {

/// The paper's scenario and variants under which every section's parameters apply, as
/// the files a user would write.
const std::vector<std::string>& bases() {
  static const std::vector<std::string> b = [] {
    std::vector<Scenario> v(10, paperScenario());
    v[1].controller.type = "msac";
    v[9].controller.type = "pd";  // a controller type whose section registered with its factory
    v[2].reference.type = "circle";
    v[3].reference.type = "polyline";
    v[3].reference.waypoints = {Vector2d(-1.5, 0.4), Vector2d(-1.5, 0.3)};
    v[4].reference.type = "joint";
    v[4].reference.target_joints = Vector2d(0.5, -0.3);
    v[5].reference.type = "planned";
    v[5].reference.planner.target_ee = Vector2d(-1.5, 0.3);
    v[6].controller.nmpc.solver.prediction = "full";  // where the exact Hessian is admitted
    // A plant that differs from the model, and every disturbance.
    v[7].plant = v[7].system;
    v[7].plant->satellite.mass = 14.0;
    v[7].disturbances.torque_noise_std = Vector2d(0.1, 0.2);
    v[7].disturbances.torque_rate_limit = Vector2d(100.0, 120.0);
    v[7].disturbances.measurement_noise_std = VectorXd::Constant(10, 1e-4);
    v[8].reference.type = "planned";
    v[8].reference.planner.target_is_ee = false;
    v[8].reference.planner.target_joints = Vector2d(0.6, -0.4);
    // A spatial system whose every value is non-zero and off any axis, so that each
    // component can change (a unit axis's or quaternion's by its sign).
    Scenario sp;
    sp.name = "spatial";
    SpatialSystem& sys = sp.spatial.emplace();
    sys.satellite.mass = 350;
    sys.satellite.inertia << 90, 80, 70, 1.5, -1.0, 0.5;
    for (int i = 0; i < 3; ++i) {
      SpatialLink l;
      l.joint_origin = Vector3d(0.3 + 0.1 * i, -0.2, 0.5);
      l.joint_axis = Vector3d(1, 2 + i, 3).normalized();
      l.mass = 5 - i;
      l.com = Vector3d(0.1, 0.05, 0.2);
      l.inertia << 0.5, 0.6, 0.4, 0.02, -0.01, 0.015;
      l.armature = 0.1 + 0.05 * i;
      sys.links.push_back(l);
    }
    sys.ee = Vector3d(0.05, 0.02, 0.1);
    sys.torque_limit = Eigen::Vector3d(40, 30, 20);
    sp.initial.q = VectorXd(10);
    sp.initial.q << 0.1, -0.2, 0.3, 0, 0, 0, 0, 0.4, -0.5, 0.6;
    sp.initial.q.segment<4>(3) = Eigen::Vector4d(0.9, 0.1, -0.3, 0.2).normalized();
    sp.initial.v = VectorXd(9);
    sp.initial.v << 0.01, 0.02, -0.03, 0.004, -0.005, 0.006, 0.1, -0.2, 0.3;
    sp.reference.centre = Vector3d(0.4, -0.1, 0.6);
    sp.controller.nmpc.weights.ee_orientation = 0.5;
    sp.controller.nmpc.ee_orientation_target = Eigen::Vector4d(0.8, 0.2, -0.4, 0.4).normalized();
    // The same with a plant that differs in every value, and every spatial disturbance.
    Scenario spp = sp;
    spp.name = "spatial plant";
    SpatialSystem& plant = spp.spatial_plant.emplace(sys);
    plant.satellite.mass = 360;
    plant.satellite.inertia << 91, 81, 71, 1.4, -0.9, 0.6;
    for (SpatialLink& l : plant.links) {
      l.joint_origin += Vector3d(0.01, 0.02, -0.01);
      l.joint_axis = (l.joint_axis + Vector3d(0.1, 0, 0)).normalized();
      l.mass *= 1.1;
      l.com += Vector3d(0.01, -0.01, 0.02);
      l.inertia *= 1.05;
      l.armature *= 1.2;
    }
    plant.ee = Vector3d(0.06, 0.01, 0.12);
    spp.disturbances.torque_noise_std = Eigen::Vector3d(0.1, 0.2, 0.3);
    spp.disturbances.torque_rate_limit = Eigen::Vector3d(100.0, 120.0, 140.0);
    spp.disturbances.measurement_noise_std = VectorXd::Constant(18, 1e-4);
    // A spatial plan to a point around a keep-out sphere.
    Scenario spn = sp;
    spn.name = "spatial plan";
    spn.reference.type = "planned";
    spn.reference.centre.reset();
    spn.reference.planner.spatial_target_ee = Vector3d(0.5, 0.4, 1.2);
    spn.reference.planner.spatial_obstacles = {{Vector3d(0.2, 0.3, 1.0), 0.1}};
    std::vector<std::string> out;
    for (const Scenario& s : v) out.push_back(scenarioToJson(s));
    out.push_back(scenarioToJson(sp));
    out.push_back(scenarioToJson(spp));
    out.push_back(scenarioToJson(spn));
    return out;
  }();
  return b;
}

Scenario read(const std::string& base, const std::vector<std::string>& overrides = {}) {
  return parseScenario(base, sourcePath("resources/scenarios"), overrides);
}

/// A base under which p applies (and holds its array, if optional), and its scenario.
bool baseFor(const Parameter& p, std::string& base, Scenario& s) {
  for (const auto& b : bases()) {
    Scenario candidate = read(b);
    if (p.appliesTo(candidate) && p.presentIn(candidate)) {
      base = b;
      s = candidate;
      return true;
    }
  }
  return false;
}

std::string text(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

/// The file's key of p ("controller.weights.ee_position" for a component) and the value
/// to write there for v (the other components kept).
std::string assignment(const Parameter& p, const Scenario& s, double v) {
  if (p.component() < 0) return p.key + "=" + text(v);
  std::map<int, double> parts;
  for (const Parameter& q : parametersOf(s))
    if (q.component() >= 0 && q.section() == p.section() && q.name() == p.name()) parts[q.component()] = q.get(s);
  parts[p.component()] = v;
  std::string array;
  for (const auto& [i, x] : parts) array += (array.empty() ? "" : ",") + text(x);
  return p.section() + "." + p.name() + "=[" + array + "]";
}

/// Every parameter the bases have (array entries each their own), with a base it applies
/// under: the first one.
std::vector<std::pair<Parameter, std::string>> everyParameter() {
  std::vector<std::pair<Parameter, std::string>> out;
  std::set<std::string> seen;
  for (const auto& b : bases())
    for (Parameter& p : parametersOf(read(b)))
      if (seen.insert(p.group + " " + p.key).second) out.emplace_back(std::move(p), b);
  return out;
}

bool parses(const std::string& base, const std::string& extra, Scenario* out = nullptr) {
  try {
    Scenario s = read(base, {extra});
    if (out) *out = s;
    return true;
  } catch (const InputError&) {
    return false;
  }
}

}  // namespace

TEST(Parameters, KeysAreUniqueWhereTheyApplyAndEachApplySomewhere) {
  // A key may be declared once per dimension (initial_state.base.*), never twice for one
  // scenario.
  std::map<std::string, std::vector<const Parameter*>> declared;
  for (const Parameter& p : scenarioParameters()) declared[p.key].push_back(&p);
  for (const auto& b : bases()) {
    const Scenario s = read(b);
    for (const auto& [key, all] : declared)
      EXPECT_LE(std::count_if(all.begin(), all.end(), [&](const Parameter* p) { return p->appliesTo(s); }), 1)
          << key << " in " << b.substr(0, 60);
  }
  EXPECT_EQ(declared.at("initial_state.base.2").size(), 2u);
  EXPECT_EQ(findParameter("initial_state.base.2")->unit, "rad");  // the planar Θ_s first
  for (const Parameter& p : scenarioParameters()) {
    EXPECT_EQ(findParameter(p.key), declared.at(p.key).front()) << p.key;
    EXPECT_FALSE(p.label.empty()) << p.key;
    EXPECT_FALSE(p.doc.empty()) << p.key;
    std::string base;
    Scenario s;
    EXPECT_TRUE(baseFor(p, base, s)) << p.key;
  }
  EXPECT_EQ(findParameter("controller.no_such_key"), nullptr);
}

TEST(Parameters, EveryDeclarationIsReadRangeCheckedAndWrittenBack) {
  int numbers = 0, choices = 0, entries = 0;
  for (const auto& [p, base] : everyParameter()) {
    const Scenario s = read(base);
    entries += p.key.find_first_of("0123456789") != std::string::npos;
    if (p.type == Parameter::Type::Choice) {
      // Every other choice the scenario's cross-checks admit is written and read back (set
      // in the scenario: switching a type by --set leaves the old type's keys, which are
      // then unknown); a word outside the choices is an error naming the key.
      int others = 0;
      for (const auto& b : bases()) {
        const Scenario bs = read(b);
        if (!p.appliesTo(bs)) continue;
        for (const auto& c : p.choices) {
          if (c == p.get_text(bs)) continue;
          Scenario t = bs;
          p.set_text(t, c);
          Scenario r;
          try {
            r = read(scenarioToJson(t));
          } catch (const InputError&) {
            continue;  // e.g. the exact Hessian with the reduced model, open loop without a file
          }
          ++others;
          EXPECT_EQ(p.get_text(r), c) << p.key;
        }
      }
      EXPECT_GT(others, 0) << p.key;
      try {
        read(base, {p.key + "=not_a_choice"});
        ADD_FAILURE() << p.key << " accepted a word outside its choices";
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(p.key), std::string::npos) << e.what();
      }
      ++choices;
      continue;
    }
    const double def = p.get(s);
    // A value other than the default that the scenario's cross-checks admit.
    std::vector<double> candidates;
    if (p.type == Parameter::Type::Boolean) candidates = {def > 0.5 ? 0.0 : 1.0};
    else if (p.type == Parameter::Type::Integer) candidates = {def * 2, std::floor(def / 2), def + 1};
    else candidates = {def * 2, def / 2, def + 0.25, 0.5, 3.0, -def};  // −def: a unit vector's component
    bool found = false;
    for (const double v : candidates) {
      if (v == def || !p.checkRange(v).empty()) continue;
      Scenario r;
      const std::string set = p.type == Parameter::Type::Boolean ? p.key + "=" + (v > 0.5 ? "true" : "false")
                                                                 : assignment(p, s, v);
      if (!parses(base, set, &r)) continue;
      found = true;
      EXPECT_EQ(p.get(r), v) << p.key;
      EXPECT_EQ(p.get(parseScenario(scenarioToJson(r), r.base_dir)), v) << p.key << " in the written file";
      break;
    }
    EXPECT_TRUE(found) << p.key << ": no value other than the default was accepted";
    // Below the range: an error that names the key.
    if (std::isfinite(p.min) && p.type != Parameter::Type::Boolean) {
      const double below = p.min_exclusive ? p.min : p.min - 1;
      try {
        read(base, {assignment(p, s, below)});
        ADD_FAILURE() << p.key << " accepted " << below;
      } catch (const InputError& e) {
        const std::string file_key = p.component() < 0 ? p.key : p.section() + "." + p.name();
        EXPECT_NE(std::string(e.what()).find(file_key), std::string::npos) << e.what();
      }
    }
    ++numbers;
  }
  EXPECT_GT(numbers, 80);
  EXPECT_GT(choices, 8);
  EXPECT_GT(entries, 30);  // links' fields, torque limits, initial state, noise, targets
}

TEST(Parameters, EveryApplicableDeclarationIsWrittenAndOthersAreUnknownKeys) {
  for (const auto& b : bases()) {
    const Scenario s = read(b);
    const std::string json = scenarioToJson(s);
    for (const Parameter& p : parametersOf(s)) {
      EXPECT_NE(json.find("\"" + p.name() + "\""), std::string::npos) << p.key << " is declared but not written";
    }
  }
  // A key that is not declared, or not for this controller, is refused by name.
  const std::pair<std::string, std::string> bad[] = {{"controller.weights.torque_ratee=1", "controller.weights.torque_ratee"},
                                                     {"controller.gains.kp0=1", "controller.gains"},
                                                     {"simulation.stepp=1", "simulation.stepp"}};
  for (const auto& [assignment, named] : bad) {
    try {
      read(bases().front(), {assignment});
      ADD_FAILURE() << assignment;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(named), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("unknown key"), std::string::npos) << e.what();
    }
  }
}

TEST(Parameters, TheReferencePageIsCurrent) {
  std::ifstream f(sourcePath("docs/scenario.md"));
  ASSERT_TRUE(f) << "docs/scenario.md is missing";
  std::stringstream ss;
  ss << f.rdbuf();
  EXPECT_EQ(ss.str(), parametersMarkdown())
      << "docs/scenario.md is out of date: regenerate it with `build/app/spacearm-cli schema > docs/scenario.md`";
}

TEST(Parameters, TheFuzzDictionaryHoldsEveryDeclaredKey) {
  std::ifstream f(sourcePath("tests/fuzz/scenario.dict"));
  ASSERT_TRUE(f);
  std::set<std::string> words;
  for (std::string line; std::getline(f, line);)
    if (line.size() > 2 && line.front() == '"') words.insert(line.substr(1, line.size() - 2));
  for (const Parameter& p : scenarioParameters()) {
    EXPECT_TRUE(words.count(p.name())) << p.name();
    for (const auto& c : p.choices) EXPECT_TRUE(words.count(c)) << c;
  }
}

TEST(Parameters, ChangesBetweenScenariosAreListedAndSummarised) {
  const Scenario base = paperScenario();
  EXPECT_TRUE(parameterChanges(base, base).empty());
  Scenario s = base;
  s.controller.nmpc.horizon = 2.0;
  s.controller.nmpc.intervals = 40;
  s.controller.nmpc.weights.ee_velocity.x() = 0.05;
  s.system.links[1].mass = 2.5;
  const std::vector<ParameterChange> changes = parameterChanges(base, s);
  ASSERT_EQ(changes.size(), 4u);
  // In the order of the declarations: the system before the controller.
  EXPECT_EQ(changes[0].key, "system.links.1.mass");
  EXPECT_EQ(changes[0].from, "1.5");
  EXPECT_EQ(changes[0].to, "2.5");
  EXPECT_EQ(changes[1].key, "controller.horizon");
  EXPECT_EQ(changes[1].unit, "s");
  EXPECT_EQ(changesSummary(changes), "links.1.mass 2.5 kg, horizon 2 s, intervals 40, …");
  EXPECT_EQ(changesSummary(changes, 10), "links.1.mass 2.5 kg, horizon 2 s, intervals 40, weights.ee_velocity.x 0.05 s²/m²");
  // Another controller: its type is named by the run, the settings that no longer apply are
  // listed as gone, and the new ones as they are.
  Scenario msac = base;
  msac.controller.type = "msac";
  const std::vector<ParameterChange> switched = parameterChanges(base, msac);
  bool type = false, horizon_gone = false, gain_new = false;
  for (const ParameterChange& c : switched) {
    type |= c.key == "controller.type" && c.from == "nmpc" && c.to == "msac";
    horizon_gone |= c.key == "controller.horizon" && c.to == "—";
    gain_new |= c.key == "controller.gains.kp0" && c.from == "—" && c.to == "400";
  }
  EXPECT_TRUE(type && horizon_gone && gain_new);
  EXPECT_EQ(changesSummary(switched), "");  // the type says it all
}
