#include <spacearm/ui/study_panel.hpp>

#include <qcustomplot.h>

#include <QComboBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSpinBox>
#include <QStackedWidget>
#include <QVBoxLayout>
#include <spacearm/parameters.hpp>

#include <algorithm>
#include <cmath>

namespace spacearm::ui {

namespace {
constexpr int kBins = 20;

QString keyLabel(const Parameter& p) {
  return QString::fromStdString(p.label + (p.unit.empty() ? "" : " [" + p.unit + "]") + "  (" + p.key + ")");
}
}  // namespace

StudyPanel::StudyPanel(QWidget* parent) : QWidget(parent) {
  auto* outer = new QVBoxLayout(this);
  outer->setContentsMargins(6, 6, 6, 6);
  auto* top = new QHBoxLayout;
  mode_box_ = new QComboBox(this);
  mode_box_->setObjectName(QStringLiteral("studyMode"));
  mode_box_->addItem(tr("Grid over two parameters"));
  mode_box_->addItem(tr("Monte Carlo (the scenario's uncertainty)"));
  top->addWidget(mode_box_);
  top->addWidget(new QLabel(tr("Show"), this));
  metric_ = new QComboBox(this);
  metric_->setObjectName(QStringLiteral("studyMetric"));
  top->addWidget(metric_, 1);
  run_ = new QPushButton(tr("Run study"), this);
  run_->setObjectName(QStringLiteral("studyRun"));
  stop_ = new QPushButton(tr("Stop"), this);
  stop_->setEnabled(false);
  top->addWidget(run_);
  top->addWidget(stop_);
  outer->addLayout(top);

  setup_ = new QStackedWidget(this);
  auto* grid = new QWidget(setup_);
  auto* gf = new QFormLayout(grid);
  gf->setContentsMargins(0, 0, 0, 0);
  for (int a = 0; a < 2; ++a) {
    auto* row = new QHBoxLayout;
    axes_[a].key = new QComboBox(grid);
    axes_[a].key->setObjectName(a == 0 ? QStringLiteral("studyKeyX") : QStringLiteral("studyKeyY"));
    axes_[a].values = new QLineEdit(grid);
    axes_[a].values->setPlaceholderText(tr("values, e.g. 0.5,1,2"));
    row->addWidget(axes_[a].key, 2);
    row->addWidget(axes_[a].values, 1);
    gf->addRow(a == 0 ? tr("Horizontal axis") : tr("Vertical axis"), row);
  }
  setup_->addWidget(grid);
  auto* mc = new QWidget(setup_);
  auto* mf = new QHBoxLayout(mc);
  mf->setContentsMargins(0, 0, 0, 0);
  runs_ = new QSpinBox(mc);
  runs_->setRange(1, 100000);
  runs_->setValue(100);
  seed_ = new QSpinBox(mc);
  seed_->setRange(0, 1 << 30);
  seed_->setValue(1);
  mf->addWidget(new QLabel(tr("Runs"), mc));
  mf->addWidget(runs_);
  mf->addWidget(new QLabel(tr("Seed"), mc));
  mf->addWidget(seed_);
  mf->addStretch(1);
  setup_->addWidget(mc);
  outer->addWidget(setup_);

  auto* prog = new QHBoxLayout;
  progress_ = new QProgressBar(this);
  progress_->setRange(0, 1);
  progress_->setValue(0);
  status_ = new QLabel(tr("No study yet"), this);
  status_->setObjectName(QStringLiteral("studyStatus"));
  prog->addWidget(progress_, 1);
  prog->addWidget(status_, 2);
  outer->addLayout(prog);

  plot_ = new QCustomPlot(this);
  plot_->setObjectName(QStringLiteral("studyPlot"));
  plot_->setMinimumHeight(40);  // the dock shares the bottom area: keep the window small
  map_ = new QCPColorMap(plot_->xAxis, plot_->yAxis);
  scale_ = new QCPColorScale(plot_);
  plot_->plotLayout()->addElement(0, 1, scale_);
  map_->setColorScale(scale_);
  QCPColorGradient gradient(QCPColorGradient::gpThermal);
  gradient.setNanHandling(QCPColorGradient::nhTransparent);
  map_->setGradient(gradient);
  map_->setInterpolate(false);
  bars_ = new QCPBars(plot_->xAxis, plot_->yAxis);
  bars_->setPen(QPen(QColor(0x1F, 0x77, 0xB4)));
  bars_->setBrush(QColor(0x1F, 0x77, 0xB4, 110));
  outer->addWidget(plot_, 1);

  connect(mode_box_, qOverload<int>(&QComboBox::currentIndexChanged), this,
          [this](int i) { setMode(i == 0 ? Mode::Grid : Mode::MonteCarlo); });
  connect(metric_, qOverload<int>(&QComboBox::currentIndexChanged), this, [this] { redraw(); });
  connect(run_, &QPushButton::clicked, this, [this] {
    QString error;
    if (!start(&error)) status_->setText(error);
  });
  connect(stop_, &QPushButton::clicked, this, &StudyPanel::stop);
  connect(plot_, &QCustomPlot::mousePress, this, &StudyPanel::onPlotClick);
  setMode(Mode::Grid);
}

StudyPanel::~StudyPanel() {
  cancel_ = true;
  if (thread_ && thread_->joinable()) thread_->join();
}

void StudyPanel::setScenario(const Scenario& s) {
  base_ = s;
  // The numeric keys this scenario has, keeping the current choices where they still apply.
  for (int a = 0; a < 2; ++a) {
    QComboBox* box = axes_[a].key;
    const QString current = box->currentData().toString();
    box->blockSignals(true);
    box->clear();
    for (const Parameter& p : parametersOf(s)) {
      // A sweep sets its key by --set, which reaches an array's entries by index but not
      // a vector's ".x".
      const char last = p.key.back();
      if (p.component() >= 0 && !(last >= '0' && last <= '9')) continue;
      if (p.type != Parameter::Type::Number && p.type != Parameter::Type::Integer) continue;
      box->addItem(keyLabel(p), QString::fromStdString(p.key));
    }
    int i = box->findData(current);
    if (i < 0) i = std::min(a, box->count() - 1);
    box->setCurrentIndex(i);
    box->blockSignals(false);
  }
  const QString metric = metric_->currentData().toString();
  metric_->blockSignals(true);
  metric_->clear();
  for (const MetricName& m : metricNames(s.joints()))
    metric_->addItem(QString::fromStdString(m.heading), QString::fromStdString(m.csv));
  const int mi = metric_->findData(metric.isEmpty() ? QStringLiteral("rms_error_mm") : metric);
  metric_->setCurrentIndex(std::max(0, mi));
  metric_->blockSignals(false);
}

void StudyPanel::setMode(Mode m) {
  mode_ = m;
  mode_box_->blockSignals(true);
  mode_box_->setCurrentIndex(m == Mode::Grid ? 0 : 1);
  mode_box_->blockSignals(false);
  setup_->setCurrentIndex(m == Mode::Grid ? 0 : 1);
}

void StudyPanel::setAxis(int axis, const QString& key, const QString& values) {
  QComboBox* box = axes_[axis].key;
  box->setCurrentIndex(box->findData(key));
  axes_[axis].values->setText(values);
}

void StudyPanel::setMonteCarlo(int runs, int seed) {
  runs_->setValue(runs);
  seed_->setValue(seed);
}

void StudyPanel::setMetric(const QString& csv_name) { metric_->setCurrentIndex(metric_->findData(csv_name)); }

bool StudyPanel::start(QString* error) {
  auto fail = [&](const QString& why) {
    if (error) *error = why;
    return false;
  };
  if (running_) return fail(tr("A study is running"));
  std::vector<std::vector<std::string>> overrides;
  try {
    if (mode_ == Mode::Grid) {
      for (int a = 0; a < 2; ++a) {
        const QString key = axes_[a].key->currentData().toString();
        if (key.isEmpty()) return fail(tr("Choose a parameter for each axis"));
        const SweepAxis ax = parseSweepAxis((key + QLatin1Char('=') + axes_[a].values->text().trimmed()).toStdString());
        axis_keys_[a] = ax.key;
        axis_values_[a] = ax.values;
      }
      if (axis_keys_[0] == axis_keys_[1]) return fail(tr("The two axes need different parameters"));
      for (const auto& vy : axis_values_[1])
        for (const auto& vx : axis_values_[0]) overrides.push_back({axis_keys_[0] + "=" + vx, axis_keys_[1] + "=" + vy});
    } else {
      if (!base_.uncertainty.any())
        return fail(tr("The scenario has no \"uncertainty\" section to draw from"));
      for (int r = 0; r < runs_->value(); ++r)
        overrides.push_back(monteCarloDraw(base_, static_cast<unsigned>(seed_->value()), r).overrides);
    }
  } catch (const InputError& e) {
    return fail(QString::fromStdString(e.what()));
  }
  study_mode_ = mode_;
  overrides_ = overrides;
  base_json_ = scenarioToJson(base_);
  base_dir_ = base_.base_dir;
  std::vector<std::function<Scenario()>> make;
  for (const auto& ov : overrides_) {
    const std::string json = base_json_, dir = base_.base_dir;
    make.push_back([json, dir, ov] { return parseScenario(json, dir, ov); });
  }
  total_ = static_cast<int>(make.size());
  done_ = failed_ = 0;
  cancel_ = false;
  running_ = true;
  running_rows_.assign(make.size(), StudyRow{});
  progress_->setRange(0, total_);
  progress_->setValue(0);
  status_->setText(tr("0 of %1 points").arg(total_));
  run_->setEnabled(false);
  stop_->setEnabled(true);
  const int jobs = jobs_ > 0 ? jobs_ : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  thread_ = std::make_unique<std::thread>([this, make = std::move(make), jobs] {
    StudyCallbacks cb;
    cb.cancel = &cancel_;
    cb.progress = [this](bool failed) { QMetaObject::invokeMethod(this, [this, failed] { pointDone(failed); }, Qt::QueuedConnection); };
    runStudy(make, running_rows_, jobs, "", cb);
    QMetaObject::invokeMethod(this, [this] { studyFinished(); }, Qt::QueuedConnection);
  });
  return true;
}

void StudyPanel::stop() {
  if (running_) cancel_ = true;
}

void StudyPanel::pointDone(bool failed) {
  ++done_;
  failed_ += failed;
  progress_->setValue(done_);
  status_->setText(tr("%1 of %2 points, %3 not completed").arg(done_).arg(total_).arg(failed_));
  emit progressed(done_, total_, failed_);
}

void StudyPanel::studyFinished() {
  if (thread_ && thread_->joinable()) thread_->join();
  thread_.reset();
  rows_ = running_rows_;
  running_ = false;
  run_->setEnabled(true);
  stop_->setEnabled(false);
  status_->setText(tr("%1 of %2 points ran%3; click a %4 to open it")
                       .arg(total_ - failed_)
                       .arg(total_)
                       .arg(cancel_ ? tr(" (stopped)") : QString())
                       .arg(study_mode_ == Mode::Grid ? tr("cell") : tr("bar")));
  redraw();
  emit finished();
}

double StudyPanel::cellValue(int ix, int iy) const {
  const int nx = static_cast<int>(axis_values_[0].size()), ny = static_cast<int>(axis_values_[1].size());
  if (study_mode_ != Mode::Grid || ix < 0 || iy < 0 || ix >= nx || iy >= ny) return std::nan("");
  const size_t i = static_cast<size_t>(iy) * nx + ix;
  if (i >= rows_.size() || rows_[i].status != "ok") return std::nan("");
  return metricValue(rows_[i].metrics, metric_->currentData().toString().toStdString());
}

void StudyPanel::redraw() {
  if (rows_.empty()) return;
  const std::string metric = metric_->currentData().toString().toStdString();
  map_->setVisible(study_mode_ == Mode::Grid);
  scale_->setVisible(study_mode_ == Mode::Grid);
  bars_->setVisible(study_mode_ == Mode::MonteCarlo);
  if (study_mode_ == Mode::Grid) drawGrid(metric);
  else drawHistogram(metric);
  plot_->replot();
}

void StudyPanel::drawGrid(const std::string& metric) {
  const int nx = static_cast<int>(axis_values_[0].size()), ny = static_cast<int>(axis_values_[1].size());
  // Cells at whole coordinates, labelled with the axes' values (they need not be evenly spaced).
  map_->data()->setSize(nx, ny);
  map_->data()->setRange(QCPRange(0, std::max(1, nx - 1)), QCPRange(0, std::max(1, ny - 1)));
  if (nx == 1 || ny == 1) map_->data()->setRange(QCPRange(0, nx - 1 + 1e-9), QCPRange(0, ny - 1 + 1e-9));
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix) map_->data()->setCell(ix, iy, cellValue(ix, iy));
  map_->rescaleDataRange(true);
  // The values themselves on a grid small enough to read them.
  plot_->clearItems();
  if (nx * ny <= 100) {
    const QCPRange range = map_->dataRange();
    for (int iy = 0; iy < ny; ++iy)
      for (int ix = 0; ix < nx; ++ix) {
        const double v = cellValue(ix, iy);
        auto* label = new QCPItemText(plot_);
        label->position->setCoords(ix, iy);
        label->setText(std::isfinite(v) ? QString::number(v, 'g', 3) : QString::fromStdString(rows_[iy * nx + ix].status));
        // Dark text on the gradient's light end, light text on its dark end.
        const bool light = std::isfinite(v) && range.size() > 0 && (v - range.lower) / range.size() > 0.6;
        label->setColor(light ? QColor(20, 20, 20) : QColor(235, 235, 235));
        QFont font = label->font();
        font.setPointSizeF(8);
        label->setFont(font);
      }
  }
  for (int a = 0; a < 2; ++a) {
    QSharedPointer<QCPAxisTickerText> ticker(new QCPAxisTickerText);
    for (size_t i = 0; i < axis_values_[a].size(); ++i)
      ticker->addTick(static_cast<double>(i), QString::fromStdString(axis_values_[a][i]));
    QCPAxis* axis = a == 0 ? plot_->xAxis : plot_->yAxis;
    axis->setTicker(ticker);
    const std::optional<Parameter> p = findParameter(base_, axis_keys_[a]);
    axis->setLabel(QString::fromStdString(p ? p->label + (p->unit.empty() ? "" : " [" + p->unit + "]") : axis_keys_[a]));
    axis->setRange(-0.5, (a == 0 ? nx : ny) - 0.5);
  }
  scale_->axis()->setLabel(metric_->currentText());
}

void StudyPanel::drawHistogram(const std::string& metric) {
  plot_->clearItems();
  std::vector<std::pair<double, size_t>> v;
  for (size_t i = 0; i < rows_.size(); ++i)
    if (rows_[i].status == "ok") {
      const double x = metricValue(rows_[i].metrics, metric);
      if (std::isfinite(x)) v.emplace_back(x, i);
    }
  bin_counts_.assign(kBins, 0);
  bin_runs_.assign(kBins, {});
  bin_edges_.clear();
  QVector<double> keys, heights;
  if (!v.empty()) {
    double lo = v.front().first, hi = lo;
    for (const auto& [x, i] : v) lo = std::min(lo, x), hi = std::max(hi, x);
    if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) {
      const double d = std::max(1e-9, 0.05 * std::abs(hi));
      lo -= d, hi += d;
    }
    const double w = (hi - lo) / kBins;
    for (int b = 0; b <= kBins; ++b) bin_edges_.push_back(lo + b * w);
    for (const auto& [x, i] : v) {
      const int b = std::clamp(static_cast<int>((x - lo) / w), 0, kBins - 1);
      ++bin_counts_[b];
      bin_runs_[b].push_back(i);
    }
    for (int b = 0; b < kBins; ++b) {
      keys.push_back(lo + (b + 0.5) * w);
      heights.push_back(bin_counts_[b]);
    }
    bars_->setWidth(w);
    plot_->xAxis->setRange(lo - w, hi + w);
  }
  bars_->setData(keys, heights);
  plot_->xAxis->setTicker(QSharedPointer<QCPAxisTicker>(new QCPAxisTicker));
  plot_->yAxis->setTicker(QSharedPointer<QCPAxisTicker>(new QCPAxisTicker));
  plot_->xAxis->setLabel(metric_->currentText());
  plot_->yAxis->setLabel(tr("runs"));
  plot_->yAxis->setRange(0, std::max(1, *std::max_element(bin_counts_.begin(), bin_counts_.end())) * 1.1);
}

Scenario StudyPanel::pointScenario(size_t i) const { return parseScenario(base_json_, base_dir_, overrides_.at(i)); }

bool StudyPanel::openCell(int ix, int iy) {
  const int nx = static_cast<int>(axis_values_[0].size()), ny = static_cast<int>(axis_values_[1].size());
  if (running_ || study_mode_ != Mode::Grid || ix < 0 || iy < 0 || ix >= nx || iy >= ny) return false;
  const size_t i = static_cast<size_t>(iy) * nx + ix;
  if (i >= rows_.size() || rows_[i].status == "invalid" || rows_[i].status == "cancelled") return false;
  try {
    emit openRequested(pointScenario(i), tr("Study point %1 = %2, %3 = %4")
                                             .arg(QString::fromStdString(axis_keys_[0]),
                                                  QString::fromStdString(axis_values_[0][ix]),
                                                  QString::fromStdString(axis_keys_[1]),
                                                  QString::fromStdString(axis_values_[1][iy])));
  } catch (const InputError&) {
    return false;
  }
  return true;
}

bool StudyPanel::openBin(int bin) {
  if (running_ || study_mode_ != Mode::MonteCarlo || bin < 0 || bin >= static_cast<int>(bin_runs_.size()) ||
      bin_runs_[bin].empty())
    return false;
  // The run nearest the bin's median.
  const std::string metric = metric_->currentData().toString().toStdString();
  std::vector<size_t> runs = bin_runs_[bin];
  std::sort(runs.begin(), runs.end(), [&](size_t a, size_t b) {
    return metricValue(rows_[a].metrics, metric) < metricValue(rows_[b].metrics, metric);
  });
  const size_t run = runs[runs.size() / 2];
  try {
    emit openRequested(pointScenario(run), tr("Monte Carlo run %1").arg(run));
  } catch (const InputError&) {
    return false;
  }
  return true;
}

void StudyPanel::onPlotClick(QMouseEvent* e) {
  const double x = plot_->xAxis->pixelToCoord(e->pos().x()), y = plot_->yAxis->pixelToCoord(e->pos().y());
  if (study_mode_ == Mode::Grid) {
    openCell(static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y)));
  } else if (bin_edges_.size() == kBins + 1) {
    const int b = static_cast<int>(std::floor((x - bin_edges_.front()) / (bin_edges_[1] - bin_edges_[0])));
    openBin(b);
  }
}

}  // namespace spacearm::ui
