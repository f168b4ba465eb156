#pragma once
/// The scenario's parameters, each declared once: key path, type, unit, range, default,
/// one line of documentation and where the value lives in a Scenario. The scenario
/// reader and writer, `--set`, the studio's parameter editor, the report's parameter table
/// and docs/scenario.md all come from these declarations.
///
/// A declaration whose key holds "*" is a template for an array's entries, one per joint
/// (say): "system.links.*.mass" for a field of each object of an array, and
/// "system.torque_limit.*" for an array of numbers. entry(i) gives entry i's own
/// declaration ("system.links.1.mass"), and parametersOf(s) every entry a scenario has.
#include <spacearm/scenario.hpp>

#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace spacearm {

struct Parameter {
  enum class Type { Number, Integer, Boolean, Choice };

  /// Key path in the scenario file, e.g. "controller.weights.torque_rate". A component of
  /// a fixed-size vector ends in ".x", ".y" or its index ("controller.weights.ee_position.x",
  /// "initial_state.base.2"); the file holds the vector as an array of numbers, each
  /// component declared on its own. "*" stands for an array's index (see above).
  std::string key;
  Type type = Type::Number;
  std::string group;  ///< where the studio and the documentation list it, e.g. "NMPC"; "{i}" is the entry's number
  std::string label;  ///< short name for a person, e.g. "Horizon T"; "{i}" is the entry's number
  std::string unit;   ///< SI, empty for dimensionless
  std::string doc;    ///< one line
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;        ///< the value must be > min (not ≥)
  std::vector<std::string> choices;  ///< Choice: the values as in the file
  std::vector<std::string> choice_labels;  ///< Choice: what a person reads
  /// Whether the key belongs in this scenario (e.g. the NMPC's horizon only with
  /// controller.type "nmpc"); a key that does not apply is an unknown key in the file.
  std::function<bool(const Scenario&)> applies;
  std::function<double(const Scenario&)> get;  ///< Number, Integer, Boolean (0 or 1)
  std::function<void(Scenario&, double)> set;
  std::function<std::string(const Scenario&)> get_text;  ///< Choice
  std::function<void(Scenario&, const std::string&)> set_text;
  /// The file must give the value (a link's mass, say): there is no default.
  bool required = false;
  /// The default in words where it is not one value of the default scenario ("l/2").
  std::string default_text;
  /// An array of numbers (a key ending in ".*") that one number also fills ("torque_limit": 50).
  bool fills = false;
  /// Templates: the entries s has (its joints, say); whether s holds the array at all (an
  /// optional one, e.g. a noise vector, may be absent; null: always); entry i's value.
  std::function<int(const Scenario&)> entries;
  std::function<bool(const Scenario&)> present;
  std::function<double(const Scenario&, int)> get_at;
  std::function<void(Scenario&, int, double)> set_at;

  /// Whether the key stands for an array's entries ("*" in it).
  bool isTemplate() const { return key.find('*') != std::string::npos; }
  /// Whether the key is an array of numbers, one per entry ("system.torque_limit.*").
  bool isArray() const { return key.size() > 2 && key.compare(key.size() - 2, 2, ".*") == 0; }
  /// Entry i of a template: the index in the key, its number (i + 1) in the label and the
  /// group, get and set bound to it.
  Parameter entry(int i) const;
  /// Whether s holds the value (an optional array may be absent).
  bool presentIn(const Scenario& s) const { return !present || present(s); }

  /// The key's last component in the file ("ee_position" for "...ee_position.x",
  /// "torque_limit" for "system.torque_limit.*").
  std::string name() const;
  /// The object that holds the key ("controller.weights", "system.links.*").
  std::string section() const;
  /// The index of a vector's component (".x" 0, ".y" 1, ".2" 2, an array's entry its
  /// index), else −1.
  int component() const;
  bool appliesTo(const Scenario& s) const { return !applies || applies(s); }
  /// An empty string when v is in range, else what was expected ("a positive number").
  std::string checkRange(double v) const;
  /// The range for a person: "> 0", "≥ 0", "1 … 500", "any".
  std::string rangeText() const;
  /// The value in s as the file writes it (a number, true/false or the choice).
  std::string valueText(const Scenario& s) const;
};

/// Every declared parameter (templates as such), in the order of the documentation.
const std::vector<Parameter>& scenarioParameters();
/// The declaration of a key path as declared (templates by "*"), or nullptr. A key that
/// the two dimensions declare each in their own way (initial_state.base.2: the planar
/// attitude Θ_s, the spatial z) gives the planar declaration; findParameter(s, key) the
/// one that applies to s.
const Parameter* findParameter(const std::string& key);
/// The parameters that apply to s, each array entry its own ("system.links.1.mass"), in
/// the order of the declarations; a template's entries index by index ("Link 1"'s
/// fields, then "Link 2"'s) when consecutive templates share their group.
std::vector<Parameter> parametersOf(const Scenario& s);
/// The parameter of a key path in s (an array's entries by index), if it applies to s.
std::optional<Parameter> findParameter(const Scenario& s, const std::string& key);
/// A declared parameter whose value differs between two scenarios.
struct ParameterChange {
  std::string key, label, unit;
  std::string from, to;  ///< as the file writes them; "—" where the parameter does not apply
};
/// The declared parameters (array entries each their own) whose values differ from `base`
/// to `s`, in the order of the declarations.
std::vector<ParameterChange> parameterChanges(const Scenario& base, const Scenario& s);
/// The changes in a few words for a run's name, "horizon 2 s, intervals 40": the key without
/// its section, the new value and its unit, at most `most` of them (then "…"); the
/// controller's type and Jacobian, and the settings that came or went with them, are left
/// out, since the controller's name says them.
std::string changesSummary(const std::vector<ParameterChange>& changes, int most = 3);

/// The reference page of the declared parameters (Markdown), as in docs/scenario.md.
std::string parametersMarkdown();

}  // namespace spacearm
