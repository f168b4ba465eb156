#pragma once
/// The trajectory designer's canvas: the inertial plane around the manipulator, with the
/// reachable annulus (the free-floating system's reach about its fixed centre of mass),
/// the satellite and arm at the initial state, the reference path with one tick per second
/// (so the time law shows as tick spacing), waypoints and obstacles. Waypoints are added
/// by clicking, dragged, and deleted; obstacles likewise, and resized by dragging their rim.
/// Edits are reported as whole scenarios through editRequested (the designer turns each
/// into one undoable step); a drag is one edit, reported when the button is released.
#include <QPointF>
#include <QString>
#include <QWidget>
#include <memory>
#include <optional>
#include <spacearm/reach.hpp>
#include <spacearm/scenario.hpp>
#include <vector>

namespace spacearm::ui {

class DesignerCanvas : public QWidget {
  Q_OBJECT
 public:
  enum class Mode { Select, AddWaypoint, AddObstacle };
  enum class ItemKind { None, Waypoint, Obstacle, ObstacleRim, Target };
  struct Hit {
    ItemKind kind = ItemKind::None;
    int index = -1;
  };

  explicit DesignerCanvas(QWidget* parent = nullptr);
  ~DesignerCanvas() override;

  /// Shows a scenario (the designer's document). Keeps the view unless asked to refit.
  void setScenario(const Scenario& s);
  /// A reference built elsewhere (e.g. a planned one computed off the GUI thread).
  void setPlannedReference(std::shared_ptr<const Reference> ref);
  void setPlanning(bool busy);
  const Scenario& scenario() const { return shown_; }

  void setMode(Mode m);
  Mode mode() const { return mode_; }
  Hit selection() const { return selected_; }
  /// Deletes the selected waypoint or obstacle (an edit).
  void deleteSelection();
  /// Frames the reachable set, the satellite and the reference (the view follows the
  /// widget's size until the user zooms or pans).
  void fitView();
  /// Zooms onto the reference, its waypoints and obstacles.
  void fitReference();

  /// Pixel position of a point of the plane, and back (for tests and tools).
  QPointF toScreen(const Vector2d& p) const;
  Vector2d toWorld(const QPointF& p) const;

  /// The reach and the reference as last computed, and the first reach violation.
  const std::optional<Reach>& reach() const { return reach_; }
  const Reference* reference() const { return reference_.get(); }
  const std::optional<ReachViolation>& violation() const { return violation_; }
  QString referenceError() const { return reference_error_; }

  /// A grid line of the plane and its label.
  struct GridTick {
    double value;
    QString label;
  };
  /// The grid lines every `step` from lo to hi, labelled with their value rounded to the step.
  static std::vector<GridTick> gridTicks(double lo, double hi, double step);
  /// The grid's step for the current zoom (1, 2 or 5 times a power of ten, about 70 px).
  double gridStep() const;
  /// A grid label as drawn: its text and the box it takes on the canvas.
  struct GridLabel {
    QString text;
    QRectF box;
    bool x_axis;  ///< along the bottom edge (x values), else the left edge (y values)
  };
  /// The grid's labels for the current view: x values along the bottom, y values along the
  /// left edge, none overlapping another (at the bottom-left corner the x row wins).
  std::vector<GridLabel> gridLabels() const;

  /// Converts a preset reference (square, circle, …) of `s` into a polyline through the
  /// same corners, so waypoints can be edited; returns false if it is one already.
  static bool toPolyline(Scenario& s);

 Q_SIGNALS:
  void editRequested(const spacearm::Scenario& s, const QString& what);
  void selectionChanged();
  /// The reference shown changed (a new scenario, or a drag in progress).
  void referenceChanged();
  void cursorMoved(double x, double y);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void mouseDoubleClickEvent(QMouseEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;
  void keyPressEvent(QKeyEvent* event) override;
  void contextMenuEvent(QContextMenuEvent* event) override;
  QSize sizeHint() const override { return {640, 480}; }

 private:
  Hit hitTest(const QPointF& pos) const;
  void rebuildReference(const Scenario& s);
  void addWaypointAt(const Vector2d& p);
  void addObstacleAt(const Vector2d& p);
  void select(Hit h);
  double pixelsPerMetre() const { return scale_; }

  Scenario shown_;      ///< the scenario drawn (the document's, or a drag in progress)
  Scenario committed_;  ///< the document's scenario
  std::shared_ptr<const Reference> reference_;
  std::shared_ptr<const Reference> planned_;
  std::optional<Reach> reach_;
  std::optional<ReachViolation> violation_;
  QString reference_error_;
  Mode mode_ = Mode::Select;
  Hit selected_, hover_;
  bool dragging_ = false, moved_ = false, panning_ = false, planning_ = false;
  QPointF press_pos_, last_pos_;
  Vector2d grab_offset_ = Vector2d::Zero();
  Vector2d centre_ = Vector2d(0.6, 0.2);
  double scale_ = 200;      ///< pixels per metre
  bool user_view_ = false;  ///< zoomed or panned by the user: keep it
};

}  // namespace spacearm::ui
