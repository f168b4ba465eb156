#pragma once
/// The trajectory designer: the canvas over the reachable workspace, presets
/// (the paper's square, a circle), tools for waypoints and obstacles, the reference's own
/// parameters, tables of waypoints and obstacles, and a preview of the time law (speed and
/// acceleration along the reference against time). Every edit becomes one step of the
/// document's undo stack. Planned references are computed off the GUI thread. A spatial
/// square, circle or polyline is drawn and edited in its plane (design_plane.hpp), with
/// waypoints placed on that plane.
#include <QFutureWatcher>
#include <QWidget>
#include <memory>
#include <optional>
#include <spacearm/scenario.hpp>
#include <spacearm/ui/design_plane.hpp>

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
  /// The plane a spatial reference is designed in (none for a planar scenario, or a
  /// spatial reference without a path in a plane).
  const std::optional<DesignPlane>& designPlane() const { return plane_; }

  struct PlanResult {
    std::shared_ptr<const Reference> reference;
    QString error;
  };

 Q_SIGNALS:
  /// A planned reference arrived (ok) or the planner refused the scenario.
  void planReady(bool ok);

 private:
  void onEdit(const Scenario& s, const QString& what);
  /// An edit of what the canvas and the tables show: for a spatial scenario, its planar
  /// stand-in, put back into the plane.
  void onShownEdit(const Scenario& shown, const QString& what);
  /// What the canvas and the tables show: the document's scenario, or its stand-in.
  Scenario shownScenario() const;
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
  std::optional<DesignPlane> plane_;
  QGroupBox* obox_ = nullptr;
};

}  // namespace spacearm::ui
