#pragma once
/// Studies in the studio: a grid over two parameters, or a Monte Carlo study of the
/// scenario's "uncertainty" section, run in the background on the core's study runner
/// (the same as spacearm-cli sweep and montecarlo) with progress and a stop button. A grid
/// shows any metric as a heat map over its two axes; a Monte Carlo study as a histogram. A
/// click on a cell or a bar opens that point's (or a run of that bin's) scenario.
#include <QWidget>
#include <spacearm/scenario.hpp>
#include <spacearm/study.hpp>

#include <atomic>
#include <memory>
#include <thread>
#include <vector>

class QComboBox;
class QLineEdit;
class QSpinBox;
class QPushButton;
class QProgressBar;
class QLabel;
class QCustomPlot;
class QCPColorMap;
class QCPColorScale;
class QCPBars;
class QStackedWidget;

namespace spacearm::ui {

class StudyPanel : public QWidget {
  Q_OBJECT
 public:
  enum class Mode { Grid, MonteCarlo };
  explicit StudyPanel(QWidget* parent = nullptr);
  ~StudyPanel() override;

  /// The scenario the next study starts from (the studio's current one).
  void setScenario(const Scenario& s);
  void setMode(Mode m);
  /// Grid axes: a declared key and its comma-separated values.
  void setAxis(int axis, const QString& key, const QString& values);
  void setMonteCarlo(int runs, int seed);
  void setMetric(const QString& csv_name);
  void setJobs(int jobs) { jobs_ = jobs; }

  /// Starts the study (refused with a message while one runs or when its set-up is wrong).
  bool start(QString* error = nullptr);
  void stop();
  bool isRunning() const { return running_; }

  /// The last study's points: rows (status, metrics) and their scenarios' overrides.
  const std::vector<StudyRow>& rows() const { return rows_; }
  /// The metric shown at grid cell (ix, iy), NaN if not ok or out of range.
  double cellValue(int ix, int iy) const;
  /// The histogram's bar heights (runs per bin) and bin edges, Monte Carlo only.
  const std::vector<int>& binCounts() const { return bin_counts_; }
  const std::vector<double>& binEdges() const { return bin_edges_; }
  /// Opens a grid cell's point, or a run of a histogram bin (the one nearest the bin's median).
  bool openCell(int ix, int iy);
  bool openBin(int bin);
  QCustomPlot* plot() const { return plot_; }

 signals:
  /// A study point chosen to be looked at: its scenario and a short description.
  void openRequested(const Scenario& s, const QString& what);
  void progressed(int done, int total, int failed);
  void finished();

 private:
  struct Axis {
    QComboBox* key = nullptr;
    QLineEdit* values = nullptr;
  };
  void pointDone(bool failed);
  void studyFinished();
  void redraw();
  void drawGrid(const std::string& metric);
  void drawHistogram(const std::string& metric);
  Scenario pointScenario(size_t i) const;
  void onPlotClick(QMouseEvent* e);

  Scenario base_;
  std::string base_json_, base_dir_;  ///< the last study's scenario, as it started
  Mode mode_ = Mode::Grid;
  int jobs_ = 0;
  QComboBox* mode_box_ = nullptr;
  QStackedWidget* setup_ = nullptr;
  Axis axes_[2];
  QSpinBox *runs_ = nullptr, *seed_ = nullptr;
  QComboBox* metric_ = nullptr;
  QPushButton *run_ = nullptr, *stop_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QLabel* status_ = nullptr;
  QCustomPlot* plot_ = nullptr;
  QCPColorMap* map_ = nullptr;
  QCPColorScale* scale_ = nullptr;
  QCPBars* bars_ = nullptr;

  // The study in flight (or the last one): its points and what they ran into.
  std::vector<std::vector<std::string>> overrides_;
  std::vector<StudyRow> rows_, running_rows_;
  std::vector<std::string> axis_values_[2];
  std::string axis_keys_[2];
  Mode study_mode_ = Mode::Grid;
  std::vector<int> bin_counts_;
  std::vector<double> bin_edges_;
  std::vector<std::vector<size_t>> bin_runs_;
  std::unique_ptr<std::thread> thread_;
  std::atomic<bool> cancel_{false};
  bool running_ = false;
  int done_ = 0, failed_ = 0, total_ = 0;
};

}  // namespace spacearm::ui
