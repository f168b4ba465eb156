#include <QElapsedTimer>
#include <QThread>
#include <exception>
#include <spacearm/ui/simulation_worker.hpp>

namespace spacearm::ui {

SimulationWorker::SimulationWorker(QObject* parent) : QObject(parent) { registerMetaTypes(); }

namespace {

// What differs between a planar and a spatial run: what is said once it is built, what a
// batch holds of a sample, and what the result keeps.
RunInfo describe(const Simulation& sim) {
  RunInfo info;
  info.reference_path = sim.reference().path();
  info.controller = sim.controller().name();
  info.extra_names = sim.controller().extraNames();
  return info;
}
RunInfo describe(const SpatialSimulation& sim) {
  RunInfo info;
  info.reference_path = sim.reference().planePath();
  info.reference_world = sim.reference().path();
  info.controller = sim.controller().name();
  info.extra_names = sim.controller().extraNames();
  return info;
}
void keep(SampleBatch& batch, const Simulation&, const Sample& s) { batch.samples.push_back(s); }
void keep(SampleBatch& batch, const SpatialSimulation& sim, const SpatialSample& s) {
  batch.samples.push_back(planeView(s, sim.reference()));
  batch.spatial.push_back(s);
}
void finish(RunResult& result, const Simulation& sim) {
  result.simulation = std::make_shared<const SimulationResult>(sim.result());
  result.metrics = result.simulation->metrics();
}
void finish(RunResult& result, const SpatialSimulation& sim) {
  result.spatial_samples = std::make_shared<const std::vector<SpatialSample>>(sim.samples());
  result.metrics = sim.metrics();
}

}  // namespace

void SimulationWorker::run(int id, const Scenario& scenario, std::shared_ptr<RunControl> control) {
  if (scenario.spatial)
    runOn<SpatialSimulation>(id, scenario, *control);
  else
    runOn<Simulation>(id, scenario, *control);
}

template <class Sim>
void SimulationWorker::runOn(int id, const Scenario& scenario, RunControl& control) {
  QElapsedTimer wall;
  wall.start();
  RunResult result;
  if (control.cancel.load()) {  // superseded before it began: nothing to build
    result.outcome = RunOutcome::Cancelled;
    Q_EMIT finished(id, result);
    return;
  }

  std::unique_ptr<Sim> sim;
  try {
    sim = std::make_unique<Sim>(scenario);
    RunInfo info = describe(*sim);
    info.total_steps = sim->totalSteps();
    info.duration = scenario.simulation.duration;
    info.warnings = sim->warnings();
    Q_EMIT prepared(id, info);
  } catch (const std::exception& e) {
    result.outcome = RunOutcome::Failed;
    result.message = QString::fromStdString(e.what());
    result.wall_s = wall.elapsed() / 1000.0;
    Q_EMIT finished(id, result);
    return;
  }

  SampleBatch pending;
  int done = 0;
  QElapsedTimer since_batch;
  since_batch.start();
  auto flush = [&] {
    if (pending.samples.empty()) return;
    pending.done_steps = done;
    Q_EMIT batchReady(id, std::move(pending));
    pending = SampleBatch{};
    since_batch.restart();
  };

  // Pacing: simulated time advances at most `pace` times faster than wall time, measured
  // from an anchor that moves whenever the pace changes or the run resumes from a pause.
  QElapsedTimer pace_clock;
  pace_clock.start();
  double anchor_sim = 0, anchor_pace = control.pace.load();

  try {
    while (!sim->finished() && !control.cancel.load()) {
      if (control.paused.load()) {
        flush();
        Q_EMIT pausedChanged(id, true);
        while (control.paused.load() && !control.cancel.load()) QThread::msleep(5);
        Q_EMIT pausedChanged(id, false);
        anchor_sim = sim->time();
        pace_clock.restart();
        since_batch.restart();
        if (control.cancel.load()) break;
      }

      const auto& s = sim->step();
      keep(pending, *sim, s);
      ++done;

      const double stop_at = control.pause_at.load();
      if (stop_at >= 0 && s.t + 1e-9 >= stop_at) {
        control.pause_at.store(-1.0);
        control.paused.store(true);
      }

      const double pace = control.pace.load();
      if (pace != anchor_pace) {
        anchor_pace = pace;
        anchor_sim = sim->time();
        pace_clock.restart();
      } else if (pace > 0) {
        // Sleep in short slices so a stop still lands within one control period.
        for (;;) {
          const double ahead_ms = (sim->time() - anchor_sim) / pace * 1000.0 - pace_clock.elapsed();
          if (ahead_ms <= 0.5 || control.cancel.load() || control.paused.load() || control.pace.load() != pace) break;
          if (since_batch.elapsed() >= kBatchIntervalMs) flush();
          QThread::usleep(static_cast<unsigned long>(std::min(ahead_ms, 5.0) * 1000.0));
        }
      }
      if (since_batch.elapsed() >= kBatchIntervalMs) flush();
    }
    flush();
    result.outcome = sim->finished() ? RunOutcome::Completed : RunOutcome::Cancelled;
    finish(result, *sim);
    result.has_metrics = true;
  } catch (const std::exception& e) {
    flush();
    result.outcome = RunOutcome::Failed;
    result.message = QString::fromStdString(e.what());
  }
  result.wall_s = wall.elapsed() / 1000.0;
  Q_EMIT finished(id, result);
}

}  // namespace spacearm::ui
