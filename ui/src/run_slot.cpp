#include <algorithm>
#include <spacearm/ui/run_slot.hpp>
#include <spacearm/ui/simulation_worker.hpp>

#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace spacearm::ui {

namespace {
#ifdef __linux__
/// The calling thread's nice value when it first lowered itself.
int& baseNice() {
  thread_local int base = ::getpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)));
  return base;
}
void setCurrentThreadNice(int nice) {
  ::setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), std::min(nice, 19));
}
#endif
}  // namespace

void lowerCurrentThreadPriority() {
#ifdef __linux__
  setCurrentThreadNice(baseNice() + 5);
#endif
}

void setSimulationThreadPriority(bool as_fast_as_possible) {
#ifdef __linux__
  // Flat out, a run would take every cycle the GUI thread leaves it, and a replot would then
  // wait for a time slice: the lowest priority. At a pace it mostly sleeps, and it keeps its
  // share on a machine busy with other work: a milder step down.
  setCurrentThreadNice(baseNice() + (as_fast_as_possible ? 19 : 5));
#else
  (void)as_fast_as_possible;
#endif
}

RunSlot::RunSlot(const QString& name, QObject* parent) : QObject(parent) {
  registerMetaTypes();
  thread_.setObjectName(QStringLiteral("spacearm-sim-") + name);
  worker_ = new SimulationWorker;  // no parent: it moves to the thread
  worker_->moveToThread(&thread_);
  connect(&thread_, &QThread::finished, worker_, &QObject::deleteLater);
  // Queued: the worker's signals arrive here, in the GUI thread, as copies.
  connect(worker_, &SimulationWorker::prepared, this, &RunSlot::onPrepared, Qt::QueuedConnection);
  connect(worker_, &SimulationWorker::batchReady, this, &RunSlot::onBatch, Qt::QueuedConnection);
  connect(worker_, &SimulationWorker::pausedChanged, this, &RunSlot::onPaused, Qt::QueuedConnection);
  connect(worker_, &SimulationWorker::finished, this, &RunSlot::onFinished, Qt::QueuedConnection);
  thread_.start();
  // The simulation yields to the GUI when they compete for a core (Linux: a per-thread
  // nice value; raising it needs no privilege).
  QMetaObject::invokeMethod(
      worker_, [] { lowerCurrentThreadPriority(); }, Qt::QueuedConnection);
}

RunSlot::~RunSlot() {
  if (control_) control_->cancel.store(true);
  thread_.quit();
  thread_.wait();
}

int RunSlot::start(const Scenario& scenario, const QString& label) {
  if (control_) control_->cancel.store(true);  // the old run ends at its next period
  control_ = std::make_shared<RunControl>();
  control_->pace.store(pace_);
  control_->pause_at.store(pause_at_);
  scenario_ = scenario;
  label_ = label;
  done_ = 0;
  total_ = 0;
  const int id = ++id_;
  auto control = control_;
  SimulationWorker* worker = worker_;
  QMetaObject::invokeMethod(
      worker_, [worker, id, scenario, control] { worker->run(id, scenario, control); }, Qt::QueuedConnection);
  setState(State::Running);
  Q_EMIT started(id);
  return id;
}

void RunSlot::stop() {
  if (!control_ || state_ == State::Idle) return;
  control_->cancel.store(true);
  setState(State::Stopping);
}

void RunSlot::setPaused(bool paused) {
  if (!control_ || state_ == State::Idle || state_ == State::Stopping) return;
  control_->paused.store(paused);
  setState(paused ? State::Paused : State::Running);
}

void RunSlot::setPace(double pace) {
  pace_ = std::max(0.0, pace);
  if (control_) control_->pace.store(pace_);
}

double RunSlot::progress() const {
  if (total_ <= 0) return 0.0;
  return std::clamp(static_cast<double>(done_) / total_, 0.0, 1.0);
}

void RunSlot::setState(State s) {
  if (s == state_) return;
  state_ = s;
  Q_EMIT stateChanged(s);
}

void RunSlot::onPrepared(int id, const RunInfo& info) {
  if (id != id_) return;
  total_ = info.total_steps;
  Q_EMIT prepared(info);
}

void RunSlot::onBatch(int id, const SampleBatch& batch) {
  if (id != id_) return;  // a superseded run's last samples
  done_ = batch.done_steps;
  Q_EMIT samplesArrived(batch);
}

void RunSlot::onPaused(int id, bool paused) {
  if (id != id_ || state_ == State::Stopping || state_ == State::Idle) return;
  // Follow the flag, not the message: a pause the GUI has already lifted stays lifted.
  const bool now = control_ && control_->paused.load();
  if (paused == now) setState(now ? State::Paused : State::Running);
}

void RunSlot::onFinished(int id, const RunResult& result) {
  if (id != id_) return;
  setState(State::Idle);
  Q_EMIT finished(result);
}

}  // namespace spacearm::ui
