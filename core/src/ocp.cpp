#include <spacearm/ocp.hpp>

namespace spacearm {

std::string toString(OcpStatus s) {
  switch (s) {
    case OcpStatus::Solved: return "solved";
    case OcpStatus::Acceptable: return "acceptable";
    case OcpStatus::IterationLimit: return "iteration_limit";
    case OcpStatus::TimeLimit: return "time_limit";
    case OcpStatus::Failed: return "failed";
    case OcpStatus::NonFinite: return "non_finite";
  }
  return "?";
}

namespace ocp {

VectorXd pack(const OcpIterate& it, int nx, int nu) {
  const int N = static_cast<int>(it.u.size());
  VectorXd z(variables(N, nx, nu));
  for (int k = 0; k < N; ++k) {
    z.segment(stateOffset(k, nx, nu), nx) = it.s[k];
    z.segment(controlOffset(k, nx, nu), nu) = it.u[k];
  }
  z.segment(stateOffset(N, nx, nu), nx) = it.s[N];
  return z;
}

void unpack(const VectorXd& z, int N, int nx, int nu, OcpIterate& it) {
  it.s.resize(N + 1);
  it.u.resize(N);
  for (int k = 0; k < N; ++k) {
    it.s[k] = z.segment(stateOffset(k, nx, nu), nx);
    it.u[k] = z.segment(controlOffset(k, nx, nu), nu);
  }
  it.s[N] = z.segment(stateOffset(N, nx, nu), nx);
}

double objective(const OcpProblem& p, const VectorXd& z) {
  const int nx = p.model->nx(), nu = p.model->nu();
  VectorXd y;
  MatrixXd Jy;
  double f = 0;
  for (int k = 1; k <= p.N; ++k) {
    p.model->output(z.segment(stateOffset(k, nx, nu), nx), y, Jy);
    const VectorXd e = y - p.y_ref[k];
    f += 0.5 * e.dot(p.wy[k].cwiseProduct(e));
  }
  for (int k = 0; k < p.N; ++k) {
    const VectorXd u = z.segment(controlOffset(k, nx, nu), nu);
    const VectorXd du = u - (k == 0 ? p.u_prev : VectorXd(z.segment(controlOffset(k - 1, nx, nu), nu)));
    const VectorXd eu = u - p.u_ref[k];
    f += 0.5 * eu.dot(p.wu.cwiseProduct(eu)) + 0.5 * du.dot(p.incrementWeight(k).cwiseProduct(du));
  }
  return f;
}

}  // namespace ocp
}  // namespace spacearm
