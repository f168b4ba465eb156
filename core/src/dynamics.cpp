#include <spacearm/dynamics.hpp>
#include <spacearm/dynamics_impl.hpp>

#include "model_checks.hpp"

#include <sstream>
#include <stdexcept>

namespace spacearm {

using detail::perp;
using detail::cross;

double SystemParams::totalMass() const {
  double m = satellite.mass;
  for (const auto& l : links) m += l.mass;
  return m;
}

void SystemParams::validate() const {
  using detail::fail;
  using detail::positive;
  positive(satellite.mass, "satellite.mass");
  positive(satellite.inertia, "satellite.inertia");
  if (!satellite.mount.allFinite()) fail("satellite.mount: expected finite numbers");
  if (links.empty()) fail("links: expected at least one link");
  for (size_t i = 0; i < links.size(); ++i) {
    const std::string p = "links." + std::to_string(i) + ".";
    positive(links[i].mass, p + "mass");
    positive(links[i].inertia, p + "inertia");
    positive(links[i].length, p + "length");
    if (!std::isfinite(links[i].com) || links[i].com < 0 || links[i].com > links[i].length) {
      std::ostringstream os;
      os << p << "com: expected a distance within the link [0, " << links[i].length << "], got " << links[i].com;
      fail(os.str());
    }
  }
  detail::checkTorqueLimits(torque_limit, joints());
}

namespace {
using detail::checkSize;
detail::Frames<double> frames(const SystemParams& sys, const VectorXd& q) {
  checkSize(q, sys.dofs(), "q");
  detail::Frames<double> fr;
  detail::computeFrames(sys, q, fr);
  return fr;
}
}  // namespace

Kinematics kinematics(const SystemParams& sys, const VectorXd& q) {
  const auto fr = frames(sys, q);
  Kinematics k;
  k.joints = fr.joint;
  k.coms = fr.com;
  k.angles = fr.angle;
  k.base = fr.base;
  k.base_angle = fr.base_angle;
  k.ee = fr.ee;
  return k;
}

Vector2d endEffector(const SystemParams& sys, const VectorXd& q) { return frames(sys, q).ee; }

Vector2d centreOfMass(const SystemParams& sys, const VectorXd& q) {
  const auto fr = frames(sys, q);
  Vector2d c = fr.base * sys.satellite.mass;
  for (int i = 0; i < sys.joints(); ++i) c += fr.com[i] * sys.links[i].mass;
  return c / sys.totalMass();
}

MatrixXd comJacobian(const SystemParams& sys, const VectorXd& q, int link) {
  if (link < 0 || link >= sys.joints()) throw std::invalid_argument("comJacobian: link index out of range");
  const auto fr = frames(sys, q);
  MatrixXd J = MatrixXd::Zero(2, sys.dofs());
  J.leftCols<2>().setIdentity();
  J.col(2) = perp<double>(fr.com[link] - fr.base);
  for (int j = 0; j <= link; ++j) J.col(3 + j) = perp<double>(fr.com[link] - fr.joint[j]);
  return J;
}

MatrixXd manipulatorJacobian(const SystemParams& sys, const VectorXd& q) {
  const auto fr = frames(sys, q);
  MatrixXd J(3, sys.joints());
  for (int j = 0; j < sys.joints(); ++j) {
    J.block<2, 1>(0, j) = perp<double>(fr.ee - fr.joint[j]);
    J(2, j) = 1.0;
  }
  return J;
}

MatrixXd satelliteJacobian(const SystemParams& sys, const VectorXd& q) {
  const auto fr = frames(sys, q);
  MatrixXd J = MatrixXd::Identity(3, 3);
  J.block<2, 1>(0, 2) = perp<double>(fr.ee - fr.base);
  return J;
}

MatrixXd dynamicJacobian(const SystemParams& sys, const VectorXd& q) {
  return detail::dynamicJacobianFromFrames<double>(sys, frames(sys, q), true);
}

MatrixXd massMatrixBlocks(const SystemParams& sys, const VectorXd& q) {
  const auto fr = frames(sys, q);
  const int n = sys.joints();
  const double mt = sys.totalMass();
  const Vector2d c = centreOfMass(sys, q);
  // eq. (4): A = (m_s + Σ m_i) 1;  eq. (5): B = (m_s + Σ m_i) r̃ (planar: k × (c − r_s)).
  const Eigen::Matrix2d A = mt * Eigen::Matrix2d::Identity();
  const Vector2d B = mt * perp<double>(c - fr.base);
  MatrixXd D = MatrixXd::Zero(2, n), F = MatrixXd::Zero(1, n), N = MatrixXd::Zero(n, n);
  double E = sys.satellite.inertia;
  for (int i = 0; i < n; ++i) {
    const LinkParams& L = sys.links[i];
    MatrixXd JT = MatrixXd::Zero(2, n);
    Eigen::RowVectorXd JR = Eigen::RowVectorXd::Zero(n);
    for (int j = 0; j <= i; ++j) {
      JT.col(j) = perp<double>(fr.com[i] - fr.joint[j]);
      JR[j] = 1.0;
    }
    const Vector2d ri = fr.com[i] - fr.base;
    D += L.mass * JT;                                                  // eq. (6)
    E += L.inertia + L.mass * ri.squaredNorm();                        // eq. (7)
    for (int j = 0; j < n; ++j) F(0, j) += L.inertia * JR[j] + L.mass * cross<double>(ri, JT.col(j));  // eq. (8)
    N += L.inertia * JR.transpose() * JR + L.mass * JT.transpose() * JT;                            // eq. (9)
  }
  MatrixXd M(n + 3, n + 3);  // eq. (3)
  M.topLeftCorner<2, 2>() = A;
  M.block<2, 1>(0, 2) = B;
  M.block(0, 3, 2, n) = D;
  M.block<1, 2>(2, 0) = B.transpose();
  M(2, 2) = E;
  M.block(2, 3, 1, n) = F;
  M.block(3, 0, n, 2) = D.transpose();
  M.block(3, 2, n, 1) = F.transpose();
  M.bottomRightCorner(n, n) = N;
  return M;
}

MatrixXd massMatrix(const SystemParams& sys, const VectorXd& q) {
  checkSize(q, sys.dofs(), "q");
  detail::Workspace<double> ws(sys.joints());
  MatrixXd M;
  detail::massMatrixCrba(sys, ws, q, M);
  return M;
}

VectorXd biasForces(const SystemParams& sys, const VectorXd& q, const VectorXd& v) {
  checkSize(q, sys.dofs(), "q");
  checkSize(v, sys.dofs(), "v");
  detail::Workspace<double> ws(sys.joints());
  VectorXd out(sys.dofs());
  detail::inverseDynamics(sys, ws, q, v, VectorXd::Zero(sys.dofs()), out);
  return out;
}

double kineticEnergy(const SystemParams& sys, const VectorXd& q, const VectorXd& v) {
  checkSize(v, sys.dofs(), "v");
  detail::Workspace<double> ws(sys.joints());
  detail::velocityPass(sys, q, v, ws);
  double T = 0;
  for (int b = 0; b <= sys.joints(); ++b) T += 0.5 * ws.vel[b].dot(ws.I[b] * ws.vel[b]);
  return T;
}

Momentum momentum(const SystemParams& sys, const VectorXd& q, const VectorXd& v) {
  checkSize(q, sys.dofs(), "q");
  checkSize(v, sys.dofs(), "v");
  detail::Workspace<double> ws(sys.joints());
  const Eigen::Vector3d h = detail::spatialMomentum(sys, ws, q, v);
  return Momentum{Vector2d(h[1], h[2]), h[0]};
}

Vector2d endEffectorVelocity(const SystemParams& sys, const VectorXd& q, const VectorXd& v) {
  checkSize(v, sys.dofs(), "v");
  const MatrixXd JS = satelliteJacobian(sys, q), JM = manipulatorJacobian(sys, q);
  return (JS * v.head<3>() + JM * v.tail(sys.joints())).head<2>();
}

struct ForwardDynamics::Impl {
  SystemParams sys;
  detail::Workspace<double> ws;
};

ForwardDynamics::ForwardDynamics(const SystemParams& sys) : impl_(new Impl{sys, detail::Workspace<double>(sys.joints())}) {}
ForwardDynamics::~ForwardDynamics() = default;
ForwardDynamics::ForwardDynamics(ForwardDynamics&&) noexcept = default;
ForwardDynamics& ForwardDynamics::operator=(ForwardDynamics&&) noexcept = default;
const SystemParams& ForwardDynamics::system() const { return impl_->sys; }

void ForwardDynamics::compute(const VectorXd& q, const VectorXd& v, const VectorXd& u, VectorXd& qdd,
                              const Wrench& external) {
  qdd.resize(impl_->sys.dofs());
  detail::forwardDynamics(impl_->sys, impl_->ws, q, v, u, qdd, Vector2d(external.force), external.torque);
}

}  // namespace spacearm
