#pragma once
/// One lane of runs: a QThread with a SimulationWorker living on it. start() cancels the
/// run in progress (if any) and queues a new one; batches of a superseded run are dropped,
/// so a new run always starts clean. The thread lives as long as the slot; the destructor
/// cancels, then quit() and wait().
#include <QObject>
#include <QThread>
#include <spacearm/ui/types.hpp>

namespace spacearm::ui {

class SimulationWorker;

/// Lets the calling thread give way to the GUI thread on a busy machine: its nice value
/// raised by `steps` (Linux; at most 19). Once per thread: it cannot be undone unprivileged.
void lowerCurrentThreadPriority(int steps);
/// Gives the calling thread the lowest priority there is (Linux's SCHED_IDLE: it runs on
/// the cycles other threads leave; where that is refused, the lowest nice value). Once per
/// thread, like the above.
void makeCurrentThreadIdle();

class RunSlot : public QObject {
  Q_OBJECT
 public:
  enum class State { Idle, Running, Paused, Stopping };

  explicit RunSlot(const QString& name, QObject* parent = nullptr);
  ~RunSlot() override;

  /// Starts a run of `scenario` under `label` (shown in legends and tables); returns its id.
  int start(const Scenario& scenario, const QString& label);
  /// Asks the run to stop; it does so before its next control period.
  void stop();
  void setPaused(bool paused);
  /// Simulated seconds per wall second for this and later runs; 0 = as fast as possible.
  void setPace(double pace);
  /// Pause automatically when the run's time reaches t (< 0: never). Applies to the next start.
  void setPauseAt(double t) { pause_at_ = t; }

  State state() const { return state_; }
  bool isActive() const { return state_ != State::Idle; }
  int currentId() const { return id_; }
  QString label() const { return label_; }
  const Scenario& scenario() const { return scenario_; }
  /// Progress of the current (or last) run in [0, 1].
  double progress() const;
  int doneSteps() const { return done_; }
  int totalSteps() const { return total_; }

 Q_SIGNALS:
  void started(int id);
  void prepared(const spacearm::ui::RunInfo& info);
  void samplesArrived(const spacearm::ui::SampleBatch& batch);
  void stateChanged(spacearm::ui::RunSlot::State state);
  void finished(const spacearm::ui::RunResult& result);

 private:
  void setState(State s);
  void onPrepared(int id, const RunInfo& info);
  void onBatch(int id, const SampleBatch& batch);
  void onPaused(int id, bool paused);
  void onFinished(int id, const RunResult& result);

  QThread thread_;
  SimulationWorker* worker_ = nullptr;
  std::shared_ptr<RunControl> control_;
  Scenario scenario_;
  QString label_;
  State state_ = State::Idle;
  int id_ = 0;
  int done_ = 0, total_ = 0;
  double pace_ = 0, pause_at_ = -1;
};

}  // namespace spacearm::ui
