#include <spacearm/ad.hpp>
#include <Eigen/Geometry>
#include <spacearm/nmpc.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/spatial_impl.hpp>
#include <spacearm/spatial_nmpc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <type_traits>
#include <utility>

namespace spacearm {

namespace sd = spatial_detail;

namespace {

constexpr int kChunk = 8;  ///< derivative directions per forward-AD pass (two for six joints)
using Dual = ad::Dual<kChunk>;

/// The RK4 stages' storage for one scalar type, reused from call to call.
template <class S>
struct Stages {
  sd::Vec<S> q0, v0, qs, vs, a1, a2, a3, a4, k1, k2, k3, k4;
};

/// `substeps` RK4 steps of h with u held, the quaternion scaled back to unit length after
/// each, as spatialRk4Step does.
template <class S>
void integrate(const SpatialSystem& sys, sd::Workspace<S>& ws, Stages<S>& b, sd::Vec<S>& q, sd::Vec<S>& v,
               const sd::Vec<S>& u, double h, int substeps) {
  const int n = sys.joints(), nq = sys.configurations(), nv = sys.dofs();
  for (sd::Vec<S>* p : {&b.k1, &b.k2, &b.k3, &b.k4}) p->resize(nq);
  for (sd::Vec<S>* p : {&b.a1, &b.a2, &b.a3, &b.a4}) p->resize(nv);
  for (int s = 0; s < substeps; ++s) {
    b.q0 = q;
    b.v0 = v;
    sd::forwardDynamics(sys, ws, b.q0, b.v0, u, b.a1);
    sd::configurationRate(n, b.q0, b.v0, b.k1);
    b.qs = b.q0 + (0.5 * h) * b.k1;
    b.vs = b.v0 + (0.5 * h) * b.a1;
    sd::forwardDynamics(sys, ws, b.qs, b.vs, u, b.a2);
    sd::configurationRate(n, b.qs, b.vs, b.k2);
    b.qs = b.q0 + (0.5 * h) * b.k2;
    b.vs = b.v0 + (0.5 * h) * b.a2;
    sd::forwardDynamics(sys, ws, b.qs, b.vs, u, b.a3);
    sd::configurationRate(n, b.qs, b.vs, b.k3);
    b.qs = b.q0 + h * b.k3;
    b.vs = b.v0 + h * b.a3;
    sd::forwardDynamics(sys, ws, b.qs, b.vs, u, b.a4);
    sd::configurationRate(n, b.qs, b.vs, b.k4);
    q = b.q0 + (h / 6.0) * (b.k1 + 2.0 * b.k2 + 2.0 * b.k3 + b.k4);
    v = b.v0 + (h / 6.0) * (b.a1 + 2.0 * b.a2 + 2.0 * b.a3 + b.a4);
    using std::sqrt;
    const S norm = sqrt(q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]);
    for (int k = 3; k < 7; ++k) q[k] = q[k] / norm;
  }
}

/// The end effector's position and velocity in the world frame: the links' angular
/// velocities and origins' velocities outwards from the satellite's.
template <class S>
void endEffectorOf(const SpatialSystem& sys, const sd::Vec<S>& q, const sd::Vec<S>& v, sd::Poses<S>& poses,
                   sd::V3<S>& position, sd::V3<S>& velocity) {
  sd::worldPoses(sys, q, poses);
  const int n = sys.joints();
  position = poses.p[n] + poses.R[n] * sys.ee.template cast<S>();
  sd::V3<S> w = poses.R[0] * sd::V3<S>(v[3], v[4], v[5]);  // ω of the satellite, world frame
  sd::V3<S> origin_velocity(v[0], v[1], v[2]);
  for (int b = 1; b <= n; ++b) {
    origin_velocity += w.cross(poses.p[b] - poses.p[b - 1]);
    w += (poses.R[b] * sys.links[b - 1].joint_axis.template cast<S>()) * v[5 + b];
  }
  velocity = origin_velocity + w.cross(position - poses.p[n]);
}

/// Calls f(std::integral_constant<int, M>) when m is one of the sizes Ms, else
/// f(std::integral_constant<int, 0>): kernels on the mass matrix's size (6 + n) are
/// compiled for the usual arms, so that their columns stay in registers.
template <class F, int... Ms>
void withSize(int m, std::integer_sequence<int, Ms...>, F&& f) {
  if (!((m == Ms && (f(std::integral_constant<int, Ms>{}), true)) || ...)) f(std::integral_constant<int, 0>{});
}
using MassMatrixSizes = std::integer_sequence<int, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18>;

/// C −= A B for column-major blocks of m rows (M = m, or 0 when m is not known at compile
/// time), one column of C at a time as a sum of A's columns.
template <int M>
void subtractProduct(int m, double* C, Eigen::Index ldc, const double* A, Eigen::Index lda, const double* B,
                     Eigen::Index ldb, Eigen::Index depth, Eigen::Index cols) {
  for (Eigen::Index j = 0; j < cols; ++j) {
    double* c = C + j * ldc;
    const double* b = B + j * ldb;
    if constexpr (M > 0) {
      using Column = Eigen::Matrix<double, M, 1>;
      Column acc = Eigen::Map<const Column>(c);
      for (Eigen::Index k = 0; k < depth; ++k) acc -= b[k] * Eigen::Map<const Column>(A + k * lda);
      Eigen::Map<Column> out(c);
      out = acc;
    } else {
      for (Eigen::Index k = 0; k < depth; ++k) {
        const double* a = A + k * lda;
        for (int r = 0; r < m; ++r) c[r] -= b[k] * a[r];
      }
    }
  }
}

/// C −= A B for small column-major blocks: at these sizes Eigen's general product spends
/// more in packing than in arithmetic, and its coefficient-wise one does not vectorize.
template <class DC, class DA, class DB>
void subtractProduct(Eigen::MatrixBase<DC>&& C, const Eigen::MatrixBase<DA>& A, const Eigen::MatrixBase<DB>& B) {
  const int m = static_cast<int>(A.rows());
  withSize(m, MassMatrixSizes{}, [&](auto size) {
    subtractProduct<decltype(size)::value>(m, C.derived().data(), C.derived().outerStride(), A.derived().data(),
                                           A.derived().outerStride(), B.derived().data(), B.derived().outerStride(),
                                           A.cols(), B.cols());
  });
}

/// Cholesky factor of a small symmetric positive definite matrix (the mass matrix), with
/// its solves as plain loops, for the same reason.
class SmallCholesky {
 public:
  void compute(const MatrixXd& A) {
    const int m = static_cast<int>(A.rows());
    L_ = A;
    inv_diag_.resize(m);
    for (int j = 0; j < m; ++j) {
      double d = L_(j, j);
      for (int k = 0; k < j; ++k) d -= L_(j, k) * L_(j, k);
      inv_diag_[j] = 1.0 / std::sqrt(d);
      for (int i = j + 1; i < m; ++i) {
        double t = L_(i, j);
        for (int k = 0; k < j; ++k) t -= L_(i, k) * L_(j, k);
        L_(i, j) = t * inv_diag_[j];
      }
    }
  }
  /// B ← A⁻¹ B.
  template <class Derived>
  void solveInPlace(Eigen::MatrixBase<Derived>&& B) const {
    const int m = static_cast<int>(L_.rows());
    withSize(m, MassMatrixSizes{}, [&](auto size) {
      solve<decltype(size)::value>(m, B.derived().data(), B.derived().outerStride(), B.cols());
    });
  }
  template <class Derived>
  void solveInPlace(Eigen::MatrixBase<Derived>& B) const {
    solveInPlace(std::move(B));
  }

 private:
  /// L y = b by L's columns, then Lᵀ x = y by L's columns as rows of Lᵀ, with B's columns
  /// held in registers when M = m is known at compile time (M = 0: not known).
  template <int M>
  void solve(int m, double* B, Eigen::Index ldb, Eigen::Index cols) const {
    if constexpr (M > 0) {
      Eigen::Index c = 0;
      for (; c + 4 <= cols; c += 4) substitute<M, 4>(B + c * ldb, ldb);
      for (; c + 2 <= cols; c += 2) substitute<M, 2>(B + c * ldb, ldb);
      for (; c < cols; ++c) substitute<M, 1>(B + c * ldb, ldb);
    } else {
      for (Eigen::Index c = 0; c < cols; ++c) substitute(m, B + c * ldb);
    }
  }
  /// W columns at a time, one vector lane each: the substitutions are chains of dependent
  /// operations, W of them side by side fill the pipeline. Each column sees the operations
  /// of the one-column loop below, in the same order.
  template <int M, int W>
  void substitute(double* B, Eigen::Index ldb) const {
    const double* L = L_.data();
    const double* inv = inv_diag_.data();
    double x[M][W];
    for (int i = 0; i < M; ++i)
      for (int w = 0; w < W; ++w) x[i][w] = B[w * ldb + i];
#pragma GCC unroll 18
    for (int i = 0; i < M; ++i) {
      for (int w = 0; w < W; ++w) x[i][w] *= inv[i];
#pragma GCC unroll 18
      for (int k = i + 1; k < M; ++k)
        for (int w = 0; w < W; ++w) x[k][w] -= L[i * M + k] * x[i][w];
    }
#pragma GCC unroll 18
    for (int i = M - 1; i >= 0; --i) {
      double t[W];
      for (int w = 0; w < W; ++w) t[w] = x[i][w];
#pragma GCC unroll 18
      for (int k = i + 1; k < M; ++k)
        for (int w = 0; w < W; ++w) t[w] -= L[i * M + k] * x[k][w];
      for (int w = 0; w < W; ++w) x[i][w] = t[w] * inv[i];
    }
    for (int i = 0; i < M; ++i)
      for (int w = 0; w < W; ++w) B[w * ldb + i] = x[i][w];
  }
  void substitute(int m, double* x) const {
    const double* L = L_.data();
    const double* inv = inv_diag_.data();
    for (int i = 0; i < m; ++i) {
      x[i] *= inv[i];
      for (int k = i + 1; k < m; ++k) x[k] -= L[i * m + k] * x[i];
    }
    for (int i = m - 1; i >= 0; --i) {
      double t = x[i];
      for (int k = i + 1; k < m; ++k) t -= L[i * m + k] * x[k];
      x[i] = t * inv[i];
    }
  }

  MatrixXd L_;  ///< lower factor; its upper part is unused
  VectorXd inv_diag_;
};

/// The sensitivities of RK4 steps, propagated stage by stage. At each stage
/// ∂v̇ = M⁻¹ (E ∂τ − ∂ID/∂q ∂q − ∂ID/∂v ∂v), with ID(q, v, v̇) the recursive Newton–Euler
/// inverse dynamics at the stage's own acceleration, M from the composite-rigid-body
/// algorithm and E putting the torques on the joints; ∂q̇ follows from
/// q̇ = (v_lin, ½ q ⊗ (0, ω), θ̇). Only the inverse dynamics is differentiated by forward AD
/// (the torques' part is M⁻¹ E alone): much cheaper than carrying all 13 + 3n directions
/// through the articulated-body recursion.
struct Sensitivities {
  MatrixXd X0, Xs, K[4];  ///< ∂x at the step's start and at a stage; the stages' ∂ẋ
  MatrixXd Dq, Dv, M, rhs;
  VectorXd zero, bias;
  Eigen::Matrix4d quat_rate;
  Eigen::Matrix<double, 4, 3> quat_omega;
  SmallCholesky cholesky;  ///< of M
  VectorXd q0, v0, qs, vs, k_q[4], k_v[4];
  sd::Vec<Dual> q, v, acc, force;
};

}  // namespace

struct SpatialShootingModel::Impl {
  SpatialSystem sys;
  double h;
  int substeps;
  bool orientations = false;
  Matrix3d ee_target = Matrix3d::Identity(), base_target = Matrix3d::Identity();
  sd::Workspace<double> ws;
  sd::Workspace<Dual> ws_dual;
  Stages<double> stages;
  sd::Poses<Dual> poses_dual;
  sd::Vec<Dual> q, v;
  Sensitivities sens;

  void inverseDynamicsJacobian(const VectorXd& q, const VectorXd& v, const VectorXd& a);
  void stage(const VectorXd& q, const VectorXd& v, const VectorXd& u, const MatrixXd& X, int j, bool from_identity);
  void stepWithSensitivities(VectorXd& q, VectorXd& v, const VectorXd& u, bool from_identity);
};

/// sens.Dq = ∂ID/∂q and sens.Dv = ∂ID/∂v at (q, v, a), a the forward dynamics' own
/// acceleration and sens.M the mass matrix at q. Without external forces the inverse
/// dynamics does not change when the satellite moves or the whole system drifts uniformly
/// (Galilean invariance): the columns of the satellite's position and linear velocity are
/// zero. Nor does it see the attitude except through the world-frame linear acceleration
/// p̈ (and its world-frame force, zero at a): turning the satellite by δφ in its own frame
/// changes it by M_{:,0:3} [p̈]× R δφ, and δφ = 2 Ξ(q̂)ᵀ δq / |q| for the quaternion q.
/// The 3 + 2n joint-angle and velocity directions left are differentiated by forward AD.
void SpatialShootingModel::Impl::inverseDynamicsJacobian(const VectorXd& q, const VectorXd& v, const VectorXd& a) {
  Sensitivities& S = sens;
  const int n = sys.joints(), nq = sys.configurations(), nv = sys.dofs();
  const int directions = n + nv - 3;
  S.q = q.cast<Dual>();
  S.v.resize(nv);
  S.force.resize(nv);
  S.acc = a.cast<Dual>();
  S.Dq.setZero(nv, nq);
  S.Dv.setZero(nv, nv);
  for (int base = 0; base < directions; base += kChunk) {
    auto seeded = [&](int direction, double value) {
      Dual d(value);
      if (direction >= base && direction < base + kChunk) d.der[direction - base] = 1.0;
      return d;
    };
    for (int i = 0; i < n; ++i) S.q[7 + i] = seeded(i, q[7 + i]);
    for (int i = 0; i < 3; ++i) S.v[i] = Dual(v[i]);
    for (int i = 3; i < nv; ++i) S.v[i] = seeded(n + i - 3, v[i]);
    sd::inverseDynamics(sys, ws_dual, S.q, S.v, S.acc, S.force);
    const int cols = std::min(kChunk, directions - base);
    for (int r = 0; r < nv; ++r) {
      for (int c = 0; c < cols; ++c) {
        const int direction = base + c;
        if (direction < n) {
          S.Dq(r, 7 + direction) = S.force[r].der[c];
        } else {
          S.Dv(r, 3 + direction - n) = S.force[r].der[c];
        }
      }
    }
  }
  const double norm = q.segment<4>(3).norm();
  const Eigen::Vector4d w = q.segment<4>(3) / norm;  // q̂ = (w, x, y, z)
  const Matrix3d R = sd::quaternionRotation<double>(w[0], w[1], w[2], w[3]);
  const Vector3d pdd = a.head<3>();
  Matrix3d pdd_cross;
  pdd_cross << 0, -pdd.z(), pdd.y(), pdd.z(), 0, -pdd.x(), -pdd.y(), pdd.x(), 0;
  Eigen::Matrix<double, 4, 3> xi;  // Ξ(q̂): δq̂ = ½ Ξ δφ
  xi << -w[1], -w[2], -w[3], w[0], -w[3], w[2], w[3], w[0], -w[1], -w[2], w[1], w[0];
  S.Dq.middleCols<4>(3).noalias() = (S.M.leftCols<3>() * (pdd_cross * R)) * ((2.0 / norm) * xi.transpose());
}

/// Stage j's rates into k_q[j], k_v[j] and their sensitivity into K[j], at the stage state
/// (q, v) of sensitivity X; `from_identity`: X is [I 0] (the first stage of a step that
/// starts the interval), whose products are the derivatives themselves.
void SpatialShootingModel::Impl::stage(const VectorXd& q, const VectorXd& v, const VectorXd& u, const MatrixXd& X,
                                       int j, bool from_identity) {
  Sensitivities& S = sens;
  const int n = sys.joints(), nq = sys.configurations(), nv = sys.dofs(), nx = nq + nv, cols = X.cols();
  S.k_q[j].resize(nq);
  sd::configurationRate(n, q, v, S.k_q[j]);
  // v̇ = M⁻¹ (E τ − h): h the bias forces, the inverse dynamics at zero acceleration; the
  // Cholesky factor of M serves the sensitivities too.
  sd::massMatrixCrba(sys, ws, q, S.M);
  S.cholesky.compute(S.M);
  S.zero.setZero(nv);
  S.bias.resize(nv);
  sd::inverseDynamics(sys, ws, q, v, S.zero, S.bias);
  S.k_v[j] = -S.bias;
  S.k_v[j].tail(n) += u;
  S.cholesky.solveInPlace(S.k_v[j]);
  inverseDynamicsJacobian(q, v, S.k_v[j]);
  // ∂v̇ = M⁻¹ (E ∂u − ∂ID/∂q ∂q − ∂ID/∂v ∂v). The position and linear velocity columns of
  // the derivatives are zero, and so are the rows of ∂q, ∂v below them in the columns of
  // the start's position and linear velocity (nothing else depends on those): the products
  // run over the attitude-and-joint columns and the angular-velocity-joint-rate-torque
  // columns only.
  S.rhs.resize(nv, cols);
  S.rhs.leftCols<3>().setZero();
  S.rhs.middleCols<3>(nq).setZero();
  const int first = 3, first_count = nq - 3, second = nq + 3, second_count = cols - nq - 3;
  if (from_identity) {
    S.rhs.middleCols(first, first_count) = -S.Dq.rightCols(nq - 3);
    S.rhs.middleCols(second, nv - 3) = -S.Dv.rightCols(nv - 3);
    S.rhs.rightCols(cols - nx).setZero();
  } else {
    for (const auto& [c0, count] : {std::pair{first, first_count}, std::pair{second, second_count}}) {
      S.rhs.middleCols(c0, count).setZero();
      subtractProduct(S.rhs.middleCols(c0, count), S.Dq.rightCols(nq - 3), X.block(3, c0, nq - 3, count));
      subtractProduct(S.rhs.middleCols(c0, count), S.Dv.rightCols(nv - 3), X.block(nq + 3, c0, nv - 3, count));
    }
  }
  S.rhs.bottomRightCorner(n, n).diagonal().array() += 1.0;  // E ∂u/∂u
  S.cholesky.solveInPlace(S.rhs.middleCols(first, first_count));
  S.cholesky.solveInPlace(S.rhs.middleCols(second, second_count));
  MatrixXd& K = S.K[j];
  K.resize(nx, cols);
  K.bottomRows(nv) = S.rhs;
  // Linear in v, except for the attitude's bilinear term.
  K.topRows(3) = X.middleRows(nq, 3);
  K.middleRows(7, n) = X.middleRows(nq + 6, n);
  const double wx = v[3], wy = v[4], wz = v[5], qw = q[3], qx = q[4], qy = q[5], qz = q[6];
  S.quat_rate << 0, -wx, -wy, -wz, wx, 0, wz, -wy, wy, -wz, 0, wx, wz, wy, -wx, 0;
  S.quat_omega << -qx, -qy, -qz, qw, -qz, qy, qz, qw, -qx, -qy, qx, qw;
  K.middleRows(3, 4).noalias() = (0.5 * S.quat_rate).lazyProduct(X.middleRows(3, 4));
  K.middleRows(3, 4).noalias() += (0.5 * S.quat_omega).lazyProduct(X.middleRows(nq + 3, 3));
}

/// One RK4 step of h, as integrate()'s, carrying the sensitivity sens.X0 along;
/// `from_identity`: sens.X0 is [I 0].
void SpatialShootingModel::Impl::stepWithSensitivities(VectorXd& q, VectorXd& v, const VectorXd& u, bool from_identity) {
  Sensitivities& S = sens;
  const double c[3] = {0.5 * h, 0.5 * h, h};
  S.q0 = q;
  S.v0 = v;
  stage(S.q0, S.v0, u, S.X0, 0, from_identity);
  for (int j = 1; j < 4; ++j) {
    S.qs = S.q0 + c[j - 1] * S.k_q[j - 1];
    S.vs = S.v0 + c[j - 1] * S.k_v[j - 1];
    S.Xs = S.X0 + c[j - 1] * S.K[j - 1];
    stage(S.qs, S.vs, u, S.Xs, j, false);
  }
  q = S.q0 + (h / 6.0) * (S.k_q[0] + 2.0 * S.k_q[1] + 2.0 * S.k_q[2] + S.k_q[3]);
  v = S.v0 + (h / 6.0) * (S.k_v[0] + 2.0 * S.k_v[1] + 2.0 * S.k_v[2] + S.k_v[3]);
  S.X0 += (h / 6.0) * (S.K[0] + 2.0 * S.K[1] + 2.0 * S.K[2] + S.K[3]);
  // The quaternion scaled back to unit length: ∂q̂ = (I − q̂ q̂ᵀ) ∂q / |q|.
  const double norm = q.segment<4>(3).norm();
  q.segment<4>(3) /= norm;
  const Eigen::Vector4d unit = q.segment<4>(3);
  const Eigen::Matrix4d project = (Eigen::Matrix4d::Identity() - unit * unit.transpose()) / norm;
  S.X0.middleRows(3, 4) = project.lazyProduct(S.X0.middleRows(3, 4)).eval();
}

SpatialShootingModel::SpatialShootingModel(const SpatialSystem& sys, double interval, int substeps, bool orientations)
    : impl_(new Impl{sys,
                     interval / substeps,
                     substeps,
                     orientations,
                     Matrix3d::Identity(),
                     Matrix3d::Identity(),
                     sd::Workspace<double>(sys),
                     sd::Workspace<Dual>(sys),
                     {},
                     {},
                     {},
                     {},
                     {}}) {}
void SpatialShootingModel::setOrientationTargets(const Matrix3d& end_effector, const Matrix3d& satellite) {
  impl_->ee_target = end_effector;
  impl_->base_target = satellite;
}
SpatialShootingModel::~SpatialShootingModel() = default;
int SpatialShootingModel::nx() const { return impl_->sys.configurations() + impl_->sys.dofs(); }
int SpatialShootingModel::nu() const { return impl_->sys.joints(); }
int SpatialShootingModel::ny() const { return 6 + 2 * impl_->sys.joints() + (impl_->orientations ? 6 : 0); }

void SpatialShootingModel::step(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd* Fx, MatrixXd* Fu) {
  Impl& m = *impl_;
  const int nq = m.sys.configurations(), nv = m.sys.dofs(), nx = nq + nv, nu = m.sys.joints();
  next.resize(nx);
  if (!Fx && !Fu) {
    VectorXd q = x.head(nq), v = x.tail(nv);
    integrate(m.sys, m.ws, m.stages, q, v, VectorXd(u), m.h, m.substeps);
    next << q, v;
    return;
  }
  Sensitivities& S = m.sens;
  S.X0.setZero(nx, nx + nu);
  S.X0.leftCols(nx).setIdentity();
  VectorXd q = x.head(nq), v = x.tail(nv);
  for (int s = 0; s < m.substeps; ++s) m.stepWithSensitivities(q, v, u, s == 0);
  next << q, v;
  if (Fx) *Fx = S.X0.leftCols(nx);
  if (Fu) *Fu = S.X0.rightCols(nu);
}

void SpatialShootingModel::output(const VectorXd& x, VectorXd& y, MatrixXd& Jy) {
  Impl& m = *impl_;
  const int n = m.sys.joints(), nq = m.sys.configurations(), nv = m.sys.dofs(), nx = nq + nv;
  const int ny = this->ny();
  y.resize(ny);
  Jy = MatrixXd::Zero(ny, nx);
  // The joint rates and angles are states (the orientations, when weighed, follow them).
  y.segment(6, n) = x.segment(nq + 6, n);
  y.segment(6 + n, n) = x.segment(7, n);
  for (int i = 0; i < n; ++i) {
    Jy(6 + i, nq + 6 + i) = 1.0;
    Jy(6 + n + i, 7 + i) = 1.0;
  }
  // The end effector's position and velocity and the orientations, by forward AD in chunks
  // of the attitude and joint angles. The satellite's position and linear velocity carry
  // the end effector's position and velocity along one to one and nothing else; and the
  // velocity is linear in the angular rates, whose columns are the lever arms below.
  for (int k = 0; k < 3; ++k) {
    Jy(k, k) = 1.0;
    Jy(3 + k, nq + k) = 1.0;
  }
  const int directions = nq - 3;  // states 3 … nq − 1
  m.q.resize(nq);
  m.v.resize(nv);
  for (int i = 0; i < nv; ++i) m.v[i] = Dual(x[nq + i]);
  sd::V3<Dual> position, velocity;
  for (int base = 0; base < directions; base += kChunk) {
    for (int i = 0; i < nq; ++i) m.q[i] = Dual(x[i]);
    const int cols = std::min(kChunk, directions - base);
    for (int c = 0; c < cols; ++c) m.q[3 + base + c].der[c] = 1.0;
    endEffectorOf(m.sys, m.q, m.v, m.poses_dual, position, velocity);
    auto put = [&](int row, const Dual& value) {
      y[row] = value.val;
      for (int c = 0; c < cols; ++c) Jy(row, 3 + base + c) = value.der[c];
    };
    for (int r = 0; r < 3; ++r) {
      put(r, position[r]);
      put(3 + r, velocity[r]);
    }
    if (m.orientations) {
      // ½ vee(E − Eᵀ) of E = R_targetᵀ R, for the end effector's last link and the satellite.
      const int first = 6 + 2 * n;
      for (const auto& [R, target, row] : {std::tuple{&m.poses_dual.R[n], &m.ee_target, first},
                                           std::tuple{&m.poses_dual.R[0], &m.base_target, first + 3}}) {
        const sd::M3<Dual> E = target->transpose() * *R;
        put(row, 0.5 * (E(2, 1) - E(1, 2)));
        put(row + 1, 0.5 * (E(0, 2) - E(2, 0)));
        put(row + 2, 0.5 * (E(1, 0) - E(0, 1)));
      }
    }
  }
  // ∂v_ee/∂ω = [R e_k ×] (r_ee − r_0) for the satellite's body rates, a_j × (r_ee − r_j) for
  // joint j's rate, a_j its axis and r_j its origin in the world frame.
  const sd::Poses<Dual>& poses = m.poses_dual;
  auto value = [](const auto& d) { return d.unaryExpr([](const Dual& x) { return x.val; }).eval(); };
  const Vector3d ee = value(position);
  const Matrix3d R0 = value(poses.R[0]);
  for (int k = 0; k < 3; ++k) Jy.block<3, 1>(3, nq + 3 + k) = R0.col(k).cross(ee - value(poses.p[0]));
  for (int j = 1; j <= n; ++j)
    Jy.block<3, 1>(3, nq + 5 + j) = (value(poses.R[j]) * m.sys.links[j - 1].joint_axis).cross(ee - value(poses.p[j]));
}

SpatialNmpcController::SpatialNmpcController(const SpatialSystem& model, const NmpcSettings& settings)
    : sys_(model), settings_(settings) {
  const NmpcSolverSpec& S = settings_.solver;
  const double interval = settings_.horizon / settings_.intervals;
  const NmpcWeights& W = settings_.weights;
  const bool orientations = W.ee_orientation > 0 || W.base_attitude > 0;
  if (const auto& target = settings_.ee_orientation_target) {
    requireUnitQuaternion("controller.ee_orientation_target", *target);
    if (!(W.ee_orientation > 0))
      throw InputError("controller.ee_orientation_target: holds the end effector only with "
                       "controller.weights.ee_orientation > 0, which is 0");
  }
  model_ = std::make_unique<SpatialShootingModel>(sys_, interval, S.substeps, orientations);
  if (S.threads < 1 || S.threads > 16)
    throw InputError("controller.solver.threads: expected 1 to 16, got " + std::to_string(S.threads));
  for (int t = 1; t < S.threads; ++t)
    more_models_.push_back(std::make_unique<SpatialShootingModel>(sys_, interval, S.substeps, orientations));
  if (S.method == "rti") {
    rti_ = std::make_unique<RtiSolver>();
    solver_ = makeSqpSolver();  // the first call converges from the cold start
  } else if (S.method == "sqp") {
    solver_ = makeSqpSolver();
  } else if (S.method == "ipopt") {
    solver_ = makeIpoptSolver(HessianKind::GaussNewton);
  } else {
    throw InputError("controller.solver.method: \"" + S.method + "\" is not one of ipopt, rti, sqp");
  }
  reset();
}

SpatialNmpcController::~SpatialNmpcController() = default;

void SpatialNmpcController::reset() {
  have_previous_ = false;
  have_targets_ = false;
  previous_time_ = 0;
  u_applied_ = VectorXd::Zero(sys_.joints());
}

void SpatialNmpcController::buildProblem(double t, const SpatialControlInput& in) {
  const int N = settings_.intervals, n = sys_.joints(), ny = model_->ny();
  const double dt = settings_.horizon / N;
  const NmpcWeights& W = settings_.weights;
  const Vector3d w_ee(W.ee_position.x(), W.ee_position.y(), W.ee_position_z);
  const Vector3d w_ee_velocity(W.ee_velocity.x(), W.ee_velocity.y(), W.ee_velocity_z);
  OcpProblem& p = problem_;
  p.model = model_.get();
  p.more_models.clear();
  for (auto& m : more_models_) p.more_models.push_back(m.get());
  p.N = N;
  p.y_ref.assign(N + 1, VectorXd::Zero(ny));
  p.wy.assign(N + 1, VectorXd::Zero(ny));
  p.u_ref.assign(N, VectorXd::Zero(n));
  for (int k = 1; k <= N; ++k) {
    const SpatialReferencePoint r = in.reference->at(t + k * dt);
    const double factor = k == N ? W.terminal : 1.0;
    VectorXd& yr = p.y_ref[k];
    VectorXd& w = p.wy[k];
    if (r.has_ee) {
      yr.head<3>() = r.p;
      yr.segment<3>(3) = r.v;
      w.head<3>() = w_ee * factor;
      w.segment<3>(3) = w_ee_velocity * factor;
    }
    w.segment(6, n).setConstant(W.joint_rates * factor);
    if (ny > 6 + 2 * n) {
      w.segment<3>(6 + 2 * n).setConstant(W.ee_orientation * factor);
      w.segment<3>(9 + 2 * n).setConstant(W.base_attitude * factor);
    }
    if (r.has_joints) {
      yr.segment(6, n) = r.dq;
      yr.tail(n) = r.q;
      // A joint-space reference is tracked in joint space with the position weight.
      if (!r.has_ee) w.tail(n).setConstant(w_ee.mean() * factor);
    }
  }
  p.wu = VectorXd::Constant(n, W.torques);
  p.wdu = VectorXd::Constant(n, W.torque_increments);
  p.wdu_first.resize(0);
  p.du_max.resize(0);
  p.du_max_first.resize(0);
  p.u_prev = u_applied_;
  p.u_max = sys_.torque_limit;
  p.u_min = -sys_.torque_limit;
}

ControlOutput SpatialNmpcController::compute(const SpatialControlInput& in) {
  const auto t_start = std::chrono::steady_clock::now();
  const int N = settings_.intervals;
  const double dt = settings_.horizon / N;
  VectorXd x0(model_->nx());
  x0 << in.state->q, in.state->v;
  const bool first = !have_previous_;
  if (!have_targets_) {
    // The orientations held: the end effector's target, else its orientation at the first
    // call, and the satellite's at the first call.
    const SpatialKinematics k = kinematics(sys_, in.state->q);
    Matrix3d ee_target = k.ee_rotation;
    if (const auto& q = settings_.ee_orientation_target)
      ee_target = sd::quaternionRotation<double>((*q)[0], (*q)[1], (*q)[2], (*q)[3]);
    model_->setOrientationTargets(ee_target, k.base_rotation);
    for (auto& m : more_models_) m->setOrientationTargets(ee_target, k.base_rotation);
    have_targets_ = true;
  }
  buildProblem(in.t, in);
  OcpProblem& p = problem_;
  p.x0 = x0;
  OcpIterate& guess = guess_;
  if (have_previous_) {
    guess = previous_;
    shiftPlan(guess, std::max(0.0, (in.t - previous_time_) / dt), *model_);
    // The real-time iteration prepares on the predicted initial state and embeds the
    // measured one in its feedback; the converged solvers start from the measurement.
    if (!rti_) guess.s[0] = x0;
  } else {
    guess = OcpIterate{};
    guess.s.assign(N + 1, x0);
    guess.u = p.u_ref;
    VectorXd next;
    for (int k = 0; k < N; ++k) {
      model_->step(guess.s[k], guess.u[k], next, nullptr, nullptr);
      guess.s[k + 1] = next.allFinite() ? next : guess.s[k];
    }
  }
  for (int k = 0; k < N; ++k) guess.u[k] = guess.u[k].cwiseMax(p.u_min).cwiseMin(p.u_max);

  ControlOutput out;
  solveNmpcCall(rti_.get(), *solver_, first, p, guess, x0, nmpcBudget(settings_.solver, first), t_start, out, previous_);
  have_previous_ = true;
  previous_time_ = in.t;
  u_applied_ = previous_.u[0].cwiseMax(p.u_min).cwiseMin(p.u_max);
  out.torque = u_applied_;
  out.predicted_ee_3d.reserve(previous_.s.size());
  for (const VectorXd& s : previous_.s)
    out.predicted_ee_3d.push_back(kinematics(sys_, s.head(sys_.configurations())).ee);
  return out;
}

}  // namespace spacearm
