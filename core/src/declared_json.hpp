#pragma once
// Scenario JSON read strictly and written from the declared parameters: shared by the
// scenario's reader and writer (scenario.cpp), not part of the installed interface.
#include <spacearm/parameters.hpp>
#include <spacearm/scenario.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace spacearm::detail {

using nlohmann::json;

/// "a number", "an array", … for messages.
std::string typeName(const json& j);
/// The value as short text for a message.
std::string show(const json& j);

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
  Vector3d vec3(const std::string& k, const Vector3d& def) { return vector(k, def, 3); }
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
double declaredNumber(const json& v, const std::string& path, const Parameter& p);
/// The declarations' pattern of an object's path ("system.links.3" → "system.links.*")
/// and the index in it (3), or −1.
std::pair<std::string, int> sectionPattern(const std::string& path);
/// The declarations of the vector whose components p is one of that apply to s, in
/// component order.
std::vector<const Parameter*> componentsOf(const Parameter& p, const Scenario& s);
/// Reads the declared parameters of the object r reads that apply to s, in the order of
/// their declarations (a type before what depends on it). Inside an array of objects
/// ("system.links.2") its entry's declarations are read.
void readDeclared(ObjectReader& r, Scenario& s);
/// Writes the declared parameters of `section` (a pattern, with `index` for an array's
/// object) that apply to s into j, the object of that section.
void writeDeclared(json& j, const std::string& section, const Scenario& s, int index = -1);

}  // namespace spacearm::detail
