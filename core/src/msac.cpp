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

bool msacUsesDynamicJacobian(MsacJacobian v) {
  return v == MsacJacobian::DynamicTranspose || v == MsacJacobian::DynamicInverse;
}
bool msacUsesTranspose(MsacJacobian v) {
  return v == MsacJacobian::GeometricTranspose || v == MsacJacobian::DynamicTranspose;
}

MatrixXd msacMappingOf(const MatrixXd& J, bool transpose, double damping) {
  if (transpose) return J.transpose();
  constexpr double eps = 0.1;
  const double smin = Eigen::JacobiSVD<MatrixXd>(J).singularValues().minCoeff();
  const double lambda2 = smin < eps ? damping * damping * (1.0 - (smin / eps) * (smin / eps)) : 0.0;
  const MatrixXd JJt = J * J.transpose() + lambda2 * MatrixXd::Identity(J.rows(), J.rows());
  return J.transpose() * JJt.inverse();
}

MatrixXd msacMapping(const SystemParams& sys, const VectorXd& q, MsacJacobian variant, double damping) {
  // Translational rows: the position task (2 x n).
  const bool dynamic = msacUsesDynamicJacobian(variant);
  return msacMappingOf((dynamic ? dynamicJacobian(sys, q) : manipulatorJacobian(sys, q)).topRows(2),
                       msacUsesTranspose(variant), damping);
}

MatrixXd msacMapping(const SpatialSystem& sys, const VectorXd& q, MsacJacobian variant, double damping) {
  const bool dynamic = msacUsesDynamicJacobian(variant);
  return msacMappingOf((dynamic ? dynamicJacobian(sys, q) : manipulatorJacobian(sys, q)).topRows(3),
                       msacUsesTranspose(variant), damping);
}

MsacController::MsacController(const SystemParams& model, const MsacGains& gains, MsacJacobian variant,
                               bool use_feedforward)
    : sys_(model), gains_(gains), variant_(variant), feedforward_(use_feedforward), law_(gains) {}

std::string MsacController::name() const { return std::string("msac:") + variantName(variant_); }

void MsacController::reset() { law_.reset(); }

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
  double kp_norm = 0, kd_norm = 0;
  const Vector2d command = law_.command(in.t, ep, ev, &kp_norm, &kd_norm);
  out.torque += msacMapping(sys_, x.q, variant_, gains_.damping) * command;  // eq. (20)
  out.extras = {kp_norm, kd_norm};
  return out;
}

SpatialMsacController::SpatialMsacController(const SpatialSystem& model, const MsacSettings& settings)
    : sys_(model), variant_(msacJacobianFromString(settings.jacobian)), law_(settings.gains) {}

std::string SpatialMsacController::name() const { return std::string("msac:") + variantName(variant_); }

ControlOutput SpatialMsacController::compute(const SpatialControlInput& in) {
  const State& x = *in.state;
  const SpatialReferencePoint& r = in.preview->front();
  ControlOutput out;
  out.torque = VectorXd::Zero(sys_.joints());
  if (!r.has_ee) {
    out.message = "msac tracks end-effector references only";
    out.status = ControlStatus::SolverFailure;
    return out;
  }
  const Vector3d ep = r.p - kinematics(sys_, x.q).ee;
  const Vector3d ev = r.v - endEffectorVelocity(sys_, x.q, x.v).head<3>();
  double kp_norm = 0, kd_norm = 0;
  const Vector3d command = law_.command(in.t, ep, ev, &kp_norm, &kd_norm);
  out.torque = msacMapping(sys_, x.q, variant_, law_.gains().damping) * command;  // eq. (20)
  out.extras = {kp_norm, kd_norm};
  return out;
}

}  // namespace spacearm
