#pragma once
/// Every quantity a planar run records per control instant, declared once: the columns of
/// timeseries.csv come from this list, and so does the studio's signal picker, so a column
/// the file has is a signal the studio can plot and the other way round.
#include <spacearm/simulation.hpp>

#include <functional>
#include <string>
#include <vector>

namespace spacearm {

struct RecordedSignal {
  std::string name;   ///< the CSV column ("q1", "u2", "error_m")
  std::string label;  ///< what it is, for people ("Joint 1 angle")
  std::string unit;   ///< SI, as recorded ("rad", "N·m"); empty for counts
  std::string group;  ///< "State", "End effector", "Torques", "Momentum", "Controller", "Controller's own" (what the controller records, e.g.
                      ///< MSAC's adaptive gain norms)
  /// The value at a sample; NaN where the sample has none (no reference at that instant).
  std::function<double(const Sample&)> value;
  /// For a column written as a word (the solver status); empty for numbers.
  std::function<std::string(const Sample&)> text;
};

/// The signals of a run of an arm with `joints` joints whose controller records `extra_names`
/// (Controller::extraNames()), in timeseries.csv's column order, time first.
std::vector<RecordedSignal> recordedSignals(int joints, const std::vector<std::string>& extra_names = {});

}  // namespace spacearm
