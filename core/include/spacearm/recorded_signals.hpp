#pragma once
/// Every quantity a run records per control instant, declared once for planar and once for
/// spatial runs: the columns of timeseries.csv come from these lists, and so does the
/// studio's signal picker, so a column the file has is a signal the studio can plot and the
/// other way round.
#include <spacearm/simulation.hpp>
#include <spacearm/spatial_simulation.hpp>

#include <functional>
#include <string>
#include <vector>

namespace spacearm {

template <class SampleT>
struct RecordedSignalOf {
  std::string name;   ///< the CSV column ("q1", "u2", "error_m")
  std::string label;  ///< what it is, for people ("Joint 1 angle")
  std::string unit;   ///< SI, as recorded ("rad", "N·m"); empty for counts
  std::string group;  ///< "State", "End effector", "Torques", "Momentum", "Controller", "Controller's own" (what the controller records, e.g.
                      ///< MSAC's adaptive gain norms)
  /// The value at a sample; NaN where the sample has none (no reference at that instant).
  std::function<double(const SampleT&)> value;
  /// For a column written as a word (the solver status); empty for numbers.
  std::function<std::string(const SampleT&)> text;
};
using RecordedSignal = RecordedSignalOf<Sample>;
using RecordedSpatialSignal = RecordedSignalOf<SpatialSample>;

/// The signals of a run of an arm with `joints` joints whose controller records `extra_names`
/// (Controller::extraNames()), in timeseries.csv's column order, time first.
std::vector<RecordedSignal> recordedSignals(int joints, const std::vector<std::string>& extra_names = {});
/// The same for a spatial run: t, x,y,z,qw,qx,qy,qz,q1..qn, vx,vy,vz,wx,wy,wz,dq1..dqn (w in
/// the satellite frame), x_ee..z_ee, x_ref..z_ref, u1..un, error_m, px,py,pz,Lx,Ly,Lz, the
/// controller's time, iterations, cost, status and its own extras.
std::vector<RecordedSpatialSignal> recordedSpatialSignals(int joints, const std::vector<std::string>& extra_names = {});

/// The samples as CSV text: a header of the signals' names, then one row per sample with
/// 10 significant digits, a cell left empty where the value is NaN.
template <class SampleT>
std::string signalsCsv(const std::vector<RecordedSignalOf<SampleT>>& columns, const std::vector<SampleT>& samples);

}  // namespace spacearm
