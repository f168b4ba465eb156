#include <spacearm/dynamics.hpp>
#include <spacearm/msac.hpp>
#include <spacearm/scenario.hpp>

#include <Eigen/LU>
#include <Eigen/SVD>

#include <cmath>

namespace spacearm {

MsacJacobian msacJacobianFromString(const std::string& s) {
  if (s == "geometric_transpose") return MsacJacobian::GeometricTranspose;
  if (s == "geometric_inverse") return MsacJacobian::GeometricInverse;
  if (s == "dynamic_transpose") return MsacJacobian::DynamicTranspose;
  if (s == "dynamic_inverse") return MsacJacobian::DynamicInverse;
  throw InputError("controller.jacobian: expected one of \"geometric_transpose\", \"geometric_inverse\", "
                   "\"dynamic_transpose\", \"dynamic_inverse\", got \"" + s + "\"");
}

namespace {
const char* variantName(MsacJacobian v) {
  switch (v) {
    case MsacJacobian::GeometricTranspose: return "geometric_transpose";
    case MsacJacobian::GeometricInverse: return "geometric_inverse";
    case MsacJacobian::DynamicTranspose: return "dynamic_transpose";
    case MsacJacobian::DynamicInverse: return "dynamic_inverse";
  }
  return "?";
}
}  // namespace

MatrixXd msacMapping(const SystemParams& sys, const VectorXd& q, MsacJacobian variant, double damping) {
  const bool dynamic = variant == MsacJacobian::DynamicTranspose || variant == MsacJacobian::DynamicInverse;
  // Translational rows: the position task (2 x n).
  const MatrixXd J = (dynamic ? dynamicJacobian(sys, q) : manipulatorJacobian(sys, q)).topRows(2);
  if (variant == MsacJacobian::GeometricTranspose || variant == MsacJacobian::DynamicTranspose) return J.transpose();
  constexpr double eps = 0.1;
  const double smin = Eigen::JacobiSVD<MatrixXd>(J).singularValues().minCoeff();
  const double lambda2 = smin < eps ? damping * damping * (1.0 - (smin / eps) * (smin / eps)) : 0.0;
  const Eigen::Matrix2d JJt = J * J.transpose() + lambda2 * Eigen::Matrix2d::Identity();
  return J.transpose() * JJt.inverse();
}

MsacController::MsacController(const SystemParams& model, const MsacGains& gains, MsacJacobian variant,
                               bool use_feedforward)
    : sys_(model), gains_(gains), variant_(variant), feedforward_(use_feedforward) {
  reset();
}

std::string MsacController::name() const { return std::string("msac:") + variantName(variant_); }

void MsacController::reset() {
  kp_i_.setZero();
  kd_i_.setZero();
  last_t_ = -1;
}

ControlOutput MsacController::compute(const ControlInput& in) {
  const State& x = *in.state;
  const ReferencePoint& r = in.preview->front();
  const int n = sys_.joints();
  ControlOutput out;
  out.torque = VectorXd::Zero(n);
  if (feedforward_ && r.u_ff.size() == n) out.torque = r.u_ff;
  if (!r.has_ee) {
    out.message = "msac tracks end-effector references only";
    out.status = ControlStatus::SolverFailure;
    return out;
  }
  const Vector2d ep = r.p - endEffector(sys_, x.q);
  const Vector2d ev = r.v - endEffectorVelocity(sys_, x.q, x.v);
  const Vector2d ye = ev + gains_.alpha * ep;
  const MsacGains& g = gains_;
  // Integral adaptive gains: K̇_I = y_e eᵀ Γ_I − σ K_I, the leak integrated exactly.
  const double dt = last_t_ < 0 ? 0.0 : in.t - last_t_;
  last_t_ = in.t;
  const double leak = std::exp(-g.sigma * dt);
  kp_i_ = leak * kp_i_ + dt * g.gamma_pi * ye * ep.transpose();
  kd_i_ = leak * kd_i_ + dt * g.gamma_di * ye * ev.transpose();
  const Eigen::Matrix2d I = Eigen::Matrix2d::Identity();
  const Eigen::Matrix2d Kp = g.kp0 * I + g.gamma_pp * ye * ep.transpose() + kp_i_;
  const Eigen::Matrix2d Kd = g.kd0 * I + g.gamma_dp * ye * ev.transpose() + kd_i_;
  const Vector2d command = Kp * ep + Kd * ev;
  out.torque += msacMapping(sys_, x.q, variant_, g.damping) * command;  // eq. (20)
  out.extras = {Kp.norm(), Kd.norm()};
  return out;
}

}  // namespace spacearm
