#pragma once
/// The scenario being edited: its file, its unsaved state and its undo history. Every
/// change (parameter editor, trajectory designer, presets) goes through apply(), which
/// checks the new scenario with the core's own reader before accepting it, so the
/// document always holds a valid scenario.
#include <QObject>
#include <QString>
#include <QStringList>
#include <QUndoStack>
#include <functional>
#include <spacearm/scenario.hpp>

namespace spacearm::ui {

class ScenarioDocument : public QObject {
  Q_OBJECT
 public:
  explicit ScenarioDocument(QObject* parent = nullptr);

  const Scenario& scenario() const { return scenario_; }
  /// The scenario as last opened, reset or saved: what a run's name says it differs from.
  const Scenario& baseline() const { return baseline_; }
  QString filePath() const { return path_; }
  /// File name for titles; the scenario's name while it has no file.
  QString displayName() const;
  bool isModified() const { return !undo_.isClean(); }
  QUndoStack* undoStack() { return &undo_; }

  /// Returns an empty string if the scenario is acceptable, else what is wrong (the core's
  /// message, naming the key path).
  static QString validate(const Scenario& s);

  /// Replaces the scenario as one undoable step named `what`. Refuses an invalid scenario
  /// (returns false and the reason in *error); the document is then unchanged.
  bool apply(const Scenario& s, const QString& what, QString* error = nullptr);
  /// Replaces scenario and history (new document, opened file); not undoable.
  void reset(const Scenario& s, const QString& path = {});

  /// A rule applied to every edit before it is checked (e.g. keep the simulation as long as
  /// its reference): gets the scenario before and the one proposed.
  using Normalizer = std::function<void(const Scenario& before, Scenario& after)>;
  void setNormalizer(Normalizer n) { normalizer_ = std::move(n); }

  /// Opens a scenario file; on failure returns false with the reason and keeps the document.
  bool open(const QString& path, QString* error = nullptr, const std::vector<std::string>& overrides = {});
  /// Saves atomically to `path` (the current file if empty) and marks the document clean.
  bool save(const QString& path = {}, QString* error = nullptr);

 Q_SIGNALS:
  /// Any change of the scenario (edit, undo, redo, open, reset).
  void scenarioChanged();
  /// An edit, undo or redo (not an open or reset): what live tuning reacts to.
  void edited();
  /// Another scenario replaces the document's (an open, new or reset), just before the
  /// scenarioChanged that shows it.
  void replaced();
  void modifiedChanged(bool modified);
  void filePathChanged(const QString& path);

 private:
  friend class SetScenarioCommand;
  void set(const Scenario& s, bool edit);

  Scenario scenario_;
  Scenario baseline_;
  QString path_;
  QUndoStack undo_;
  Normalizer normalizer_;
};

/// The scenario shipped with the product as the paper's (the file if found, else built in code).
Scenario defaultScenario(QString* path = nullptr);
/// The folders of the scenarios shipped with the product that exist here (canonical paths).
QStringList shippedScenarioFolders();
/// Whether `path` lies in a folder of shipped scenarios (not the user's to overwrite).
bool isShippedScenario(const QString& path);

}  // namespace spacearm::ui
