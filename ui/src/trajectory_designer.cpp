#include <qcustomplot.h>

#include <QButtonGroup>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLocale>
#include <QSplitter>
#include <QToolBar>
#include <QTableWidget>
#include <QToolButton>
#include <QUndoStack>
#include <QVBoxLayout>
#include <QtConcurrent/QtConcurrentRun>
#include <cmath>
#include <spacearm/dynamics.hpp>
#include <spacearm/spatial_simulation.hpp>
#include <spacearm/ui/designer_canvas.hpp>
#include <spacearm/ui/parameter_editor.hpp>
#include <spacearm/ui/scenario_document.hpp>
#include <spacearm/ui/theme.hpp>
#include <spacearm/ui/trajectory_designer.hpp>

namespace spacearm::ui {

namespace {

double referenceDuration(const Scenario& s) {
  if (s.reference.type == "planned") return -1;
  try {
    if (s.spatial) return makeSpatialReference(s)->duration();
    return makeReference(s)->duration();
  } catch (const std::exception&) {
    return -1;
  }
}

QToolButton* toolButton(const QString& icon, const QString& text, const QString& tip, QWidget* parent) {
  auto* b = new QToolButton(parent);
  b->setIcon(theme::icon(icon));
  b->setText(text);
  b->setToolTip(tip);
  b->setToolButtonStyle(Qt::ToolButtonTextBesideIcon);
  b->setAutoRaise(true);
  b->setIconSize(QSize(18, 18));
  return b;
}

}  // namespace

void TrajectoryDesigner::followReferenceDuration(const Scenario& before, Scenario& after) {
  const double old_ref = referenceDuration(before);
  if (old_ref <= 0 || std::abs(before.simulation.duration - old_ref) > 1e-9) return;
  if (std::abs(after.simulation.duration - before.simulation.duration) > 1e-12) return;  // set by hand
  const double new_ref = referenceDuration(after);
  if (new_ref > 0) after.simulation.duration = new_ref;
}

TrajectoryDesigner::TrajectoryDesigner(ScenarioDocument* doc, QWidget* parent) : QWidget(parent), doc_(doc) {
  canvas_ = new DesignerCanvas(this);
  canvas_->setObjectName(QStringLiteral("designerCanvas"));

  // Tools, in a tool bar: what does not fit a narrow window moves into its » menu.
  auto* tools = new QToolBar(this);
  tools->setObjectName(QStringLiteral("designerTools"));
  tools->setMovable(false);
  tools->setFloatable(false);
  auto* group = new QButtonGroup(this);
  const char* names[3] = {"select", "waypoint", "obstacle"};
  const QString texts[3] = {tr("Select"), tr("Waypoint"), tr("Obstacle")};
  const QString tips[3] = {tr("Select, drag and resize (S)"), tr("Click on the canvas to add waypoints (W)"),
                           tr("Click on the canvas to place obstacles (O)")};
  for (int i = 0; i < 3; ++i) {
    tool_buttons_[i] = toolButton(QString::fromLatin1(names[i]), texts[i], tips[i], this);
    tool_buttons_[i]->setCheckable(true);
    tool_buttons_[i]->setShortcut(QKeySequence(QString(QLatin1Char("SWO"[i]))));
    group->addButton(tool_buttons_[i], i);
    tools->addWidget(tool_buttons_[i]);
  }
  tool_buttons_[0]->setChecked(true);
  connect(group, &QButtonGroup::idClicked, this,
          [this](int id) { canvas_->setMode(static_cast<DesignerCanvas::Mode>(id)); });
  auto* del =
      toolButton(QStringLiteral("delete"), tr("Delete"), tr("Delete the selected waypoint or obstacle (Del)"), this);
  connect(del, &QToolButton::clicked, canvas_, &DesignerCanvas::deleteSelection);
  tools->addWidget(del);
  tools->addSeparator();
  auto* undo = toolButton(QStringLiteral("undo"), QString(), tr("Undo"), this);
  auto* redo = toolButton(QStringLiteral("redo"), QString(), tr("Redo"), this);
  undo->setToolButtonStyle(Qt::ToolButtonIconOnly);
  redo->setToolButtonStyle(Qt::ToolButtonIconOnly);
  connect(undo, &QToolButton::clicked, doc_->undoStack(), &QUndoStack::undo);
  connect(redo, &QToolButton::clicked, doc_->undoStack(), &QUndoStack::redo);
  connect(doc_->undoStack(), &QUndoStack::canUndoChanged, undo, &QToolButton::setEnabled);
  connect(doc_->undoStack(), &QUndoStack::canRedoChanged, redo, &QToolButton::setEnabled);
  undo->setEnabled(doc_->undoStack()->canUndo());
  redo->setEnabled(doc_->undoStack()->canRedo());
  tools->addWidget(undo);
  tools->addWidget(redo);
  auto* fit = toolButton(QStringLiteral("fit"), tr("Workspace"), tr("Fit the view to the reachable workspace"), this);
  connect(fit, &QToolButton::clicked, canvas_, &DesignerCanvas::fitView);
  tools->addWidget(fit);
  auto* zoom = toolButton(QStringLiteral("waypoint"), tr("Reference"), tr("Zoom onto the reference"), this);
  connect(zoom, &QToolButton::clicked, canvas_, &DesignerCanvas::fitReference);
  tools->addWidget(zoom);
  // The presets, after a separator (their tool tips say what they set).
  tools->addSeparator();
  auto* square =
      toolButton(QStringLiteral("square"), tr("Paper square"),
                 tr("Preset: the paper's 0.2 m square: \u2212x first, counter-clockwise, 5 s per side, 2 s hold"), this);
  auto* circle = toolButton(QStringLiteral("circle"), tr("Circle"),
                            tr("Preset: a 0.1 m circle through the start, 20 s per turn"), this);
  square->setObjectName(QStringLiteral("presetSquare"));
  circle->setObjectName(QStringLiteral("presetCircle"));
  connect(square, &QToolButton::clicked, this, [this] { applyPreset(QStringLiteral("paper_square")); });
  connect(circle, &QToolButton::clicked, this, [this] { applyPreset(QStringLiteral("circle")); });
  tools->addWidget(square);
  tools->addWidget(circle);

  // Time-law preview.
  preview_ = new QCustomPlot(this);
  preview_->setObjectName(QStringLiteral("timeLawPlot"));
  theme::stylePlot(preview_);
  preview_->setMinimumHeight(150);
  preview_->setMaximumHeight(200);
  preview_->xAxis->setLabel(tr("t [s]"));
  preview_->yAxis->setLabel(tr("speed [mm/s]"));
  preview_->yAxis2->setVisible(true);
  preview_->yAxis2->setLabel(tr("acc. [mm/s\u00b2]"));
  for (QCPAxis* a : {preview_->xAxis, preview_->yAxis, preview_->yAxis2}) {
    QFont f = preview_->font();
    f.setPointSizeF(8);
    a->setLabelFont(f);
  }
  preview_->yAxis2->setTickLabelColor(theme::text());
  preview_->yAxis2->setLabelColor(theme::text());
  preview_->yAxis2->setBasePen(QPen(theme::dimText()));
  preview_->yAxis2->setTickPen(QPen(theme::dimText()));
  preview_->yAxis2->setSubTickPen(QPen(theme::dimText()));
  auto* speed = preview_->addGraph();
  speed->setName(tr("speed |v|"));
  speed->setPen(QPen(theme::reference(), 1.8));
  speed->setBrush(QColor(0x7c, 0xfc, 0x8a, 30));
  auto* acc = preview_->addGraph(preview_->xAxis, preview_->yAxis2);
  acc->setName(tr("|a|"));
  acc->setPen(QPen(theme::warning(), 1.2));
  preview_->legend->setVisible(true);
  preview_->axisRect()->insetLayout()->setInsetAlignment(0, Qt::AlignTop | Qt::AlignRight);

  auto* left = new QWidget(this);
  auto* lv = new QVBoxLayout(left);
  lv->setContentsMargins(0, 0, 0, 0);
  lv->setSpacing(2);
  lv->addWidget(tools);
  lv->addWidget(canvas_, 1);
  auto* law_title = new QLabel(tr("Time law preview"), left);
  law_title->setStyleSheet(QStringLiteral("color: #8a94a6; padding-left: 6px;"));
  lv->addWidget(law_title);
  lv->addWidget(preview_);

  // Side panel: summary, the reference's parameters, waypoint and obstacle tables.
  summary_ = new QLabel(this);
  summary_->setObjectName(QStringLiteral("designerSummary"));
  summary_->setWordWrap(true);
  summary_->setTextFormat(Qt::RichText);
  summary_->setMargin(6);
  summary_->setStyleSheet(
      QStringLiteral("QLabel { background: #161b23; border: 1px solid #2a313d; border-radius: 3px; }"));
  editor_ = new ParameterEditor(doc_, ParameterEditor::Sections::Reference, this);

  waypoints_ = new QTableWidget(0, 2, this);
  waypoints_->setObjectName(QStringLiteral("waypointTable"));
  waypoints_->setHorizontalHeaderLabels({tr("x [m]"), tr("y [m]")});
  waypoints_->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  waypoints_->verticalHeader()->setDefaultSectionSize(22);
  obstacles_ = new QTableWidget(0, 3, this);
  obstacles_->setObjectName(QStringLiteral("obstacleTable"));
  obstacles_->setHorizontalHeaderLabels({tr("x [m]"), tr("y [m]"), tr("r [m]")});
  obstacles_->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  obstacles_->verticalHeader()->setDefaultSectionSize(22);
  auto cellEdited = [this](QTableWidget* table, int row, int col) {
    if (updating_tables_) return;
    bool ok = false;
    const double v = QLocale::c().toDouble(table->item(row, col)->text().trimmed(), &ok);
    Scenario s = shownScenario();
    QString what;
    if (!ok || !std::isfinite(v)) {
      updateTables();
      summary_->setText(
          tr("<span style='color:#ff6b6b'>\u201c%1\u201d is not a number.</span>").arg(table->item(row, col)->text()));
      return;
    }
    if (table == waypoints_ && row < int(s.reference.waypoints.size())) {
      s.reference.waypoints[row][col] = v;
      s.reference.segment_durations.clear();
      what = tr("Edit waypoint %1").arg(row + 1);
    } else if (table == obstacles_ && row < int(s.reference.planner.obstacles.size())) {
      Obstacle& o = s.reference.planner.obstacles[row];
      if (col < 2)
        o.centre[col] = v;
      else
        o.radius = v;
      what = tr("Edit obstacle %1").arg(row + 1);
    } else {
      return;
    }
    onShownEdit(s, what);
  };
  connect(waypoints_, &QTableWidget::cellChanged, this, [=](int r, int c) { cellEdited(waypoints_, r, c); });
  connect(obstacles_, &QTableWidget::cellChanged, this, [=](int r, int c) { cellEdited(obstacles_, r, c); });

  auto* side = new QWidget(this);
  auto* sv = new QVBoxLayout(side);
  sv->setContentsMargins(4, 4, 4, 4);
  sv->setSpacing(6);
  sv->addWidget(summary_);
  sv->addWidget(editor_, 3);
  wbox_ = new QGroupBox(tr("Waypoints (after the start)"), side);
  auto* wbox = wbox_;
  auto* wl = new QVBoxLayout(wbox);
  wl->setContentsMargins(4, 4, 4, 4);
  wl->addWidget(waypoints_);
  sv->addWidget(wbox, 2);
  auto* obox = new QGroupBox(tr("Obstacles (planner keep-out zones)"), side);
  obox_ = obox;
  auto* ol = new QVBoxLayout(obox);
  ol->setContentsMargins(4, 4, 4, 4);
  ol->addWidget(obstacles_);
  sv->addWidget(obox, 1);

  auto* split = new QSplitter(Qt::Horizontal, this);
  split->addWidget(left);
  split->addWidget(side);
  split->setStretchFactor(0, 1);
  split->setStretchFactor(1, 0);
  split->setSizes({900, 340});
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(split);

  connect(canvas_, &DesignerCanvas::editRequested, this, &TrajectoryDesigner::onShownEdit);
  connect(canvas_, &DesignerCanvas::referenceChanged, this, [this] {
    updatePreview();
    updateSummary();
  });
  connect(canvas_, &DesignerCanvas::selectionChanged, this, [this] {
    const auto sel = canvas_->selection();
    if (sel.kind == DesignerCanvas::ItemKind::Waypoint) waypoints_->selectRow(sel.index);
    if (sel.kind == DesignerCanvas::ItemKind::Obstacle) obstacles_->selectRow(sel.index);
  });
  connect(doc_, &ScenarioDocument::replaced, this, [this] { plane_.reset(); });
  connect(doc_, &ScenarioDocument::scenarioChanged, this, &TrajectoryDesigner::syncFromDocument);
  connect(&planner_, &QFutureWatcher<PlanResult>::finished, this, [this] {
    const PlanResult r = planner_.result();
    plan_error_ = r.error;
    if (planned_for_ == QString::fromStdString(scenarioToJson(doc_->scenario()))) {
      canvas_->setPlanning(false);
      canvas_->setPlannedReference(r.reference);
      updateSummary();
      Q_EMIT planReady(r.reference != nullptr);
    } else {
      startPlanning();  // the scenario moved on while planning
    }
  });
  syncFromDocument();
}

TrajectoryDesigner::~TrajectoryDesigner() { planner_.waitForFinished(); }

bool TrajectoryDesigner::isPlanning() const { return planner_.isRunning(); }

Scenario TrajectoryDesigner::shownScenario() const {
  const Scenario& s = doc_->scenario();
  if (plane_ && designsInPlane(s)) {
    try {
      return planarStandIn(s, *plane_);
    } catch (const std::exception&) {
    }
  }
  return s;
}

void TrajectoryDesigner::onShownEdit(const Scenario& shown, const QString& what) {
  if (plane_ && designsInPlane(doc_->scenario())) {
    try {
      onEdit(fromPlanarStandIn(doc_->scenario(), shown, *plane_), what);
    } catch (const std::exception& e) {
      canvas_->setScenario(shownScenario());
      summary_->setText(tr("<span style='color:#ff6b6b'>Not applied: %1</span>")
                            .arg(QString::fromStdString(e.what()).toHtmlEscaped()));
    }
    return;
  }
  onEdit(shown, what);
}

void TrajectoryDesigner::onEdit(const Scenario& s, const QString& what) {
  QString why;
  if (!doc_->apply(s, what, &why)) {
    canvas_->setScenario(shownScenario());  // back to the document's
    summary_->setText(tr("<span style='color:#ff6b6b'>Not applied: %1</span>").arg(why.toHtmlEscaped()));
  }
}

void TrajectoryDesigner::applyPreset(const QString& name) {
  Scenario s = doc_->scenario();
  const Scenario paper = paperScenario();
  if (s.spatial) {
    // In the reference's plane, from the initial end effector: the paper's square or the
    // circle, with the paper's timing and hold.
    ReferenceSpec& r = s.reference;
    const bool circle = name == QLatin1String("circle");
    r.type = circle ? "circle" : "square";
    r.side = paper.reference.side;
    r.side_duration = paper.reference.side_duration;
    r.hold = paper.reference.hold;
    r.radius = 0.1;
    r.period = 20.0;
    r.centre.reset();
    if (plane_) {
      r.first_axis = plane_->e1;
      r.second_axis = plane_->e2;
    }
    const double d = referenceDuration(s);
    if (d > 0) s.simulation.duration = d;
    onEdit(s, circle ? tr("Circle preset") : tr("Paper square preset"));
    return;
  }
  ReferenceSpec r = paper.reference;  // the paper's timing and hold
  r.planner = s.reference.planner;    // keep obstacles and planner settings
  r.start.reset();
  if (name == QLatin1String("circle")) {
    r.type = "circle";
    r.radius = 0.1;
    r.centre_deg = 180.0;
    r.period = 20.0;
    r.ccw = true;
  } else {
    r.type = "square";
  }
  s.reference = r;
  const double d = referenceDuration(s);
  if (d > 0) s.simulation.duration = d;
  onEdit(s, name == QLatin1String("circle") ? tr("Circle preset") : tr("Paper square preset"));
}

void TrajectoryDesigner::syncFromDocument() {
  const Scenario& s = doc_->scenario();
  const bool in_plane = designsInPlane(s);
  canvas_->setEnabled(!s.spatial || in_plane);
  tool_buttons_[2]->setEnabled(!s.spatial);  // a spatial scenario's keep-out spheres are set in its fields
  obox_->setVisible(!s.spatial);
  if (s.spatial) {
    if (!in_plane) {
      plane_.reset();
      summary_->setText(tr("A spatial %1 reference is set in its fields; the designer draws squares, circles and "
                           "polylines in their plane.")
                            .arg(QString::fromStdString(s.reference.type).toHtmlEscaped()));
      return;
    }
    try {
      // The plane: a square's or circle's own; a polyline's kept while it is edited (its
      // best fit would move with every waypoint), taken afresh for a document just opened.
      if (!plane_ || s.reference.type != "polyline") plane_ = designPlaneOf(s);
      canvas_->setScenario(planarStandIn(s, *plane_));
    } catch (const std::exception& e) {
      summary_->setText(
          tr("<span style='color:#ff6b6b'>%1</span>").arg(QString::fromStdString(e.what()).toHtmlEscaped()));
      return;
    }
    updateTables();
    updatePreview();
    updateSummary();
    return;
  }
  plane_.reset();
  canvas_->setScenario(s);
  updateTables();
  if (s.reference.type == "planned") startPlanning();
  updatePreview();
  updateSummary();
}

void TrajectoryDesigner::startPlanning() {
  const Scenario s = doc_->scenario();
  const QString key = QString::fromStdString(scenarioToJson(s));
  if (planner_.isRunning()) {
    canvas_->setPlanning(true);
    return;  // restarted with the newest scenario when the running plan ends
  }
  if (key == planned_for_ && canvas_->reference()) return;
  planned_for_ = key;
  canvas_->setPlanning(true);
  planner_.setFuture(QtConcurrent::run([s]() -> PlanResult {
    PlanResult r;
    try {
      r.reference = std::shared_ptr<const Reference>(makeReference(s));
    } catch (const std::exception& e) {
      r.error = QString::fromStdString(e.what());
    }
    return r;
  }));
}

void TrajectoryDesigner::updateTables() {
  updating_tables_ = true;
  const Scenario s = shownScenario();
  const bool spatial = doc_->scenario().spatial.has_value();
  waypoints_->setHorizontalHeaderLabels(spatial ? QStringList{tr("along e\u2081 [m]"), tr("along e\u2082 [m]")}
                                                : QStringList{tr("x [m]"), tr("y [m]")});
  const auto& w = s.reference.waypoints;
  waypoints_->setRowCount(int(w.size()));
  for (int i = 0; i < int(w.size()); ++i)
    for (int c = 0; c < 2; ++c) waypoints_->setItem(i, c, new QTableWidgetItem(QLocale::c().toString(w[i][c], 'f', 4)));
  wbox_->setVisible(s.reference.type == "polyline");
  const auto& o = s.reference.planner.obstacles;
  obstacles_->setRowCount(int(o.size()));
  for (int i = 0; i < int(o.size()); ++i) {
    obstacles_->setItem(i, 0, new QTableWidgetItem(QLocale::c().toString(o[i].centre.x(), 'f', 4)));
    obstacles_->setItem(i, 1, new QTableWidgetItem(QLocale::c().toString(o[i].centre.y(), 'f', 4)));
    obstacles_->setItem(i, 2, new QTableWidgetItem(QLocale::c().toString(o[i].radius, 'f', 4)));
  }
  updating_tables_ = false;
}

void TrajectoryDesigner::updatePreview() {
  const Reference* ref = canvas_->reference();
  QCPGraph* speed = preview_->graph(0);
  QCPGraph* acc = preview_->graph(1);
  speed->data()->clear();
  acc->data()->clear();
  preview_->clearItems();
  if (ref) {
    const double T = std::max(ref->duration(), 1e-3);
    const int n = 600;
    QVector<double> t(n + 1), v(n + 1), a(n + 1);
    double vmax = 1e-3, amax = 1e-3;
    for (int i = 0; i <= n; ++i) {
      t[i] = T * i / n;
      const ReferencePoint p = ref->at(t[i]);
      v[i] = p.has_ee ? p.v.norm() * 1000.0 : 0.0;
      a[i] = p.has_ee ? p.a.norm() * 1000.0 : 0.0;
      vmax = std::max(vmax, v[i]);
      amax = std::max(amax, a[i]);
    }
    speed->setData(t, v, true);
    acc->setData(t, a, true);
    preview_->xAxis->setRange(0, T);
    preview_->yAxis->setRange(0, vmax * 1.2);
    preview_->yAxis2->setRange(0, amax > 1e-2 ? amax * 1.2 : 1.0);
    for (double k : ref->keyTimes()) {
      auto* line = new QCPItemStraightLine(preview_);
      line->point1->setCoords(k, 0);
      line->point2->setCoords(k, 1);
      line->setPen(QPen(theme::grid().lighter(160), 1, Qt::DotLine));
    }
  }
  preview_->replot(QCustomPlot::rpQueuedReplot);
}

void TrajectoryDesigner::updateSummary() {
  const Scenario& s = canvas_->scenario();
  const Reference* ref = canvas_->reference();
  QStringList lines;
  lines << tr("<b>%1</b> reference").arg(QString::fromStdString(s.reference.type).toHtmlEscaped());
  if (plane_) {
    auto v = [](const Vector3d& p) {
      return QStringLiteral("(%1, %2, %3)").arg(p.x(), 0, 'f', 3).arg(p.y(), 0, 'f', 3).arg(p.z(), 0, 'f', 3);
    };
    lines << tr("In the plane through %1 m spanned by e\u2081 = %2 and e\u2082 = %3 (world frame); waypoints are "
                "placed on it")
                 .arg(v(plane_->origin), v(plane_->e1), v(plane_->e2));
  }
  if (ref) {
    const auto path = ref->path();
    double len = 0;
    for (size_t i = 1; i < path.size(); ++i) len += (path[i] - path[i - 1]).norm();
    lines << tr("Path %1 m in %2 s (sim. %3 s)")
                 .arg(len, 0, 'f', 3)
                 .arg(ref->duration(), 0, 'f', 2)
                 .arg(s.simulation.duration, 0, 'f', 2);
  }
  if (const auto& r = canvas_->reach())
    lines << tr("Reach about the CoM (%1, %2): %3 \u2013 %4 m")
                 .arg(r->centre.x(), 0, 'f', 3)
                 .arg(r->centre.y(), 0, 'f', 3)
                 .arg(r->r_min, 0, 'f', 3)
                 .arg(r->r_max, 0, 'f', 3);
  if (const auto& v = canvas_->violation())
    lines << tr("<span style='color:#ff6b6b'>Leaves the reach at t = %1 s, (%2, %3) m</span>")
                 .arg(v->t, 0, 'f', 2)
                 .arg(v->point.x(), 0, 'f', 3)
                 .arg(v->point.y(), 0, 'f', 3);
  else if (ref && canvas_->reach())
    lines << tr("<span style='color:#7cfc8a'>Inside the reachable set</span>");
  if (!canvas_->referenceError().isEmpty())
    lines << tr("<span style='color:#ff6b6b'>%1</span>").arg(canvas_->referenceError().toHtmlEscaped());
  if (s.reference.type == "planned" && !plan_error_.isEmpty())
    lines << tr("<span style='color:#ff6b6b'>Planner: %1</span>").arg(plan_error_.toHtmlEscaped());
  summary_->setText(lines.join(QStringLiteral("<br>")));
}

}  // namespace spacearm::ui
