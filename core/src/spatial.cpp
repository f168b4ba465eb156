#include <spacearm/spatial.hpp>
#include <spacearm/spatial_impl.hpp>

#include "model_checks.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace spacearm {

namespace sd = spatial_detail;

double SpatialSystem::totalMass() const {
  double m = satellite.mass;
  for (const auto& l : links) m += l.mass;
  return m;
}

Matrix3d inertiaTensor(const Vector6d& e) {
  Matrix3d I;
  I << e[0], e[3], e[4], e[3], e[1], e[5], e[4], e[5], e[2];
  return I;
}

namespace {
using detail::fail;
using detail::positive;

template <typename V> void finite(const V& x, const std::string& name) {
  if (!x.allFinite()) fail(name + ": expected finite numbers");
}

void physicalInertia(const Vector6d& entries, const std::string& name) {
  finite(entries, name);
  const Eigen::SelfAdjointEigenSolver<Matrix3d> es(inertiaTensor(entries), Eigen::EigenvaluesOnly);
  const Vector3d m = es.eigenvalues();  // ascending
  std::ostringstream os;
  os << name << ": ";
  if (!(m[0] > 0)) {
    os << "expected a positive definite tensor, got principal moments (" << m[0] << ", " << m[1] << ", " << m[2] << ")";
    fail(os.str());
  }
  // A planar lamina has Izz = Ixx + Iyy exactly: allow round-off of the eigenvalues.
  if (m[2] > m[0] + m[1] + 1e-10 * m.sum()) {
    os << "principal moments (" << m[0] << ", " << m[1] << ", " << m[2]
       << ") violate the triangle inequality (each at most the sum of the other two)";
    fail(os.str());
  }
}
}  // namespace

void SpatialSystem::validate() const {
  positive(satellite.mass, "satellite.mass");
  physicalInertia(satellite.inertia, "satellite.inertia");
  if (links.empty()) fail("links: expected at least one link");
  for (size_t i = 0; i < links.size(); ++i) {
    const SpatialLink& L = links[i];
    const std::string p = "links." + std::to_string(i) + ".";
    finite(L.joint_origin, p + "joint_origin");
    finite(L.joint_axis, p + "joint_axis");
    if (std::abs(L.joint_axis.norm() - 1.0) > 1e-9) {
      std::ostringstream os;
      os << p << "joint_axis: expected a unit vector (|a| = 1 within 1e-9), got |a| = " << L.joint_axis.norm();
      fail(os.str());
    }
    positive(L.mass, p + "mass");
    finite(L.com, p + "com");
    physicalInertia(L.inertia, p + "inertia");
    if (!(L.armature >= 0) || !std::isfinite(L.armature)) fail(p + "armature: expected a non-negative drive inertia");
  }
  finite(ee, "ee");
  detail::checkTorqueLimits(torque_limit, joints());
}

namespace {
using detail::checkSize;
void checkState(const SpatialSystem& sys, const VectorXd& q, const VectorXd* v) {
  checkSize(q, sys.configurations(), "q");
  if (v) checkSize(*v, sys.dofs(), "v");
}
sd::Poses<double> poses(const SpatialSystem& sys, const VectorXd& q) {
  checkState(sys, q, nullptr);
  sd::Poses<double> p;
  sd::worldPoses(sys, q, p);
  return p;
}
}  // namespace

SpatialKinematics kinematics(const SpatialSystem& sys, const VectorXd& q) {
  const auto P = poses(sys, q);
  const int n = sys.joints();
  SpatialKinematics k;
  k.base = P.p[0];
  k.base_rotation = P.R[0];
  for (int b = 1; b <= n; ++b) {
    const SpatialLink& L = sys.links[b - 1];
    k.joints.push_back(P.p[b]);
    k.rotations.push_back(P.R[b]);
    k.axes.push_back(P.R[b] * L.joint_axis);
    k.coms.push_back(P.p[b] + P.R[b] * L.com);
  }
  k.ee = P.p[n] + P.R[n] * sys.ee;
  k.ee_rotation = P.R[n];
  return k;
}

Vector3d centreOfMass(const SpatialSystem& sys, const VectorXd& q) {
  const auto P = poses(sys, q);
  Vector3d c = sys.satellite.mass * P.p[0];
  for (int b = 1; b <= sys.joints(); ++b) c += sys.links[b - 1].mass * (P.p[b] + P.R[b] * sys.links[b - 1].com);
  return c / sys.totalMass();
}

Vector6d endEffectorVelocity(const SpatialSystem& sys, const VectorXd& q, const VectorXd& v) {
  checkState(sys, q, &v);
  const int n = sys.joints();
  sd::Workspace<double> ws(sys);
  sd::velocityPass(sys, ws, q, v);
  const Matrix3d Rn = poses(sys, q).R[n];
  const sd::SV<double>& t = ws.vel[n];
  Vector6d out;
  out << Rn * (t.lin + t.ang.cross(sys.ee)), Rn * t.ang;
  return out;
}

VectorXd configurationRate(const SpatialSystem& sys, const VectorXd& q, const VectorXd& v) {
  checkState(sys, q, &v);
  VectorXd qdot(sys.configurations());
  sd::configurationRate(sys.joints(), q, v, qdot);
  return qdot;
}

MatrixXd massMatrix(const SpatialSystem& sys, const VectorXd& q) {
  checkState(sys, q, nullptr);
  sd::Workspace<double> ws(sys);
  MatrixXd M;
  sd::massMatrixCrba(sys, ws, q, M);
  return M;
}

VectorXd inverseDynamics(const SpatialSystem& sys, const VectorXd& q, const VectorXd& v, const VectorXd& vdot) {
  checkState(sys, q, &v);
  checkSize(vdot, sys.dofs(), "vdot");
  sd::Workspace<double> ws(sys);
  VectorXd out(sys.dofs());
  sd::inverseDynamics(sys, ws, q, v, vdot, out);
  return out;
}

VectorXd biasForces(const SpatialSystem& sys, const VectorXd& q, const VectorXd& v) {
  return inverseDynamics(sys, q, v, VectorXd::Zero(sys.dofs()));
}

double kineticEnergy(const SpatialSystem& sys, const VectorXd& q, const VectorXd& v) {
  checkState(sys, q, &v);
  sd::Workspace<double> ws(sys);
  return sd::kineticEnergy(sys, ws, q, v);
}

SpatialMomentum momentum(const SpatialSystem& sys, const VectorXd& q, const VectorXd& v) {
  checkState(sys, q, &v);
  sd::Workspace<double> ws(sys);
  const sd::SV<double> h = sd::momentumAboutOrigin(sys, ws, q, v);
  return SpatialMomentum{h.lin, h.ang};
}

namespace {
/// J_M: the end effector's twist per joint rate with the satellite held (6 x n).
template <class Poses>
MatrixXd manipulatorJacobianAt(const SpatialSystem& sys, const Poses& P, const Vector3d& pee) {
  const int n = sys.joints();
  MatrixXd Jm(6, n);
  for (int b = 1; b <= n; ++b) {
    const Vector3d a = P.R[b] * sys.links[b - 1].joint_axis;
    Jm.col(b - 1) << a.cross(pee - P.p[b]), a;
  }
  return Jm;
}
}  // namespace

MatrixXd manipulatorJacobian(const SpatialSystem& sys, const VectorXd& q) {
  const auto P = poses(sys, q);
  return manipulatorJacobianAt(sys, P, P.p[sys.joints()] + P.R[sys.joints()] * sys.ee);
}

MatrixXd dynamicJacobian(const SpatialSystem& sys, const VectorXd& q) {
  checkState(sys, q, nullptr);
  sd::Workspace<double> ws(sys);
  sd::Poses<double> poses;
  return sd::generalizedJacobian(sys, ws, q, poses);
}

struct SpatialForwardDynamics::Impl {
  SpatialSystem sys;
  sd::Workspace<double> ws;
};

SpatialForwardDynamics::SpatialForwardDynamics(const SpatialSystem& sys)
    : impl_(new Impl{sys, sd::Workspace<double>(sys)}) {}
SpatialForwardDynamics::~SpatialForwardDynamics() = default;
SpatialForwardDynamics::SpatialForwardDynamics(SpatialForwardDynamics&&) noexcept = default;
SpatialForwardDynamics& SpatialForwardDynamics::operator=(SpatialForwardDynamics&&) noexcept = default;
const SpatialSystem& SpatialForwardDynamics::system() const { return impl_->sys; }

void SpatialForwardDynamics::compute(const VectorXd& q, const VectorXd& v, const VectorXd& u, VectorXd& vdot,
                                     const SpatialWrench& external) {
  const SpatialSystem& sys = impl_->sys;
  checkState(sys, q, &v);
  checkSize(u, sys.joints(), "u");
  vdot.resize(sys.dofs());
  sd::forwardDynamics(sys, impl_->ws, q, v, u, vdot, Vector3d(external.force), Vector3d(external.torque));
}

void spatialRk4Step(SpatialForwardDynamics& dyn, VectorXd& q, VectorXd& v, const VectorXd& u, double h,
                    const SpatialWrench& external) {
  // Classical RK4 on (q, v) with q̇ = [v_lin, ½ q ⊗ (0, w_b), θ̇], then the quaternion scaled
  // back to unit length. The rotation of a quaternion is computed scaled to unit length, so
  // the stages' slightly non-unit quaternions are exact rotations.
  //
  // Against a Lie-group step (Runge-Kutta-Munthe-Kaas: RK4 in the chart q0 ⊗ exp(Θ), Θ̇ by
  // dexp⁻¹ truncated at (1/12) Θ × (Θ × w), the quaternion by the exponential map), over
  // 100 s of the 6-DoF test arm (300 kg satellite) under sinusoidal torques of 0.05 M_jj:
  // largest momentum drift |ΔP| / |ΔL| (kg m/s, kg m²/s; |P0| = 21, |L0| = 11)
  //   h = 1 ms:   RK4 2.06e-11 / 1.01e-10   Lie 2.04e-11 / 1.01e-10
  //   h = 10 ms:  RK4 1.93e-7 / 7.8e-7      Lie 1.93e-7 / 8.6e-7
  //   h = 20 ms:  RK4 1.97e-6 / 7.7e-6      Lie 6.4e-6 / 2.3e-5
  // and with the satellite tumbling at 1 rad/s (20 s) equal to three digits; | |q| − 1 |
  // ≤ 2.2e-16 in every run for both. Equal or better, cheaper by 2-4 % and smooth for
  // automatic differentiation (no |Θ| at Θ = 0): RK4 it is.
  const int n = dyn.system().joints(), nq = dyn.system().configurations();
  thread_local VectorXd q0, v0, qs, vs, a1, a2, a3, a4, k1, k2, k3, k4;
  for (VectorXd* p : {&k1, &k2, &k3, &k4}) p->resize(nq);
  q0 = q;
  v0 = v;
  dyn.compute(q0, v0, u, a1, external);
  sd::configurationRate(n, q0, v0, k1);
  qs = q0 + (0.5 * h) * k1;
  vs = v0 + (0.5 * h) * a1;
  dyn.compute(qs, vs, u, a2, external);
  sd::configurationRate(n, qs, vs, k2);
  qs = q0 + (0.5 * h) * k2;
  vs = v0 + (0.5 * h) * a2;
  dyn.compute(qs, vs, u, a3, external);
  sd::configurationRate(n, qs, vs, k3);
  qs = q0 + h * k3;
  vs = v0 + h * a3;
  dyn.compute(qs, vs, u, a4, external);
  sd::configurationRate(n, qs, vs, k4);
  q = q0 + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  v = v0 + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
  q.segment<4>(3).normalize();
}

}  // namespace spacearm
