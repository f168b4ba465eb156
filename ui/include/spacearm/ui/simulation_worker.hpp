#pragma once
/// The object that runs a Simulation on its own QThread. It is moved to the thread and
/// started by a queued call (RunSlot::start); it sends samples by value in batches at a
/// bounded rate and stops between control periods when RunControl::cancel is set.
#include <QObject>
#include <spacearm/ui/types.hpp>

namespace spacearm::ui {

class SimulationWorker : public QObject {
  Q_OBJECT
 public:
  /// Longest time between two batches [ms] (PlotJuggler-style throttling).
  static constexpr int kBatchIntervalMs = 40;

  explicit SimulationWorker(QObject* parent = nullptr);

  /// Runs one simulation to its end, or until control->cancel. Call only through a queued
  /// invocation in the worker's thread. Emits prepared (unless building fails), then
  /// batches, then exactly one finished.
  void run(int id, const Scenario& scenario, std::shared_ptr<RunControl> control);

 Q_SIGNALS:
  void prepared(int id, spacearm::ui::RunInfo info);
  void batchReady(int id, spacearm::ui::SampleBatch batch);
  void pausedChanged(int id, bool paused);
  void finished(int id, spacearm::ui::RunResult result);

 private:
  /// run() on a Simulation or a SpatialSimulation.
  template <class Sim>
  void runOn(int id, const Scenario& scenario, RunControl& control);
};

}  // namespace spacearm::ui
