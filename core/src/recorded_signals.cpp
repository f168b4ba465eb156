#include <spacearm/recorded_signals.hpp>

#include <cmath>
#include <limits>

namespace spacearm {

namespace {
constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
}

std::vector<RecordedSignal> recordedSignals(int n, const std::vector<std::string>& extra_names) {
  std::vector<RecordedSignal> s;
  auto add = [&s](std::string name, std::string label, std::string unit, std::string group,
                  std::function<double(const Sample&)> value) {
    s.push_back({std::move(name), std::move(label), std::move(unit), std::move(group), std::move(value), {}});
  };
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
  const std::string ctrl = "Controller";
  add("ctrl_ms", "Controller time per call", "ms", ctrl, [](const Sample& x) { return x.ctrl_ms; });
  add("ctrl_prep_ms", "Preparation phase", "ms", ctrl, [](const Sample& x) { return x.prep_ms; });
  add("ctrl_feedback_ms", "Feedback phase", "ms", ctrl, [](const Sample& x) { return x.feedback_ms; });
  add("iterations", "Solver iterations", "", ctrl, [](const Sample& x) { return double(x.iterations); });
  add("cost", "Optimal cost", "", ctrl, [](const Sample& x) { return x.cost; });
  add("status", "Solver status (0 = ok)", "", ctrl, [](const Sample& x) { return double(static_cast<int>(x.status)); });
  s.back().text = [](const Sample& x) { return toString(x.status); };
  for (size_t i = 0; i < extra_names.size(); ++i)
    add(extra_names[i], extra_names[i], "", "Controller's own",
        [i](const Sample& x) { return i < x.extras.size() ? x.extras[i] : kNone; });
  return s;
}

}  // namespace spacearm
