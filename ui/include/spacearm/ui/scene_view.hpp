#pragma once
/// The scene view: the satellite (body and panels) and the arm as they move, with the
/// end-effector trace, the reference, the NMPC's prediction, obstacles and the reachable
/// annulus. Frames are drawn by the same off-screen renderer as the CLI's snapshots and the
/// reports (spacearm::render, OSMesa) and shown as a QImage; without an OpenGL context the
/// view paints the same drawing with QPainter. A spatial system is drawn in 3-D by that
/// renderer, seen by an orbit camera the mouse turns (drag), moves (right or middle drag)
/// and brings closer (wheel); a double click frames the end effector's path, another the
/// whole system.
#include <QImage>
#include <QString>
#include <QThread>
#include <QTimer>
#include <QTransform>
#include <QWidget>
#include <algorithm>
#include <memory>
#include <optional>
#include <spacearm/dynamics.hpp>
#include <spacearm/reach.hpp>
#include <spacearm/render/drawing.hpp>
#include <spacearm/render/scene3d.hpp>
#include <spacearm/scenario.hpp>
#include <vector>

class QPainter;

namespace spacearm::ui {

/// Paints a drawing of the scene (the shapes every view draws, render/drawing.hpp).
void paintDrawing(QPainter& p, const render::Drawing& drawing);
/// The satellite and the arm in configuration q as every view draws them, through `to_px`
/// (metres to pixels, y up, no rotation) on a canvas of `size` (the trajectory designer).
void paintSystem(QPainter& p, const QTransform& to_px, const QSize& size, const SystemParams& sys, const VectorXd& q,
                 double alpha = 1.0);
/// The radius about the satellite's centre that holds its body and panels [m].
double satelliteRadius(const SystemParams& sys);

class SceneView : public QWidget {
  Q_OBJECT
 public:
  explicit SceneView(QWidget* parent = nullptr);
  ~SceneView() override;

  /// A new scene: the system, its initial configuration, the reference and obstacles.
  /// Frames the view on them.
  void setScene(const Scenario& s, const std::vector<Vector2d>& reference_path);
  /// A spatial scenario's scene (s.spatial): the reference path in the world frame. Frames
  /// the whole system.
  void setSpatialScene(const Scenario& s, const std::vector<Vector3d>& reference_path);
  /// Whether the scene shown is a spatial system's (in 3-D).
  bool isSpatial() const { return spatial_.has_value(); }
  void setConfiguration(const VectorXd& q, double t);
  /// The configuration shown and its time.
  const VectorXd& configuration() const { return q_; }
  double time() const { return t_; }
  void setPredicted(std::vector<Vector2d> predicted);
  void appendTrace(int lane, const std::vector<Vector2d>& points);
  /// A spatial run's end-effector points (world frame), thinned as appendTrace's.
  void appendSpatialTrace(int lane, const std::vector<Vector3d>& points);
  const std::vector<Vector3d>& spatialTrace(int lane) const { return trace3_[std::clamp(lane, 0, 1)]; }
  /// A spatial NMPC's predicted end-effector path (world frame).
  void setSpatialPredicted(std::vector<Vector3d> predicted);
  const std::vector<Vector3d>& spatialPredicted() const { return predicted3_; }
  /// The 3-D camera (a spatial scene's).
  const render::OrbitView& orbitView() const { return orbit_; }
  void setOrbitView(const render::OrbitView& view);
  /// Aims the 3-D camera at the end effector's path (the reference and the traces) and
  /// brings it close enough that the path fills most of the view; or at the whole system.
  void framePath();
  void frameWhole();
  void clearTraces();
  void setLaneLabels(const QString& lane0, const QString& lane1);
  /// Shows or hides a lane's trace (and its label).
  void setTraceVisible(int lane, bool visible);
  /// A lane's trace as drawn (empty while hidden): the end effector's path, thinned to
  /// points a fraction of a millimetre apart, and its newest point.
  const std::vector<Vector2d>& trace(int lane) const { return shownTrace(lane); }

  /// True when frames come from the shared OSMesa renderer.
  bool usesRenderer() const;
  /// The last frame drawn (for tests and screenshots).
  QImage frame() const { return frame_; }
  double lastRenderMs() const { return render_ms_; }

 protected:
  void paintEvent(QPaintEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void mouseDoubleClickEvent(QMouseEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;
  QSize sizeHint() const override { return {520, 420}; }

 private:
  void scheduleRender();
  void renderNow();
  void refit();
  void paintInset(QPainter& p);
  render::SceneContent content() const;
  render::SpatialSceneContent spatialContent() const;
  render::View view() const;
  QTransform worldToPixels(const QSize& size) const;

  void onFrame(const QImage& image, double ms);
  void onRenderFailed(const QString& why);

  QThread* render_thread_ = nullptr;
  QObject* render_worker_ = nullptr;
  bool render_busy_ = false, render_pending_ = false;
  SystemParams system_;
  VectorXd q_;
  double t_ = 0;
  std::vector<Vector2d> reference_, predicted_, trace_[2];
  std::vector<Obstacle> obstacles_;
  std::optional<Reach> reach_;
  QString labels_[2];
  bool trace_visible_[2] = {true, true};
  bool trace_provisional_[2] = {false, false};  ///< whether a trace's last point is only the newest
  /// A lane's trace as drawn: empty while hidden.
  const std::vector<Vector2d>& shownTrace(int lane) const;
  Vector2d view_centre_ = Vector2d(0.6, 0.2);
  double view_width_ = 3.0;
  double fit_w_ = 3.0, fit_h_ = 2.0;  ///< what must stay in view [m]
  QImage frame_;
  QTimer render_timer_;
  double render_ms_ = 0;
  bool renderer_failed_ = false;
  int inset_corner_ = -1;  ///< where the close-up goes (chosen per scene)
  QSize inset_size_;
  // A spatial scene's: the system, the paths in the world frame, the camera, the mouse.
  std::optional<SpatialSystem> spatial_;
  std::vector<Vector3d> reference3_, trace3_[2], predicted3_;
  bool trace3_provisional_[2] = {false, false};
  std::vector<SphereObstacle> spheres_;
  render::OrbitView orbit_;
  bool framed_on_path_ = false;
  double close_link_radius_ = 0;  ///< the links' radius while framed on the path [m]
  QPoint drag_from_;
  Qt::MouseButton drag_button_ = Qt::NoButton;
  QString render_error_;
};

}  // namespace spacearm::ui
