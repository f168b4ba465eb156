#pragma once
/// The parameter editor: every number of the scenario with its unit and range,
/// grouped (satellite, links, plant mismatch, initial state, controller, simulation,
/// reference). An entry is checked when it is committed (Return or leaving the field):
/// first against its own range, then by the core's scenario reader; a refused value leaves
/// the scenario unchanged and the field marked, with a message saying what is wrong.
#include <QHash>
#include <QString>
#include <QStringList>
#include <QWidget>
#include <functional>
#include <spacearm/scenario.hpp>
#include <vector>

class QLabel;
class QTreeWidget;
class QTreeWidgetItem;

namespace spacearm::ui {

class ScenarioDocument;

/// One editable parameter: where it lives in the scenario, how it is shown and its range.
struct ParamSpec {
  enum class Kind { Real, Integer, Choice, Flag };
  /// Key path as in the scenario file, e.g. "controller.horizon"; array elements by index
  /// ("system.torque_limit.0") or, for a 2-vector, by component ("...ee_position.x").
  QString key;
  QString group;  ///< tree group, e.g. "Controller · NMPC"
  QString label;
  QString unit;
  Kind kind = Kind::Real;
  double min = 0, max = 1e9;
  bool min_exclusive = false;  ///< value must be > min (not ≥)
  QStringList choices;         ///< for Choice: values as stored in the file
  QStringList choice_labels;   ///< for Choice: what the user reads
  QString help;
  std::function<double(const Scenario&)> get;
  std::function<void(Scenario&, double)> set;
  std::function<QString(const Scenario&)> get_text;         ///< Choice
  std::function<void(Scenario&, const QString&)> set_text;  ///< Choice
};

class ParameterEditor : public QWidget {
  Q_OBJECT
 public:
  enum class Sections { Model, Reference };

  ParameterEditor(ScenarioDocument* doc, Sections sections, QWidget* parent = nullptr);

  /// The editing widget of a key path (QLineEdit, QComboBox or QCheckBox), or nullptr.
  QWidget* field(const QString& key) const;
  /// Commits `text` to the parameter as if typed and confirmed; returns true if the
  /// scenario accepted it.
  bool commit(const QString& key, const QString& text);
  /// The message shown for the last refused value (empty after an accepted one).
  QString message() const { return message_; }
  /// What a field's value implies, shown in a line under it (empty if nothing): under the
  /// control period, the period the controller really runs at (an MSAC or PD period of
  /// its own overrides it); under the NMPC's horizon and intervals, T/N.
  QString derivedNote(const QString& key) const;
  static QHash<QString, QString> derivedNotes(const Scenario& s);
  /// The key paths of every field, in the order shown (the scenario file's keys, plus
  /// "simulation.delay_seconds": the seconds of a fixed simulation.delay).
  QStringList keys() const;
  /// Unfolds the field's group and scrolls the field into view; false for an unknown key.
  bool showField(const QString& key);

  /// The parameter list for a scenario (its number of links decides the rows).
  static std::vector<ParamSpec> specs(const Scenario& s, Sections sections);
  /// Checks a typed value against the parameter's kind and range; empty if acceptable.
  static QString checkValue(const ParamSpec& spec, const QString& text, double* value);

 Q_SIGNALS:
  /// A value was refused (the message says why).
  void refused(const QString& key, const QString& message);
  void accepted(const QString& key);

 private:
  /// Switched to the optimal planner with no target yet: a reachable one near the arm.
  static void proposePlannerTarget(Scenario& s);
  void rebuild();
  void refresh();
  void updateDerivedNotes();
  /// Shows the scenario's value in the parameter's field (and clears its mark).
  void showValue(const ParamSpec& p);
  void showValue(const QString& key);
  QString structureKey(const Scenario& s) const;
  void showMessage(const QString& text, bool error);
  void setInvalid(QWidget* w, bool invalid);
  const ParamSpec* spec(const QString& key) const;

  ScenarioDocument* doc_;
  Sections sections_;
  QTreeWidget* tree_ = nullptr;
  QLabel* message_label_ = nullptr;
  std::vector<ParamSpec> specs_;
  QHash<QString, QWidget*> fields_;
  QHash<QString, QTreeWidgetItem*> items_;
  QHash<QString, QTreeWidgetItem*> notes_;  ///< derived notes, under their field
  QHash<QString, QTreeWidgetItem*> groups_;
  QString structure_;
  QString message_;
  std::string controller_type_;
  bool refreshing_ = false;
};

}  // namespace spacearm::ui
