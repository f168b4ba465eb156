#include <spacearm/dynamics.hpp>
#include <spacearm/files.hpp>
#include <spacearm/parameters.hpp>
#include <spacearm/reference.hpp>
#include <spacearm/scenario.hpp>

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
namespace fs = std::filesystem;

namespace {

std::string typeName(const json& j) {
  switch (j.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return "a boolean";
    case json::value_t::string: return "a string";
    case json::value_t::array: return "an array";
    case json::value_t::object: return "an object";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float: return "a number";
    default: return "a value";
  }
}

std::string show(const json& j) {
  // Replace, not throw on, bytes that are not UTF-8: this text only goes into a message.
  std::string s = j.dump(-1, ' ', false, json::error_handler_t::replace);
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

/// Reads one JSON object strictly: every key must be consumed, and each value is checked.
class ObjectReader {
 public:
  ObjectReader(const json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j_.is_object()) fail(path_, "expected an object, got " + typeName(j_));
  }

  [[noreturn]] static void fail(const std::string& path, const std::string& what) {
    throw InputError((path.empty() ? std::string("scenario") : path) + ": " + what);
  }

  std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  /// Added to this object's (and the objects in it) unknown-key message: why a key that
  /// exists elsewhere is not known here.
  void note(const std::string& why) { note_ = why; }
  const std::string& path() const { return path_; }
  bool has(const std::string& k) const { return j_.contains(k); }
  const json* get(const std::string& k) {
    used_.insert(k);
    auto it = j_.find(k);
    return it == j_.end() ? nullptr : &*it;
  }

  enum class Range { Any, Positive, NonNegative };

  static double toNumber(const json& v, const std::string& path, Range range) {
    if (!v.is_number()) fail(path, "expected a number, got " + typeName(v) + " " + show(v));
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(path, "expected a finite number, got " + show(v));
    if (range == Range::Positive && !(x > 0)) fail(path, "expected a positive number, got " + show(v));
    if (range == Range::NonNegative && x < 0) fail(path, "expected a non-negative number, got " + show(v));
    return x;
  }

  double number(const std::string& k, double def, Range range = Range::Any) {
    const json* v = get(k);
    return v ? toNumber(*v, key(k), range) : def;
  }
  double requiredNumber(const std::string& k, Range range = Range::Any) {
    if (!has(k)) fail(key(k), "missing (expected a number)");
    return number(k, 0, range);
  }
  int integer(const std::string& k, int def, int min_value) {
    const json* v = get(k);
    if (!v) return def;
    if (!v->is_number_integer() && !v->is_number_unsigned())
      fail(key(k), "expected an integer, got " + typeName(*v) + " " + show(*v));
    const long long x = v->get<long long>();
    if (x < min_value) fail(key(k), "expected an integer >= " + std::to_string(min_value) + ", got " + show(*v));
    return static_cast<int>(x);
  }
  bool boolean(const std::string& k, bool def) {
    const json* v = get(k);
    if (!v) return def;
    if (!v->is_boolean()) fail(key(k), "expected true or false, got " + typeName(*v) + " " + show(*v));
    return v->get<bool>();
  }
  std::string string(const std::string& k, const std::string& def, const std::vector<std::string>& choices = {}) {
    const json* v = get(k);
    if (!v) return def;
    if (!v->is_string()) fail(key(k), "expected a string, got " + typeName(*v) + " " + show(*v));
    std::string s = v->get<std::string>();
    if (!choices.empty() && std::find(choices.begin(), choices.end(), s) == choices.end()) {
      std::string list;
      for (const auto& c : choices) list += (list.empty() ? "\"" : ", \"") + c + "\"";
      fail(key(k), "expected one of " + list + ", got \"" + s + "\"");
    }
    return s;
  }
  /// A vector of numbers; size < 0 means any size.
  static VectorXd toVector(const json& v, const std::string& path, int size, Range range) {
    if (!v.is_array()) fail(path, "expected an array of numbers, got " + typeName(v) + " " + show(v));
    if (size >= 0 && static_cast<int>(v.size()) != size)
      fail(path, "expected " + std::to_string(size) + " numbers, got " + std::to_string(v.size()));
    VectorXd x(v.size());
    for (size_t i = 0; i < v.size(); ++i) x[i] = toNumber(v[i], path + "." + std::to_string(i), range);
    return x;
  }
  VectorXd vector(const std::string& k, const VectorXd& def, int size, Range range = Range::Any) {
    const json* v = get(k);
    return v ? toVector(*v, key(k), size, range) : def;
  }
  Vector2d vec2(const std::string& k, const Vector2d& def) { return vector(k, def, 2); }
  /// An array of objects, each read by f(reader).
  void objects(const std::string& k, const std::function<void(ObjectReader&)>& f) {
    const json* v = get(k);
    if (!v) return;
    if (!v->is_array()) fail(key(k), "expected an array, got " + typeName(*v));
    for (size_t i = 0; i < v->size(); ++i) {
      ObjectReader r((*v)[i], key(k) + "." + std::to_string(i));
      r.note_ = note_;
      f(r);
      r.finish();
    }
  }
  void object(const std::string& k, const std::function<void(ObjectReader&)>& f) {
    const json* v = get(k);
    if (!v) return;
    ObjectReader r(*v, key(k));
    r.note_ = note_;
    f(r);
    r.finish();
  }
  /// Every key must have been read: an unknown key is an error that names it.
  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (used_.count(it.key())) continue;
      std::string known;
      for (const auto& u : used_) known += (known.empty() ? "" : ", ") + u;
      fail(key(it.key()), "unknown key (known here: " + known + (note_.empty() ? "" : "; " + note_) + ")");
    }
  }

 private:
  const json& j_;
  std::string path_;
  std::set<std::string> used_;
  std::string note_;
};
using Range = ObjectReader::Range;

/// A number checked against its declaration's range.
double declaredNumber(const json& v, const std::string& path, const Parameter& p) {
  const double x = ObjectReader::toNumber(v, path, Range::Any);
  const std::string expected = p.checkRange(x);
  if (!expected.empty()) ObjectReader::fail(path, "expected " + expected + ", got " + show(v));
  return x;
}

/// The declarations' pattern of an object's path ("system.links.3" → "system.links.*")
/// and the index in it (3), or −1.
std::pair<std::string, int> sectionPattern(const std::string& path) {
  std::string pattern;
  int index = -1;
  std::stringstream ss(path);
  for (std::string part; std::getline(ss, part, '.');) {
    if (!part.empty() && part.find_first_not_of("0123456789") == std::string::npos) {
      index = std::stoi(part);
      part = "*";
    }
    pattern += (pattern.empty() ? "" : ".") + part;
  }
  return {pattern, index};
}

/// The declarations of the vector whose components p is one of that apply to s, in
/// component order.
std::vector<const Parameter*> componentsOf(const Parameter& p, const Scenario& s) {
  std::vector<const Parameter*> out;
  for (const Parameter& q : scenarioParameters())
    if (q.component() >= 0 && q.section() == p.section() && q.name() == p.name() && q.appliesTo(s)) out.push_back(&q);
  std::sort(out.begin(), out.end(), [](const Parameter* a, const Parameter* b) { return a->component() < b->component(); });
  return out;
}

/// Reads the declared parameters of the object r reads that apply to s, in the order of
/// their declarations (a type before what depends on it). Inside an array of objects
/// ("system.links.2") its entry's declarations are read.
void readDeclared(ObjectReader& r, Scenario& s) {
  const auto [pattern, index] = sectionPattern(r.path());
  for (const Parameter& decl : scenarioParameters()) {
    if (decl.section() != pattern || decl.component() > 0 || !decl.appliesTo(s)) continue;
    const std::string name = decl.name(), path = r.key(name);
    if (decl.required && !r.has(name)) {
      const int size = decl.isArray() ? decl.entries(s) : decl.component() == 0 ? int(componentsOf(decl, s).size()) : 0;
      ObjectReader::fail(path, size ? "missing (expected an array of " + std::to_string(size) + " numbers)"
                                    : "missing (expected a number)");
    }
    if (decl.isArray()) {
      // An array of numbers, one per entry (or one number for all, where it may).
      const json* v = r.get(name);
      if (!v) continue;
      const int n = decl.entries(s);
      if (decl.fills && v->is_number()) {
        const Parameter first = decl.entry(0);
        const double x = declaredNumber(*v, path, first);
        for (int i = 0; i < n; ++i) decl.set_at(s, i, x);
        continue;
      }
      const std::string all = decl.fills ? " (or one number for all)" : "";
      if (!v->is_array())
        ObjectReader::fail(path, "expected an array of " + std::to_string(n) + " numbers" + all + ", got " + typeName(*v) +
                                     " " + show(*v));
      if (static_cast<int>(v->size()) != n)
        ObjectReader::fail(path, "expected " + std::to_string(n) + " numbers" + all + ", got " + std::to_string(v->size()));
      for (int i = 0; i < n; ++i) decl.set_at(s, i, declaredNumber((*v)[i], path + "." + std::to_string(i), decl));
      continue;
    }
    const Parameter p = decl.isTemplate() ? decl.entry(index) : decl;
    switch (p.type) {
      case Parameter::Type::Choice: p.set_text(s, r.string(name, p.get_text(s), p.choices)); break;
      case Parameter::Type::Boolean: p.set(s, r.boolean(name, p.get(s) > 0.5) ? 1.0 : 0.0); break;
      case Parameter::Type::Integer: {
        const int x = r.integer(name, static_cast<int>(p.get(s)), static_cast<int>(p.min));
        if (x > p.max) ObjectReader::fail(path, "expected an integer <= " + show(json(p.max)) + ", got " + std::to_string(x));
        p.set(s, x);
        break;
      }
      case Parameter::Type::Number: {
        const json* v = r.get(name);
        if (!v) break;
        if (p.component() < 0) {
          p.set(s, declaredNumber(*v, path, p));
          break;
        }
        // A fixed-size vector: its components are declared one by one (in an array of
        // objects, as templates: each component's entry for this object).
        const std::vector<const Parameter*> parts = componentsOf(decl, s);
        if (!v->is_array() || v->size() != parts.size())
          ObjectReader::fail(path, "expected an array of " + std::to_string(parts.size()) + " numbers, got " + typeName(*v) +
                                       " " + show(*v));
        for (std::size_t i = 0; i < parts.size(); ++i) {
          const Parameter part = decl.isTemplate() ? parts[i]->entry(index) : *parts[i];
          part.set(s, declaredNumber((*v)[i], path + "." + std::to_string(i), part));
        }
        break;
      }
    }
  }
}

/// Writes the declared parameters of `section` (a pattern, with `index` for an array's
/// object) that apply to s into j, the object of that section.
void writeDeclared(json& j, const std::string& section, const Scenario& s, int index = -1) {
  for (const Parameter& decl : scenarioParameters()) {
    if (decl.section() != section || !decl.appliesTo(s) || !decl.presentIn(s)) continue;
    json& slot = j[decl.name()];
    if (decl.isArray()) {
      slot = json::array();
      for (int i = 0; i < decl.entries(s); ++i) slot.push_back(decl.get_at(s, i));
      continue;
    }
    const Parameter p = decl.isTemplate() ? decl.entry(index) : decl;
    switch (p.type) {
      case Parameter::Type::Choice: slot = p.get_text(s); break;
      case Parameter::Type::Boolean: slot = p.get(s) > 0.5; break;
      case Parameter::Type::Integer: slot = static_cast<long long>(p.get(s)); break;
      case Parameter::Type::Number:
        if (p.component() < 0) slot = p.get(s);
        else {
          if (!slot.is_array()) slot = json::array();
          while (static_cast<int>(slot.size()) <= p.component()) slot.push_back(0.0);
          slot[p.component()] = p.get(s);
        }
        break;
    }
  }
}

const char* const kSpatialOnlyModel = "spatial scenarios: only `spacearm-cli model` is available so far";
const char* const kSpatialNote = "system.dimension is \"spatial\"";

/// Reads a spatial `system` into s.spatial. Link 1's joint_origin is the mount: the
/// satellite has no key for it.
void readSpatialSystem(ObjectReader& r, Scenario& s) {
  r.note(kSpatialNote);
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

/// Reads a `system` (or, with `plant`, a `plant` section, whose values default to the
/// system's).
void readSystem(ObjectReader& r, Scenario& s, bool plant) {
  const std::string dim = r.string("dimension", "planar", {"planar", "spatial"});
  if (dim == "spatial" && plant)
    ObjectReader::fail(r.key("dimension"), "a spatial plant is not available yet: the plant section is planar only");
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
  auto readStart = [&] {
    if (r.has("start")) ref.start = r.vec2("start", Vector2d::Zero());
  };
  auto readObstacles = [](ObjectReader& owner, std::vector<Obstacle>& out) {
    out.clear();
    owner.objects("obstacles", [&](ObjectReader& o) {
      Obstacle ob;
      ob.centre = o.vec2("center", Vector2d::Zero());
      ob.radius = o.requiredNumber("radius", Range::Positive);
      out.push_back(ob);
    });
  };
  // Keep-out zones: the planner's constraints with a planned reference, otherwise drawn in
  // the scene and checked after the run (the metrics' obstacle clearance).
  if (ref.type != "planned") readObstacles(r, ref.planner.obstacles);
  if (ref.type == "square" || ref.type == "circle") {
    readStart();
  } else if (ref.type == "polyline") {
    readStart();
    if (const json* w = r.get("waypoints")) {
      if (!w->is_array() || w->empty()) ObjectReader::fail(r.key("waypoints"), "expected a non-empty array of [x, y]");
      ref.waypoints.clear();
      for (size_t i = 0; i < w->size(); ++i)
        ref.waypoints.push_back(ObjectReader::toVector((*w)[i], r.key("waypoints") + "." + std::to_string(i), 2, Range::Any));
    } else {
      ObjectReader::fail(r.key("waypoints"), "missing (expected an array of [x, y])");
    }
    if (r.has("segment_durations")) {
      const VectorXd d = r.vector("segment_durations", VectorXd(), static_cast<int>(ref.waypoints.size()), Range::Positive);
      ref.segment_durations.assign(d.data(), d.data() + d.size());
    }
  } else if (ref.type == "planned") {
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
      if (!have_target) ObjectReader::fail(p.key("target"), "missing (expected { \"ee\": [x, y] } or { \"joints\": [...] })");
      readObstacles(p, ps.obstacles);
    });
    if (!have_planner) ObjectReader::fail(r.key("planner"), "missing (expected the planner's settings)");
  }
}

void readController(ObjectReader& r, Scenario& s, const std::string& base_dir) {
  ControllerSpec& c = s.controller;
  readDeclared(r, s);
  if (c.type == "open_loop") {
    const std::string f = r.string("torques", "");
    if (f.empty()) ObjectReader::fail(r.key("torques"), "missing (expected the path of a CSV file t,u1,...,un)");
    c.torques_file = fs::path(f).is_absolute() ? f : (fs::path(base_dir) / f).lexically_normal().string();
  } else if (c.type == "nmpc") {
    r.object("weights", [&](ObjectReader& w) { readDeclared(w, s); });
    r.object("solver", [&](ObjectReader& sr) {
      readDeclared(sr, s);
      // The second derivatives are those of the full model's integrator: the reduced
      // prediction has none to offer.
      const NmpcSolverSpec& S = c.nmpc.solver;
      if (S.hessian == "exact" && S.prediction == "reduced")
        ObjectReader::fail(sr.key("hessian"), "\"exact\" needs the full model's second derivatives, but "
                                              "controller.solver.prediction is \"reduced\"; set prediction to \"full\" "
                                              "or use \"gauss_newton\"");
    });
  } else if (c.type == "msac") {
    r.object("gains", [&](ObjectReader& g) { readDeclared(g, s); });
  }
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
  if (s.spatial || s.controller.type != "nmpc") return;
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
  const int determined = 2 + (W.base_attitude > 0 ? 1 : 0);
  if (s.reference.type != "joint" && s.system.joints() > determined && !W.weighsEveryTorque())
    ObjectReader::fail("controller.weights",
                       "an arm of " + std::to_string(s.system.joints()) + " joints tracking " +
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

/// The `system` (or, with `plant`, the `plant`) section.
json systemJson(const Scenario& s, bool plant) {
  const std::string prefix = plant ? "plant" : "system";
  const bool spatial = !plant && s.spatial;
  json j = {{"dimension", spatial ? "spatial" : "planar"}, {"satellite", json::object()}};
  writeDeclared(j["satellite"], prefix + ".satellite", s);
  json links = json::array();
  for (int i = 0; i < (plant ? s.plant->joints() : spatial ? s.spatial->joints() : s.system.joints()); ++i) {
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

/// The rest of a spatial scenario after its system: the initial state, and no section a
/// run would need.
Scenario readSpatialRest(ObjectReader& r, Scenario& s) {
  for (const char* section : {"plant", "reference", "controller", "simulation", "disturbances", "uncertainty"})
    if (r.has(section))
      ObjectReader::fail(section, std::string(kSpatialOnlyModel) +
                                      ", so a spatial file holds only schema, name, system and initial_state");
  const SpatialSystem& sys = *s.spatial;
  s.initial.q = VectorXd::Zero(sys.configurations());
  s.initial.q[3] = 1.0;  // the identity attitude
  s.initial.v = VectorXd::Zero(sys.dofs());
  r.object("initial_state", [&](ObjectReader& ir) {
    ir.note(kSpatialNote);
    readDeclared(ir, s);
  });
  const double norm = s.initial.q.segment<4>(3).norm();
  if (std::abs(norm - 1.0) > 1e-9)
    ObjectReader::fail("initial_state.attitude", "expected a unit quaternion [qw, qx, qy, qz] (norm 1 within 1e-9), got norm " +
                                                     show(json(norm)));
  r.finish();
  try {
    sys.validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("system.") + e.what());
  }
  return s;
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
  if (s.spatial) return readSpatialRest(r, s);
  const int n = s.system.joints();
  r.object("plant", [&](ObjectReader& pr) {
    s.plant = s.system;
    readSystem(pr, s, true);
  });
  s.initial.q = VectorXd::Zero(3 + n);
  s.initial.v = VectorXd::Zero(3 + n);
  r.object("initial_state", [&](ObjectReader& ir) { readDeclared(ir, s); });
  r.object("reference", [&](ObjectReader& rr) { readReference(rr, s); });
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
    dr.objects("impulses", [&](ObjectReader& ir) {
      Impulse im;
      im.t = ir.requiredNumber("t", Range::NonNegative);
      im.duration = ir.number("duration", im.duration, Range::Positive);
      im.force = ir.vec2("force", im.force);
      im.torque = ir.number("torque", im.torque);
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
    s.system.validate();
    if (s.plant) s.plant->validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("system.") + e.what());
  }
  checkControllerTiming(s);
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
  if (s.plant && !s.spatial) j["plant"] = systemJson(s, true);
  j["initial_state"] = json::object();
  writeDeclared(j["initial_state"], "initial_state", s);
  // A spatial scenario has nothing yet that would run it.
  if (s.spatial) return j.dump(2) + "\n";
  const ReferenceSpec& R = s.reference;
  json ref = json::object();
  writeDeclared(ref, "reference", s);
  if (R.type == "polyline") {
    json w = json::array();
    for (const auto& p : R.waypoints) w.push_back(vec2(p));
    ref["waypoints"] = w;
    if (!R.segment_durations.empty()) ref["segment_durations"] = R.segment_durations;
  } else if (R.type == "planned") {
    const PlannerSpec& P = R.planner;
    json obstacles = json::array();
    for (const auto& o : P.obstacles) obstacles.push_back({{"center", vec2(o.centre)}, {"radius", o.radius}});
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
  for (const char* section : {"weights", "solver", "gains"}) {
    json sub = json::object();
    writeDeclared(sub, std::string("controller.") + section, s);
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
    for (const auto& i : D.impulses)
      imp.push_back({{"t", i.t}, {"duration", i.duration}, {"force", vec2(i.force)}, {"torque", i.torque}});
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
Scenario resizeJoints(Scenario s, int n) {
  auto resizeSystem = [n](SystemParams& sys) {
    const LinkParams last = sys.links.back();
    const double limit = sys.torque_limit.size() ? sys.torque_limit[sys.torque_limit.size() - 1] : 50.0;
    sys.links.resize(n, last);
    VectorXd tl = VectorXd::Constant(n, limit);
    tl.head(std::min<int>(n, sys.torque_limit.size())) = sys.torque_limit.head(std::min<int>(n, sys.torque_limit.size()));
    sys.torque_limit = tl;
  };
  auto resizeVector = [n](VectorXd& v, double fill) {
    if (v.size() == 0) return;
    VectorXd r = VectorXd::Constant(n, fill);
    r.head(std::min<int>(n, v.size())) = v.head(std::min<int>(n, v.size()));
    v = r;
  };
  const int old = s.system.joints();
  resizeSystem(s.system);
  if (s.plant) resizeSystem(*s.plant);
  auto resizeState = [&](VectorXd& x) {
    VectorXd r = VectorXd::Zero(3 + n);
    r.head(3 + std::min(n, old)) = x.head(3 + std::min(n, old));
    x = r;
  };
  resizeState(s.initial.q);
  resizeState(s.initial.v);
  resizeVector(s.disturbances.torque_noise_std, s.disturbances.torque_noise_std.size() ? s.disturbances.torque_noise_std[old - 1] : 0.0);
  resizeVector(s.disturbances.torque_rate_limit,
               s.disturbances.torque_rate_limit.size() ? s.disturbances.torque_rate_limit[old - 1] : 0.0);
  if (s.disturbances.measurement_noise_std.size()) {
    const VectorXd& m = s.disturbances.measurement_noise_std;
    VectorXd q = m.head(3 + old), v = m.tail(3 + old);
    resizeState(q);
    resizeState(v);
    s.disturbances.measurement_noise_std.resize(2 * (3 + n));
    s.disturbances.measurement_noise_std << q, v;
  }
  resizeVector(s.reference.target_joints, 0.0);
  resizeVector(s.reference.planner.target_joints, 0.0);
  return s;
}
}  // namespace

const Scenario& requirePlanar(const Scenario& s) {
  if (s.spatial) throw InputError(std::string("system.dimension: ") + kSpatialOnlyModel);
  return s;
}

Scenario withLinkAdded(const Scenario& s) {
  requirePlanar(s);
  Scenario r = resizeJoints(s, s.system.joints() + 1);
  // Beyond the end effector's two coordinates the arm is redundant: with only end-effector
  // weights NMPC's torques would be undetermined (checkControllerTiming refuses that), so
  // the new link brings a light torque weight, far below the position weight's effect.
  NmpcWeights& W = r.controller.nmpc.weights;
  if (r.controller.type == "nmpc" && r.system.joints() > 2 && !W.weighsEveryTorque())
    W.torques = kRedundancyTorqueWeight;
  return r;
}

Scenario withLastLinkRemoved(const Scenario& s) {
  requirePlanar(s);
  if (s.system.joints() <= 1) throw InputError("system.links: the arm needs at least one link");
  return resizeJoints(s, s.system.joints() - 1);
}

namespace {
struct ReferenceRegistry {
  std::mutex mutex;
  std::map<std::string, ReferenceFactory> factories;
};

Vector2d referenceStart(const Scenario& s) {
  return s.reference.start ? *s.reference.start : endEffector(s.system, s.initial.q);
}

ReferenceRegistry& referenceRegistry() {
  static ReferenceRegistry registry;
  static const bool builtins = [] {
    std::map<std::string, ReferenceFactory>& f = registry.factories;
    f["square"] = [](const Scenario& s) -> std::unique_ptr<Reference> {
      const ReferenceSpec& R = s.reference;
      return makeSquare(referenceStart(s), R.side, R.side_duration, R.heading_deg, R.ccw, R.hold);
    };
    f["circle"] = [](const Scenario& s) -> std::unique_ptr<Reference> {
      const ReferenceSpec& R = s.reference;
      return std::make_unique<CircleReference>(referenceStart(s), R.radius, R.centre_deg, R.period, R.ccw, R.hold);
    };
    f["polyline"] = [](const Scenario& s) -> std::unique_ptr<Reference> {
      const ReferenceSpec& R = s.reference;
      std::vector<Vector2d> pts{referenceStart(s)};
      pts.insert(pts.end(), R.waypoints.begin(), R.waypoints.end());
      std::vector<double> d = R.segment_durations;
      if (d.empty())
        for (size_t i = 1; i < pts.size(); ++i) d.push_back(std::max(0.1, (pts[i] - pts[i - 1]).norm() / R.speed));
      return std::make_unique<PolylineReference>(pts, d, R.time_law, R.hold);
    };
    f["joint"] = [](const Scenario& s) -> std::unique_ptr<Reference> {
      const ReferenceSpec& R = s.reference;
      return std::make_unique<JointReference>(s.initial.q.tail(s.system.joints()), R.target_joints, R.duration,
                                              R.time_law, R.hold);
    };
    return true;
  }();
  (void)builtins;
  return registry;
}
}  // namespace

void registerReference(const std::string& type, ReferenceFactory factory) {
  ReferenceRegistry& r = referenceRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  r.factories[type] = std::move(factory);
}

std::vector<std::string> registeredReferences() {
  ReferenceRegistry& r = referenceRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<std::string> types;
  for (const auto& f : r.factories) types.push_back(f.first);
  return types;
}

std::unique_ptr<Reference> makeReference(const Scenario& s) {
  requirePlanar(s);
  ReferenceFactory factory;
  {
    ReferenceRegistry& r = referenceRegistry();
    std::lock_guard<std::mutex> lock(r.mutex);
    auto it = r.factories.find(s.reference.type);
    if (it != r.factories.end()) factory = it->second;
  }
  if (!factory) {
    if (s.reference.type == "planned")
      throw InputError("reference.type: \"planned\" needs the optimal planner, which this program does not serve "
                       "(link spacearm::planner and call registerPlanner())");
    throw InputError("reference.type: unknown type \"" + s.reference.type + "\"");
  }
  try {
    return factory(s);
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("reference: ") + e.what());
  }
}

}  // namespace spacearm
