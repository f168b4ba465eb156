#include "declared_json.hpp"

#include <sstream>

namespace spacearm::detail {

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
void writeDeclared(json& j, const std::string& section, const Scenario& s, int index) {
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

}  // namespace spacearm::detail
