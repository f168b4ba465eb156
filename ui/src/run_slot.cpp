#include <algorithm>
#include <spacearm/ui/run_slot.hpp>
#include <spacearm/ui/simulation_worker.hpp>

#ifdef __linux__
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace spacearm::ui {

void lowerCurrentThreadPriority(int steps) {
#ifdef __linux__
  // Raising a thread's nice value needs no privilege; lowering it again would, so the
  // step is taken once, when the thread starts.
  const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
  ::setpriority(PRIO_PROCESS, tid, std::min(::getpriority(PRIO_PROCESS, tid) + steps, 19));
#else
  (void)steps;
#endif
}

void makeCurrentThreadIdle() {
#ifdef __linux__
  // SCHED_IDLE, not only the lowest nice value: woken, a task of nice 19 may still preempt
  // the GUI thread and keep the core for a whole tick (milliseconds); an idle-policy task
  // does not, and gives the core back as soon as the GUI thread wakes.
  sched_param none{};
  none.sched_priority = 0;
  if (::sched_setscheduler(0, SCHED_IDLE, &none) == 0) return;
#endif
  lowerCurrentThreadPriority(19);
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
  // The simulation yields to the GUI whenever they compete for a core: flat out, a run
  // takes every cycle it is given, and at any higher priority a replot waits for a time
  // slice. At a pace a run needs a few per cent of a core, which even this priority gets.
  QMetaObject::invokeMethod(worker_, [] { makeCurrentThreadIdle(); }, Qt::QueuedConnection);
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
