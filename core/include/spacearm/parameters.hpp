#pragma once
/// The scenario's parameters, each declared once: key path, type, unit, range, default,
/// one line of documentation and where the value lives in a Scenario. The scenario
/// reader and writer, `--set`, the studio's parameter editor, the report's parameter table
/// and docs/scenario.md all come from these declarations.
#include <spacearm/scenario.hpp>

#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace spacearm {

struct Parameter {
  enum class Type { Number, Integer, Boolean, Choice };

  /// Key path in the scenario file, e.g. "controller.weights.torque_rate". A component of
  /// a 2-vector ends in ".x" or ".y" ("controller.weights.ee_position.x"); the file holds
  /// the vector as an array of two numbers.
  std::string key;
  Type type = Type::Number;
  std::string group;  ///< where the studio and the documentation list it, e.g. "NMPC"
  std::string label;  ///< short name for a person, e.g. "Horizon T"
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

  /// The key's last component in the file ("ee_position" for "...ee_position.x").
  std::string name() const;
  /// The object that holds the key ("controller.weights").
  std::string section() const;
  /// 0 or 1 for a 2-vector's component, else −1.
  int component() const;
  bool appliesTo(const Scenario& s) const { return !applies || applies(s); }
  /// An empty string when v is in range, else what was expected ("a positive number").
  std::string checkRange(double v) const;
  /// The range for a person: "> 0", "≥ 0", "1 … 500", "any".
  std::string rangeText() const;
  /// The value in s as the file writes it (a number, true/false or the choice).
  std::string valueText(const Scenario& s) const;
};

/// Every declared parameter, in the order of the documentation.
const std::vector<Parameter>& scenarioParameters();
/// The declaration of a key path (components of 2-vectors by ".x"/".y"), or nullptr.
const Parameter* findParameter(const std::string& key);
/// The reference page of the declared parameters (Markdown), as in docs/scenario.md.
std::string parametersMarkdown();

}  // namespace spacearm
