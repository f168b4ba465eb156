#pragma once
/// The trajectory designer: the canvas over the reachable workspace, presets
/// (the paper's square, a circle), tools for waypoints and obstacles, the reference's own
/// parameters, tables of waypoints and obstacles, and a preview of the time law (speed and
/// acceleration along the reference against time). Every edit becomes one step of the
/// document's undo stack. Planned references are computed off the GUI thread.
#include <QFutureWatcher>
#include <QWidget>
#include <memory>
#include <spacearm/scenario.hpp>

class QCustomPlot;
class QLabel;
class QGroupBox;
class QTableWidget;
class QToolButton;

namespace spacearm::ui {

class DesignerCanvas;
class ParameterEditor;
class ScenarioDocument;

class TrajectoryDesigner : public QWidget {
  Q_OBJECT
 public:
  explicit TrajectoryDesigner(ScenarioDocument* doc, QWidget* parent = nullptr);
  ~TrajectoryDesigner() override;

  DesignerCanvas* canvas() const { return canvas_; }
  ParameterEditor* referenceEditor() const { return editor_; }
  QCustomPlot* timeLawPlot() const { return preview_; }

  /// Applies a preset: "paper_square" or "circle". An undoable edit.
  void applyPreset(const QString& name);
  /// A simulation that lasted exactly as long as its reference keeps doing so when the
  /// reference changes (the document calls this on every edit).
  static void followReferenceDuration(const Scenario& before, Scenario& after);

  /// True while a planned reference is being computed.
  bool isPlanning() const;

  struct PlanResult {
    std::shared_ptr<const Reference> reference;
    QString error;
  };

 Q_SIGNALS:
  /// A planned reference arrived (ok) or the planner refused the scenario.
  void planReady(bool ok);

 private:
  void onEdit(const Scenario& s, const QString& what);
  void syncFromDocument();
  void updatePreview();
  void updateTables();
  void startPlanning();
  void updateSummary();

  ScenarioDocument* doc_;
  DesignerCanvas* canvas_ = nullptr;
  ParameterEditor* editor_ = nullptr;
  QCustomPlot* preview_ = nullptr;
  QTableWidget* waypoints_ = nullptr;
  QGroupBox* wbox_ = nullptr;
  QTableWidget* obstacles_ = nullptr;
  QLabel* summary_ = nullptr;
  QToolButton* tool_buttons_[3] = {nullptr, nullptr, nullptr};
  bool updating_tables_ = false;
  QFutureWatcher<PlanResult> planner_;
  QString planned_for_;  ///< the scenario JSON the running plan is for
  QString plan_error_;
};

}  // namespace spacearm::ui
