#include <spacearm/recorded_signals.hpp>

#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace spacearm {

namespace {
constexpr double kNone = std::numeric_limits<double>::quiet_NaN();

/// add(name, label, unit, group, value) appends a numeric column to s.
template <class SampleT>
auto columnAdder(std::vector<RecordedSignalOf<SampleT>>& s) {
  return [&s](std::string name, std::string label, std::string unit, std::string group,
              std::function<double(const SampleT&)> value) {
    s.push_back({std::move(name), std::move(label), std::move(unit), std::move(group), std::move(value), {}});
  };
}

/// Appends the columns both kinds of run record after the end effector's and the torques'
/// own: the controller's time, iterations, cost, status and its extras.
template <class SampleT>
void addControllerSignals(std::vector<RecordedSignalOf<SampleT>>& s, const std::vector<std::string>& extra_names) {
  const auto add = columnAdder(s);
  const std::string ctrl = "Controller";
  add("ctrl_ms", "Controller time per call", "ms", ctrl, [](const SampleT& x) { return x.ctrl_ms; });
  add("ctrl_prep_ms", "Preparation phase", "ms", ctrl, [](const SampleT& x) { return x.prep_ms; });
  add("ctrl_feedback_ms", "Feedback phase", "ms", ctrl, [](const SampleT& x) { return x.feedback_ms; });
  add("iterations", "Solver iterations", "", ctrl, [](const SampleT& x) { return double(x.iterations); });
  add("cost", "Optimal cost", "", ctrl, [](const SampleT& x) { return x.cost; });
  add("status", "Solver status (0 = ok)", "", ctrl,
      [](const SampleT& x) { return double(static_cast<int>(x.status)); });
  s.back().text = [](const SampleT& x) { return toString(x.status); };
  for (size_t i = 0; i < extra_names.size(); ++i)
    add(extra_names[i], extra_names[i], "", "Controller's own",
        [i](const SampleT& x) { return i < x.extras.size() ? x.extras[i] : kNone; });
}
}  // namespace

std::vector<RecordedSignal> recordedSignals(int n, const std::vector<std::string>& extra_names) {
  std::vector<RecordedSignal> s;
  const auto add = columnAdder(s);
  const std::string N = "N", Nm = "N\u00b7m", Ns = "N\u00b7s", Nms = "N\u00b7m\u00b7s";
  add("t", "Time", "s", "State", [](const Sample& x) { return x.t; });
  // The generalized coordinates and velocities in State's order: base, then joints.
  const char* base_q[3][3] = {{"x_s", "Satellite x", "m"}, {"y_s", "Satellite y", "m"}, {"th_s", "Satellite attitude", "rad"}};
  const char* base_v[3][3] = {
      {"vx_s", "Satellite x velocity", "m/s"}, {"vy_s", "Satellite y velocity", "m/s"}, {"w_s", "Satellite rate", "rad/s"}};
  for (int i = 0; i < 3; ++i)
    add(base_q[i][0], base_q[i][1], base_q[i][2], "State", [i](const Sample& x) { return x.x.q(i); });
  for (int j = 1; j <= n; ++j)
    add("q" + std::to_string(j), "Joint " + std::to_string(j) + " angle", "rad", "State",
        [j](const Sample& x) { return x.x.q(2 + j); });
  for (int i = 0; i < 3; ++i)
    add(base_v[i][0], base_v[i][1], base_v[i][2], "State", [i](const Sample& x) { return x.x.v(i); });
  for (int j = 1; j <= n; ++j)
    add("dq" + std::to_string(j), "Joint " + std::to_string(j) + " rate", "rad/s", "State",
        [j](const Sample& x) { return x.x.v(2 + j); });
  const std::string ee = "End effector";
  add("x_ee", "End-effector x", "m", ee, [](const Sample& x) { return x.ee.x(); });
  add("y_ee", "End-effector y", "m", ee, [](const Sample& x) { return x.ee.y(); });
  add("x_ref", "Reference x", "m", ee, [](const Sample& x) { return x.has_ee_ref ? x.ee_ref.x() : kNone; });
  add("y_ref", "Reference y", "m", ee, [](const Sample& x) { return x.has_ee_ref ? x.ee_ref.y() : kNone; });
  for (int j = 1; j <= n; ++j)
    add("u" + std::to_string(j), "Joint " + std::to_string(j) + " torque", Nm, "Torques",
        [j](const Sample& x) { return j <= x.u.size() ? x.u(j - 1) : kNone; });
  add("error_m", "End-effector error |r_ee \u2212 r_ref|", "m", ee,
      [](const Sample& x) { return x.has_ee_ref ? (x.ee - x.ee_ref).norm() : kNone; });
  add("px", "Linear momentum x", Ns, "Momentum", [](const Sample& x) { return x.momentum.linear.x(); });
  add("py", "Linear momentum y", Ns, "Momentum", [](const Sample& x) { return x.momentum.linear.y(); });
  add("Lz", "Angular momentum about the origin", Nms, "Momentum", [](const Sample& x) { return x.momentum.angular; });
  addControllerSignals(s, extra_names);
  return s;
}

std::vector<RecordedSpatialSignal> recordedSpatialSignals(int n, const std::vector<std::string>& extra_names) {
  using S = SpatialSample;
  std::vector<RecordedSpatialSignal> s;
  const auto add = columnAdder(s);
  const std::string Nm = "N\u00b7m", Ns = "N\u00b7s", Nms = "N\u00b7m\u00b7s";
  add("t", "Time", "s", "State", [](const S& x) { return x.t; });
  // q = [x, y, z, qw, qx, qy, qz, θ…], v = [v, ω_body, θ̇…]: the spatial state's order.
  const char* base_q[7][3] = {{"x", "Satellite x", "m"},
                              {"y", "Satellite y", "m"},
                              {"z", "Satellite z", "m"},
                              {"qw", "Satellite attitude qw", ""},
                              {"qx", "Satellite attitude qx", ""},
                              {"qy", "Satellite attitude qy", ""},
                              {"qz", "Satellite attitude qz", ""}};
  const char* base_v[6][3] = {{"vx", "Satellite x velocity", "m/s"},
                              {"vy", "Satellite y velocity", "m/s"},
                              {"vz", "Satellite z velocity", "m/s"},
                              {"wx", "Satellite rate \u03c9x (body)", "rad/s"},
                              {"wy", "Satellite rate \u03c9y (body)", "rad/s"},
                              {"wz", "Satellite rate \u03c9z (body)", "rad/s"}};
  for (int i = 0; i < 7; ++i)
    add(base_q[i][0], base_q[i][1], base_q[i][2], "State", [i](const S& x) { return x.x.q(i); });
  for (int j = 1; j <= n; ++j)
    add("q" + std::to_string(j), "Joint " + std::to_string(j) + " angle", "rad", "State",
        [j](const S& x) { return x.x.q(6 + j); });
  for (int i = 0; i < 6; ++i)
    add(base_v[i][0], base_v[i][1], base_v[i][2], "State", [i](const S& x) { return x.x.v(i); });
  for (int j = 1; j <= n; ++j)
    add("dq" + std::to_string(j), "Joint " + std::to_string(j) + " rate", "rad/s", "State",
        [j](const S& x) { return x.x.v(5 + j); });
  const std::string ee = "End effector";
  const char* axis[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k)
    add(std::string(axis[k]) + "_ee", std::string("End-effector ") + axis[k], "m", ee,
        [k](const S& x) { return x.ee[k]; });
  for (int k = 0; k < 3; ++k)
    add(std::string(axis[k]) + "_ref", std::string("Reference ") + axis[k], "m", ee,
        [k](const S& x) { return x.has_ee_ref ? x.ee_ref[k] : kNone; });
  for (int j = 1; j <= n; ++j)
    add("u" + std::to_string(j), "Joint " + std::to_string(j) + " torque", Nm, "Torques",
        [j](const S& x) { return j <= x.u.size() ? x.u(j - 1) : kNone; });
  add("error_m", "End-effector error |r_ee \u2212 r_ref|", "m", ee,
      [](const S& x) { return x.has_ee_ref ? (x.ee - x.ee_ref).norm() : kNone; });
  for (int k = 0; k < 3; ++k)
    add(std::string("p") + axis[k], std::string("Linear momentum ") + axis[k], Ns, "Momentum",
        [k](const S& x) { return x.momentum.linear[k]; });
  for (int k = 0; k < 3; ++k)
    add(std::string("L") + axis[k], std::string("Angular momentum L") + axis[k] + " (origin)", Nms, "Momentum",
        [k](const S& x) { return x.momentum.angular[k]; });
  addControllerSignals(s, extra_names);
  return s;
}

template <class SampleT>
std::string signalsCsv(const std::vector<RecordedSignalOf<SampleT>>& columns, const std::vector<SampleT>& samples) {
  std::ostringstream os;
  os << std::setprecision(10);
  for (size_t c = 0; c < columns.size(); ++c) os << (c ? "," : "") << columns[c].name;
  os << "\n";
  for (const SampleT& s : samples) {
    for (size_t c = 0; c < columns.size(); ++c) {
      if (c) os << ",";
      if (columns[c].text) {
        os << columns[c].text(s);
      } else if (const double v = columns[c].value(s); !std::isnan(v)) {
        os << v;  // left empty where the sample has none
      }
    }
    os << "\n";
  }
  return os.str();
}

template std::string signalsCsv(const std::vector<RecordedSignal>&, const std::vector<Sample>&);
template std::string signalsCsv(const std::vector<RecordedSpatialSignal>&, const std::vector<SpatialSample>&);

}  // namespace spacearm
