#pragma once
/// Declaring parameters: what the core's sections and each registered controller use to
/// add their declarations (key, type, unit, range, default, documentation and the place of
/// the value in a Scenario) to the scenario's schema. See parameters.hpp.
#include <spacearm/parameters.hpp>

#include <algorithm>
#include <functional>
#include <string>
#include <vector>

namespace spacearm {

/// A declaration under construction: key, group, label, unit and the accessors, then the
/// range, choices, documentation and applicability.
class ParameterDeclarer {
 public:
  explicit ParameterDeclarer(std::vector<Parameter>& out) : out_(out) {}

  Parameter& number(const std::string& key, const std::string& group, const std::string& label,
                    const std::string& unit, std::function<double&(Scenario&)> field) {
    Parameter& p = add(key, Parameter::Type::Number, group, label, unit);
    p.get = [field](const Scenario& s) { return field(const_cast<Scenario&>(s)); };
    p.set = [field](Scenario& s, double v) { field(s) = v; };
    return p;
  }
  Parameter& integer(const std::string& key, const std::string& group, const std::string& label,
                     std::function<int&(Scenario&)> field) {
    Parameter& p = add(key, Parameter::Type::Integer, group, label, "");
    p.get = [field](const Scenario& s) { return double(field(const_cast<Scenario&>(s))); };
    p.set = [field](Scenario& s, double v) { field(s) = static_cast<int>(v); };
    p.min = 1;
    return p;
  }
  Parameter& boolean(const std::string& key, const std::string& group, const std::string& label,
                     std::function<bool&(Scenario&)> field) {
    Parameter& p = add(key, Parameter::Type::Boolean, group, label, "");
    p.get = [field](const Scenario& s) { return field(const_cast<Scenario&>(s)) ? 1.0 : 0.0; };
    p.set = [field](Scenario& s, double v) { field(s) = v > 0.5; };
    p.min = 0;
    p.max = 1;
    return p;
  }
  Parameter& choice(const std::string& key, const std::string& group, const std::string& label,
                    std::vector<std::string> values, std::vector<std::string> labels,
                    std::function<std::string(const Scenario&)> get, std::function<void(Scenario&, const std::string&)> set) {
    Parameter& p = add(key, Parameter::Type::Choice, group, label, "");
    p.choices = std::move(values);
    p.choice_labels = std::move(labels);
    p.get_text = std::move(get);
    p.set_text = std::move(set);
    return p;
  }
  /// An entry of an array of entries(s) values, through get and set (which size the
  /// array to entries(s) when it is not).
  Parameter& numberAt(const std::string& key, const std::string& group, const std::string& label,
                      const std::string& unit, std::function<int(const Scenario&)> entries,
                      std::function<double(const Scenario&, int)> get, std::function<void(Scenario&, int, double)> set) {
    Parameter& p = add(key, Parameter::Type::Number, group, label, unit);
    p.entries = std::move(entries);
    p.get_at = std::move(get);
    p.set_at = std::move(set);
    return p;
  }
  /// An entry of a vector with one value per entries(s).
  Parameter& vectorAt(const std::string& key, const std::string& group, const std::string& label, const std::string& unit,
                      std::function<int(const Scenario&)> entries, std::function<VectorXd&(Scenario&)> vector) {
    return numberAt(
        key, group, label, unit, entries,
        [vector](const Scenario& s, int i) {
          const VectorXd& v = vector(const_cast<Scenario&>(s));
          return i < v.size() ? v[i] : 0.0;
        },
        [vector, entries](Scenario& s, int i, double x) {
          VectorXd& v = vector(s);
          const int n = entries(s);
          if (v.size() != n) {
            const VectorXd old = v;
            v = VectorXd::Zero(n);
            v.head(std::min<int>(n, old.size())) = old.head(std::min<int>(n, old.size()));
          }
          v[i] = x;
        });
  }
  /// A component of a fixed-size vector (its index in the key's last part).
  Parameter& component(const std::string& key, const std::string& group, const std::string& label,
                       const std::string& unit, int size, int index, std::function<VectorXd&(Scenario&)> vector) {
    Parameter& p = add(key, Parameter::Type::Number, group, label, unit);
    p.get = [vector, index](const Scenario& s) {
      const VectorXd& v = vector(const_cast<Scenario&>(s));
      return index < v.size() ? v[index] : 0.0;
    };
    p.set = [vector, index, size](Scenario& s, double x) {
      VectorXd& v = vector(s);
      if (v.size() < size) v = VectorXd::Zero(size);
      v[index] = x;
    };
    return p;
  }
  /// A number that not every scenario holds: field gives its place, or nullptr (get is
  /// then 0 and set does nothing; the declaration's `applies` keeps such scenarios away).
  Parameter& numberIn(const std::string& key, const std::string& group, const std::string& label,
                      const std::string& unit, std::function<double*(Scenario&)> field) {
    Parameter& p = add(key, Parameter::Type::Number, group, label, unit);
    p.get = [field](const Scenario& s) {
      const double* x = field(const_cast<Scenario&>(s));
      return x ? *x : 0.0;
    };
    p.set = [field](Scenario& s, double v) {
      if (double* x = field(s)) *x = v;
    };
    return p;
  }
  Parameter& text(std::function<std::string&(Scenario&)> field, const std::string& key, const std::string& group,
                  const std::string& label, std::vector<std::string> values, std::vector<std::string> labels) {
    return choice(key, group, label, std::move(values), std::move(labels),
                  [field](const Scenario& s) { return field(const_cast<Scenario&>(s)); },
                  [field](Scenario& s, const std::string& v) { field(s) = v; });
  }

  /// Adds a declaration made elsewhere.
  void adopt(Parameter p) { out_.push_back(std::move(p)); }

  /// A number of a controller registered outside the core, kept in the scenario's
  /// controller.settings under its key: `fallback` until a file or --set gives it.
  Parameter& setting(const std::string& key, const std::string& group, const std::string& label, const std::string& unit,
                     double fallback) {
    Parameter& p = add(key, Parameter::Type::Number, group, label, unit);
    p.get = [key, fallback](const Scenario& s) {
      const auto it = s.controller.settings.find(key);
      return it == s.controller.settings.end() ? fallback : it->second;
    };
    p.set = [key](Scenario& s, double v) { s.controller.settings[key] = v; };
    return p;
  }

 private:
  Parameter& add(const std::string& key, Parameter::Type type, const std::string& group, const std::string& label,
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

inline Parameter& positive(Parameter& p) {
  p.min = 0;
  p.min_exclusive = true;
  return p;
}
inline Parameter& nonNegative(Parameter& p) {
  p.min = 0;
  return p;
}
inline Parameter& documented(Parameter& p, const std::string& text) {
  p.doc = text;
  return p;
}


}  // namespace spacearm
