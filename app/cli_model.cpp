// spacearm-cli plan and model: the planner's trajectory, and the model's dynamics at given states.
#include "cli_commands.hpp"

#include <spacearm/csv.hpp>
#include <spacearm/dynamics.hpp>
#include <spacearm/files.hpp>
#include <spacearm/planner.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/spatial.hpp>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

namespace spacearm::cli {

namespace fs = std::filesystem;

int cmdPlan(int argc, char** argv) {
  const Args a = Args::parse(argc, argv, {"out", "set"}, {});
  const std::string out = a.need("out");
  const Scenario s = loadScenario(a.scenarioPath(), a.sets);
  if (s.reference.type != "planned")
    throw InputError("reference.type: expected \"planned\" (with a reference.planner section), got \"" + s.reference.type + "\"");
  checkCreatableDir(out);
  const PlanResult plan = planTrajectory(s);
  writePlan(out, s, plan);
  const PlanMargins& m = plan.margins;
  std::cout << std::setprecision(4) << s.name << ": " << plan.status << " after " << plan.iterations << " iterations, "
            << plan.solve_ms / 1e3 << " s\n"
            << "cost ∫½uᵀu dt   " << plan.cost << " N² m² s\n"
            << "max |u|          " << m.max_abs_torque_Nm << " N m (margin " << m.torque_margin_Nm << " N m)\n"
            << "clearance        " << m.obstacle_clearance_m << " m\n"
            << "manipulability   min " << m.manipulability_min << " (margin " << m.manipulability_margin << ")\n"
            << "terminal error   " << m.terminal_position_error_m << " m, velocity " << m.terminal_velocity << "\n"
            << "plan in " << out << "\n";
  // The plan and the straight line to the same end point, tracked by the same controller.
  const PlanComparison comparison = comparePlanWithLine(s, plan);
  writePlanComparison(out, comparison);
  std::cout << "\n" << planComparisonMarkdown(comparison);
  return 0;
}

namespace {

/// `model` for a spatial scenario: rows x,y,z,qw,qx,qy,qz,q1..qn,vx,vy,vz,wx,wy,wz,
/// dq1..dqn,u1..un (ω in the body frame), the outputs over the 6 + n velocity coordinates.
/// The shortest text that reads back as x: the spatial model's columns are checked
/// against each other.
std::string shortest(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

int modelSpatial(const std::string& path, const SpatialSystem& sys) {
  const int n = sys.joints(), nq = sys.configurations(), nv = sys.dofs();
  std::vector<std::string> header;
  const auto rows = readNumericCsv(path, nq + nv + n, header);
  std::vector<std::string> cols{"x", "y", "z", "qw", "qx", "qy", "qz"};
  for (int i = 1; i <= n; ++i) cols.push_back("q" + std::to_string(i));
  for (const char* c : {"vx", "vy", "vz", "wx", "wy", "wz"}) cols.push_back(c);
  for (int i = 1; i <= n; ++i) cols.push_back("dq" + std::to_string(i));
  for (int i = 1; i <= n; ++i) cols.push_back("u" + std::to_string(i));
  // Every row is checked before anything is printed: bad input prints no table.
  for (size_t k = 0; k < rows.size(); ++k) {
    const std::string where = path + ": data row " + std::to_string(k + 1);
    for (size_t c = 0; c < rows[k].size(); ++c)
      if (!std::isfinite(rows[k][c])) throw InputError(where + ", column " + cols[c] + ": expected a finite number");
    const double norm = Eigen::Map<const Eigen::Vector4d>(rows[k].data() + 3).norm();
    if (std::abs(norm - 1.0) > 1e-9) {
      std::ostringstream os;
      os << std::setprecision(17) << where << ", columns qw,qx,qy,qz: expected a unit quaternion (norm 1 within 1e-9), got norm "
         << norm;
      throw InputError(os.str());
    }
  }
  for (int i = 0; i < nv; ++i) cols.push_back("qacc_" + std::to_string(i + 1));
  for (int i = 0; i < nv; ++i) cols.push_back("bias_" + std::to_string(i + 1));
  for (int i = 0; i < nv; ++i)
    for (int j = 0; j < nv; ++j) cols.push_back("M_" + std::to_string(i + 1) + "_" + std::to_string(j + 1));
  for (const char* c : {"x_ee", "y_ee", "z_ee", "px", "py", "pz", "Lx", "Ly", "Lz"}) cols.push_back(c);
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < n; ++c) cols.push_back("Jstar_" + std::to_string(r + 1) + "_" + std::to_string(c + 1));
  std::ostringstream os;
  for (size_t i = 0; i < cols.size(); ++i) os << (i ? "," : "") << cols[i];
  os << "\n";
  SpatialForwardDynamics fd(sys);
  VectorXd qacc;
  for (const auto& r : rows) {
    const Eigen::Map<const VectorXd> all(r.data(), r.size());
    const VectorXd q = all.segment(0, nq), v = all.segment(nq, nv), u = all.segment(nq + nv, n);
    fd.compute(q, v, u, qacc);
    const VectorXd bias = biasForces(sys, q, v);
    const MatrixXd M = massMatrix(sys, q);
    const Vector3d ee = kinematics(sys, q).ee;
    const SpatialMomentum p = momentum(sys, q, v);
    const MatrixXd J = dynamicJacobian(sys, q);
    for (size_t i = 0; i < r.size(); ++i) os << (i ? "," : "") << shortest(r[i]);
    for (int i = 0; i < nv; ++i) os << "," << shortest(qacc[i]);
    for (int i = 0; i < nv; ++i) os << "," << shortest(bias[i]);
    for (int i = 0; i < nv; ++i)
      for (int j = 0; j < nv; ++j) os << "," << shortest(M(i, j));
    for (const Vector3d& x : {ee, p.linear, p.angular})
      for (int k = 0; k < 3; ++k) os << "," << shortest(x[k]);
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < n; ++j) os << "," << shortest(J(i, j));
    os << "\n";
  }
  std::cout << os.str();
  return 0;
}

}  // namespace

int cmdModel(int argc, char** argv) {
  const Args a = Args::parse(argc, argv, {"states", "set"}, {});
  const Scenario s = loadScenario(a.scenarioPath(), a.sets);
  if (s.spatial) return modelSpatial(a.need("states"), *s.spatial);
  const SystemParams& sys = s.system;
  const int n = sys.joints(), nv = sys.dofs();
  std::vector<std::string> header;
  const auto rows = readNumericCsv(a.need("states"), 2 * nv + n, header);
  const std::vector<std::string> qn = [&] {
    std::vector<std::string> v{"x_s", "y_s", "th_s"};
    for (int i = 1; i <= n; ++i) v.push_back("q" + std::to_string(i));
    return v;
  }();
  std::vector<std::string> vn{"vx_s", "vy_s", "w_s"}, un;
  for (int i = 1; i <= n; ++i) { vn.push_back("dq" + std::to_string(i)); un.push_back("u" + std::to_string(i)); }
  std::ostringstream os;
  os << std::setprecision(12);
  auto cols = qn;
  cols.insert(cols.end(), vn.begin(), vn.end());
  cols.insert(cols.end(), un.begin(), un.end());
  for (int i = 0; i < nv; ++i) cols.push_back("qacc_" + std::to_string(i + 1));
  for (int i = 0; i < nv; ++i) cols.push_back("bias_" + std::to_string(i + 1));
  for (int i = 0; i < nv; ++i)
    for (int j = 0; j < nv; ++j) cols.push_back("M_" + std::to_string(i + 1) + "_" + std::to_string(j + 1));
  for (const char* c : {"x_ee", "y_ee", "px", "py", "Lz"}) cols.push_back(c);
  // J* at zero momentum (eq. 21), rows x, y (linear) then z (angular), columns the joints.
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < n; ++c) cols.push_back("Jstar_" + std::to_string(r + 1) + "_" + std::to_string(c + 1));
  for (size_t i = 0; i < cols.size(); ++i) os << (i ? "," : "") << cols[i];
  os << "\n";
  ForwardDynamics fd(sys);
  VectorXd qdd;
  for (const auto& r : rows) {
    const Eigen::Map<const VectorXd> all(r.data(), r.size());
    const VectorXd q = all.segment(0, nv), v = all.segment(nv, nv), u = all.segment(2 * nv, n);
    fd.compute(q, v, u, qdd);
    const VectorXd bias = biasForces(sys, q, v);
    const MatrixXd M = massMatrix(sys, q);
    const Vector2d ee = endEffector(sys, q);
    const Momentum p = momentum(sys, q, v);
    for (size_t i = 0; i < r.size(); ++i) os << (i ? "," : "") << r[i];
    for (int i = 0; i < nv; ++i) os << "," << qdd[i];
    for (int i = 0; i < nv; ++i) os << "," << bias[i];
    for (int i = 0; i < nv; ++i)
      for (int j = 0; j < nv; ++j) os << "," << M(i, j);
    os << "," << ee.x() << "," << ee.y() << "," << p.linear.x() << "," << p.linear.y() << "," << p.angular;
    const MatrixXd J = dynamicJacobian(sys, q);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < n; ++j) os << "," << J(i, j);
    os << "\n";
  }
  std::cout << os.str();
  return 0;
}

}  // namespace spacearm::cli
