#pragma once
/// Templated spatial free-floating dynamics. One implementation for any scalar S (double,
/// ad::Dual<N>). Parameters stay double; states, torques and results are S.
///
/// Featherstone's spatial algebra in body coordinates: a motion vector (ω; v) and a force
/// vector (n; f) of body b are in b's frame, about b's origin. Plücker transforms are kept
/// as a rotation and a translation and applied block-wise; no 6x6 transform is formed.
/// Bodies: 0 the satellite, 1..n the links; body b's parent is b − 1, b's joint is
/// links[b − 1], whose motion subspace in b's frame is (a; 0), a the joint axis.
#include <spacearm/ad.hpp>
#include <spacearm/spatial.hpp>

#include <Eigen/Core>
#include <cmath>
#include <vector>

namespace spacearm::spatial_detail {

using std::cos;
using std::sin;
using std::sqrt;

template <typename S> using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
template <typename S> using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <typename S> using V3 = Eigen::Matrix<S, 3, 1>;
template <typename S> using M3 = Eigen::Matrix<S, 3, 3>;
template <typename S> using M6 = Eigen::Matrix<S, 6, 6>;

/// A spatial motion (ang = ω, lin = v) or force (ang = n, lin = f) vector.
template <typename S>
struct SV {
  V3<S> ang, lin;
  static SV zero() { return SV{V3<S>::Zero(), V3<S>::Zero()}; }
  SV& operator+=(const SV& o) { ang += o.ang; lin += o.lin; return *this; }
  SV& operator-=(const SV& o) { ang -= o.ang; lin -= o.lin; return *this; }
  S dot(const SV& o) const { return ang.dot(o.ang) + lin.dot(o.lin); }
};

/// a × b, written out so that it inlines for dual numbers; a may be a constant (double)
/// vector, which halves the work of a dual product.
template <typename T, typename S> SPACEARM_AD_INLINE V3<S> cross(const Eigen::Matrix<T, 3, 1>& a, const V3<S>& b) {
  return V3<S>(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]);
}
/// a s for a constant vector a.
template <typename S> SPACEARM_AD_INLINE V3<S> scaled(const Vector3d& a, const S& s) {
  return V3<S>(a[0] * s, a[1] * s, a[2] * s);
}
/// aᵀ x for a constant vector a.
template <typename S> SPACEARM_AD_INLINE S dotConstant(const Vector3d& a, const V3<S>& x) {
  return a[0] * x[0] + a[1] * x[1] + a[2] * x[2];
}

/// Force cross product a ×* f.
template <typename S> inline SV<S> crossForce(const SV<S>& a, const SV<S>& f) {
  return SV<S>{cross(a.ang, f.ang) + cross(a.lin, f.lin), cross(a.ang, f.lin)};
}

template <typename S> inline M3<S> skew(const V3<S>& r) {
  M3<S> m;
  m << S(0.0), -r.z(), r.y(), r.z(), S(0.0), -r.x(), -r.y(), r.x(), S(0.0);
  return m;
}

/// A symmetric spatial inertia (rigid or articulated) [[A, B], [Bᵀ, C]]: (ω; v) ↦
/// (A ω + B v; Bᵀ ω + C v), A and C symmetric.
template <typename S>
struct Inertia {
  M3<S> A, B, C;
  /// Of a motion vector of any scalar T that S's products with it give (a constant
  /// rigid inertia times a dual velocity costs half a dual product).
  template <typename T>
  SV<T> operator*(const SV<T>& m) const {
    // Written out: Eigen's mixed-scalar products reduce through out-of-line sums.
    SV<T> out;
    for (int i = 0; i < 3; ++i) {
      out.ang[i] = A(i, 0) * m.ang[0] + A(i, 1) * m.ang[1] + A(i, 2) * m.ang[2] + B(i, 0) * m.lin[0] +
                   B(i, 1) * m.lin[1] + B(i, 2) * m.lin[2];
      out.lin[i] = B(0, i) * m.ang[0] + B(1, i) * m.ang[1] + B(2, i) * m.ang[2] + C(i, 0) * m.lin[0] +
                   C(i, 1) * m.lin[1] + C(i, 2) * m.lin[2];
    }
    return out;
  }
  template <typename T>
  Inertia<T> cast() const {
    return Inertia<T>{A.template cast<T>(), B.template cast<T>(), C.template cast<T>()};
  }
  /// Of a rigid body of mass m, tensor Ic about its centre of mass at c, about the origin.
  static Inertia rigid(double m, const Matrix3d& Ic, const Vector3d& c) {
    const Matrix3d cx = skew<double>(c);
    return Inertia{(Ic - m * cx * cx).template cast<S>(), (m * cx).template cast<S>(),
                   (m * Matrix3d::Identity()).template cast<S>()};
  }
};

/// Rotation by angle t about the unit axis a (Rodrigues).
template <typename S> inline M3<S> axisRotation(const Vector3d& a, const S& t) {
  const S c = cos(t), s = sin(t), k = 1.0 - c;
  const double x = a.x(), y = a.y(), z = a.z();
  M3<S> R;
  R(0, 0) = c + k * (x * x); R(0, 1) = k * (x * y) - s * z; R(0, 2) = k * (x * z) + s * y;
  R(1, 0) = k * (x * y) + s * z; R(1, 1) = c + k * (y * y); R(1, 2) = k * (y * z) - s * x;
  R(2, 0) = k * (x * z) - s * y; R(2, 1) = k * (y * z) + s * x; R(2, 2) = c + k * (z * z);
  return R;
}

/// The turn by (c, s) = (cos t, sin t) about e_K, in the plane of the coordinates I, J
/// that follow K cyclically: x ← R x, x ← Rᵀ x and M ← R M Rᵀ.
template <int K, typename S> inline void planeRotate(V3<S>& x, const S& c, const S& s) {
  constexpr int I = (K + 1) % 3, J = (K + 2) % 3;
  const S xi = x[I], xj = x[J];
  x[I] = c * xi - s * xj;
  x[J] = s * xi + c * xj;
}
template <int K, typename S> inline void planeRotateBack(V3<S>& x, const S& c, const S& s) {
  constexpr int I = (K + 1) % 3, J = (K + 2) % 3;
  const S xi = x[I], xj = x[J];
  x[I] = c * xi + s * xj;
  x[J] = c * xj - s * xi;
}
template <int K, typename S> inline void planeRotate(M3<S>& M, const S& c, const S& s) {
  constexpr int I = (K + 1) % 3, J = (K + 2) % 3;
  for (int col = 0; col < 3; ++col) {
    const S mi = M(I, col), mj = M(J, col);
    M(I, col) = c * mi - s * mj;
    M(J, col) = s * mi + c * mj;
  }
  for (int row = 0; row < 3; ++row) {
    const S mi = M(row, I), mj = M(row, J);
    M(row, I) = c * mi - s * mj;
    M(row, J) = s * mi + c * mj;
  }
}

/// M [r]× (row l: M's row l × r).
template <typename S> inline M3<S> timesSkew(const M3<S>& M, const V3<S>& r) {
  M3<S> P;
  for (int l = 0; l < 3; ++l) {
    P(l, 0) = M(l, 1) * r[2] - M(l, 2) * r[1];
    P(l, 1) = M(l, 2) * r[0] - M(l, 0) * r[2];
    P(l, 2) = M(l, 0) * r[1] - M(l, 1) * r[0];
  }
  return P;
}
/// [r]× M (column m: r × M's column m).
template <typename S> inline M3<S> skewTimes(const V3<S>& r, const M3<S>& M) {
  M3<S> P;
  for (int m = 0; m < 3; ++m) {
    P(0, m) = r[1] * M(2, m) - r[2] * M(1, m);
    P(1, m) = r[2] * M(0, m) - r[0] * M(2, m);
    P(2, m) = r[0] * M(1, m) - r[1] * M(0, m);
  }
  return P;
}

/// Plücker transform from a parent's frame to a child's, for a revolute joint: the child's
/// axes are the parent's turned by the joint rotation (R, child to parent coordinates),
/// its origin is at r in the parent's coordinates. A joint about a coordinate axis ±e_k,
/// the common case, is applied as a plane rotation by (c, s); any other axis through the
/// full matrix R.
template <typename S>
struct Xform {
  int k = -1;  ///< 0, 1, 2: about ±e_k; −1: a general axis
  S c, s;      ///< cos and sin of the turn about +e_k
  M3<S> R;     ///< general axis only
  Vector3d r;  ///< constant: the joint's origin

  void set(const Vector3d& axis, int kind, const S& angle, const Vector3d& origin) {
    k = kind;
    if (k >= 0) {
      c = cos(angle);
      s = axis[k] > 0 ? S(sin(angle)) : S(-sin(angle));
    } else {
      R = axisRotation<S>(axis, angle);
    }
    r = origin;
  }
  /// R x (child to parent coordinates).
  V3<S> rotate(V3<S> x) const {
    switch (k) {
      case 0: planeRotate<0>(x, c, s); return x;
      case 1: planeRotate<1>(x, c, s); return x;
      case 2: planeRotate<2>(x, c, s); return x;
      default: return R * x;
    }
  }
  /// Rᵀ x (parent to child coordinates).
  V3<S> rotateBack(V3<S> x) const {
    switch (k) {
      case 0: planeRotateBack<0>(x, c, s); return x;
      case 1: planeRotateBack<1>(x, c, s); return x;
      case 2: planeRotateBack<2>(x, c, s); return x;
      default: return R.transpose() * x;
    }
  }
  /// R M Rᵀ.
  M3<S> rotate(M3<S> M) const {
    switch (k) {
      case 0: planeRotate<0>(M, c, s); return M;
      case 1: planeRotate<1>(M, c, s); return M;
      case 2: planeRotate<2>(M, c, s); return M;
      default: return R * M * R.transpose();
    }
  }
  /// Parent motion vector to child coordinates.
  SV<S> motion(const SV<S>& m) const { return SV<S>{rotateBack(m.ang), rotateBack(m.lin - cross(r, m.ang))}; }
  /// Child force vector to parent coordinates (Xᵀ f).
  SV<S> forceToParent(const SV<S>& f) const {
    const V3<S> fl = rotate(f.lin);
    return SV<S>{rotate(f.ang) + cross(r, fl), fl};
  }
  /// Adds the child inertia I in parent coordinates (Xᵀ I X) to P: rotate the blocks,
  /// then shift them by r. With rx = [r]×: A' = A − B rx + rx Bᵀ − rx C rx,
  /// B' = B + rx C, C' = C, where rx Bᵀ = −(B rx)ᵀ since rxᵀ = −rx.
  void addToParent(const Inertia<S>& I, Inertia<S>& P) const {
    const M3<S> A = rotate(I.A), B = rotate(I.B), C = rotate(I.C);
    const V3<S> rs = r.template cast<S>();
    const M3<S> rxC = skewTimes<S>(rs, C), Brx = timesSkew<S>(B, rs), rxCrx = timesSkew<S>(rxC, rs);
    P.A += A - Brx - Brx.transpose() - rxCrx;
    P.B += B + rxC;
    P.C += C;
  }
};

/// Rotation of the quaternion (w, x, y, z), scaled to unit length (so it is exact for a
/// quaternion that has drifted off the sphere, and smooth in all four components).
template <typename S> inline M3<S> quaternionRotation(const S& w, const S& x, const S& y, const S& z) {
  const S s = 2.0 / (w * w + x * x + y * y + z * z);
  M3<S> R;
  R(0, 0) = 1.0 - s * (y * y + z * z); R(0, 1) = s * (x * y - w * z); R(0, 2) = s * (x * z + w * y);
  R(1, 0) = s * (x * y + w * z); R(1, 1) = 1.0 - s * (x * x + z * z); R(1, 2) = s * (y * z - w * x);
  R(2, 0) = s * (x * z - w * y); R(2, 1) = s * (y * z + w * x); R(2, 2) = 1.0 - s * (x * x + y * y);
  return R;
}

/// Scratch of the recursions, made once per system and scalar. Index b = body.
template <typename S>
struct Workspace {
  std::vector<Inertia<double>> I;  ///< rigid inertias in the bodies' own frames (constant)
  std::vector<Xform<S>> X;    ///< X[b]: parent of b → b (X[0] unused)
  std::vector<SV<S>> vel, c, pA, acc, U;
  std::vector<Inertia<S>> IA;
  std::vector<S> Dinv, u;
  std::vector<int> axis_kind;  ///< per body: k if the joint axis is ±e_k, else −1
  M3<S> R0;    ///< satellite frame → world
  V3<S> vb;    ///< satellite centre-of-mass velocity in the satellite frame
  Workspace() = default;
  explicit Workspace(const SpatialSystem& sys) { reset(sys); }
  void reset(const SpatialSystem& sys) {
    const int n = sys.joints();
    I.resize(n + 1);
    I[0] = Inertia<double>::rigid(sys.satellite.mass, inertiaTensor(sys.satellite.inertia), Vector3d::Zero());
    for (int b = 1; b <= n; ++b) {
      const SpatialLink& L = sys.links[b - 1];
      I[b] = Inertia<double>::rigid(L.mass, inertiaTensor(L.inertia), L.com);
    }
    X.resize(n + 1);
    axis_kind.assign(n + 1, -1);
    for (int b = 1; b <= n; ++b) {
      const Vector3d& a = sys.links[b - 1].joint_axis;
      for (int k = 0; k < 3; ++k)
        if (std::abs(a[k]) == 1.0 && a[(k + 1) % 3] == 0.0 && a[(k + 2) % 3] == 0.0) axis_kind[b] = k;
    }
    for (auto* p : {&vel, &c, &pA, &acc, &U}) p->resize(n + 1);
    IA.resize(n + 1);
    Dinv.resize(n + 1);
    u.resize(n + 1);
  }
};

/// Fills the transforms, the satellite's rotation and the bodies' velocities and
/// velocity-product accelerations c_b = v_b ×ₘ s_b θ̇_b.
template <typename S, typename Q, typename V>
void velocityPass(const SpatialSystem& sys, Workspace<S>& ws, const Q& q, const V& v) {
  const int n = sys.joints();
  ws.R0 = quaternionRotation<S>(q[3], q[4], q[5], q[6]);
  ws.vb = ws.R0.transpose() * V3<S>(v[0], v[1], v[2]);
  ws.vel[0] = SV<S>{V3<S>(v[3], v[4], v[5]), ws.vb};
  ws.c[0] = SV<S>::zero();
  for (int b = 1; b <= n; ++b) {
    const SpatialLink& L = sys.links[b - 1];
    Xform<S>& X = ws.X[b];
    X.set(L.joint_axis, ws.axis_kind[b], S(q[6 + b]), L.joint_origin);
    const V3<S> sq = scaled(L.joint_axis, S(v[5 + b]));
    SV<S> vel = X.motion(ws.vel[b - 1]);
    vel.ang += sq;
    ws.vel[b] = vel;
    ws.c[b] = SV<S>{cross(vel.ang, sq), cross(vel.lin, sq)};
  }
}

/// Solves A x = b for the symmetric positive definite 6x6 inertia A by Cholesky.
template <typename S> inline SV<S> solveInertia(const Inertia<S>& I, const SV<S>& rhs) {
  M6<S> A;
  A.template topLeftCorner<3, 3>() = I.A;
  A.template topRightCorner<3, 3>() = I.B;
  A.template bottomLeftCorner<3, 3>() = I.B.transpose();
  A.template bottomRightCorner<3, 3>() = I.C;
  S y[6], L[6][6], inv[6];
  for (int j = 0; j < 6; ++j) {
    S d = A(j, j);
    for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k];
    L[j][j] = sqrt(d);
    inv[j] = 1.0 / L[j][j];
    for (int i = j + 1; i < 6; ++i) {
      S t = A(i, j);
      for (int k = 0; k < j; ++k) t -= L[i][k] * L[j][k];
      L[i][j] = t * inv[j];
    }
  }
  const S b[6] = {rhs.ang[0], rhs.ang[1], rhs.ang[2], rhs.lin[0], rhs.lin[1], rhs.lin[2]};
  for (int i = 0; i < 6; ++i) {
    S t = b[i];
    for (int k = 0; k < i; ++k) t -= L[i][k] * y[k];
    y[i] = t * inv[i];
  }
  for (int i = 5; i >= 0; --i) {
    S t = y[i];
    for (int k = i + 1; k < 6; ++k) t -= L[k][i] * y[k];
    y[i] = t * inv[i];
  }
  return SV<S>{V3<S>(y[0], y[1], y[2]), V3<S>(y[3], y[4], y[5])};
}

/// Articulated-body algorithm, floating base. The external force and torque act on the
/// satellite at its centre of mass, in world coordinates. \param[out] vdot size 6 + n.
template <typename S, typename Q, typename V, typename U, typename A>
void forwardDynamics(const SpatialSystem& sys, Workspace<S>& ws, const Q& q, const V& v, const U& tau, A& vdot,
                     const V3<S>& ext_force = V3<S>::Zero(), const V3<S>& ext_torque = V3<S>::Zero()) {
  const int n = sys.joints();
  velocityPass(sys, ws, q, v);
  for (int b = 0; b <= n; ++b) {
    ws.IA[b] = ws.I[b].template cast<S>();
    ws.pA[b] = crossForce<S>(ws.vel[b], ws.I[b] * ws.vel[b]);
  }
  ws.pA[0] -= SV<S>{ws.R0.transpose() * ext_torque, ws.R0.transpose() * ext_force};
  for (int b = n; b >= 1; --b) {
    const Vector3d& a = sys.links[b - 1].joint_axis;
    const Inertia<S>& IA = ws.IA[b];
    // U = IA s, s = (a; 0).
    SV<S>& Ub = ws.U[b];
    const V3<S> as = a.template cast<S>();
    Ub.ang = IA.A * as;
    Ub.lin = IA.B.transpose() * as;
    ws.Dinv[b] = 1.0 / (Ub.ang.dot(as) + sys.links[b - 1].armature);
    ws.u[b] = S(tau[b - 1]) - ws.pA[b].ang.dot(as);
    const V3<S> Ua = Ub.ang * ws.Dinv[b], Ul = Ub.lin * ws.Dinv[b];
    Inertia<S> Ia{IA.A - Ua * Ub.ang.transpose(), IA.B - Ua * Ub.lin.transpose(), IA.C - Ul * Ub.lin.transpose()};
    SV<S> pa = ws.pA[b];
    pa += Ia * ws.c[b];
    pa.ang += Ua * ws.u[b];
    pa.lin += Ul * ws.u[b];
    ws.X[b].addToParent(Ia, ws.IA[b - 1]);
    ws.pA[b - 1] += ws.X[b].forceToParent(pa);
  }
  SV<S> a0 = solveInertia<S>(ws.IA[0], ws.pA[0]);
  a0.ang = -a0.ang;
  a0.lin = -a0.lin;
  ws.acc[0] = a0;
  for (int b = 1; b <= n; ++b) {
    const Vector3d& a = sys.links[b - 1].joint_axis;
    SV<S> ab = ws.X[b].motion(ws.acc[b - 1]);
    ab += ws.c[b];
    const S qdd = (ws.u[b] - ws.U[b].dot(ab)) * ws.Dinv[b];
    vdot[5 + b] = qdd;
    ab.ang += a.template cast<S>() * qdd;
    ws.acc[b] = ab;
  }
  // The satellite's spatial acceleration in its frame is (ẇ_b; Rᵀ p̈ − w_b × v_b).
  const V3<S> w(v[3], v[4], v[5]);
  const V3<S> pdd = ws.R0 * (a0.lin + cross(w, ws.vb));
  for (int k = 0; k < 3; ++k) {
    vdot[k] = pdd[k];
    vdot[3 + k] = a0.ang[k];
  }
}

/// Recursive Newton-Euler: Q = M(q) v̇ + C(q, v) v. \param[out] out size 6 + n.
template <typename S, typename Q, typename V, typename A, typename T>
void inverseDynamics(const SpatialSystem& sys, Workspace<S>& ws, const Q& q, const V& v, const A& vdot, T& out) {
  const int n = sys.joints();
  velocityPass(sys, ws, q, v);
  const V3<S> w(v[3], v[4], v[5]);
  ws.acc[0] = SV<S>{V3<S>(vdot[3], vdot[4], vdot[5]),
                    ws.R0.transpose() * V3<S>(vdot[0], vdot[1], vdot[2]) - cross(w, ws.vb)};
  for (int b = 1; b <= n; ++b) {
    SV<S> ab = ws.X[b].motion(ws.acc[b - 1]);
    ab += ws.c[b];
    ab.ang += scaled(sys.links[b - 1].joint_axis, S(vdot[5 + b]));
    ws.acc[b] = ab;
  }
  for (int b = 0; b <= n; ++b) {
    ws.pA[b] = ws.I[b] * ws.acc[b];
    ws.pA[b] += crossForce<S>(ws.vel[b], ws.I[b] * ws.vel[b]);
  }
  for (int b = n; b >= 1; --b) {
    out[5 + b] = dotConstant(sys.links[b - 1].joint_axis, ws.pA[b].ang) + sys.links[b - 1].armature * S(vdot[5 + b]);
    ws.pA[b - 1] += ws.X[b].forceToParent(ws.pA[b]);
  }
  const V3<S> f = ws.R0 * ws.pA[0].lin;
  for (int k = 0; k < 3; ++k) {
    out[k] = f[k];
    out[3 + k] = ws.pA[0].ang[k];
  }
}

/// Composite-rigid-body algorithm. \param[out] M (6 + n) x (6 + n).
template <typename S, typename Q>
void massMatrixCrba(const SpatialSystem& sys, Workspace<S>& ws, const Q& q, Mat<S>& M) {
  const int n = sys.joints(), nv = 6 + n;
  const Vec<S> zero = Vec<S>::Zero(nv);
  velocityPass(sys, ws, q, zero);
  M.resize(nv, nv);
  for (int b = 0; b <= n; ++b) ws.IA[b] = ws.I[b].template cast<S>();
  for (int b = n; b >= 1; --b) ws.X[b].addToParent(ws.IA[b], ws.IA[b - 1]);
  const M3<S>& R = ws.R0;
  for (int b = 1; b <= n; ++b) {
    // The force that a unit rate of joint b needs, carried to the bodies towards the base.
    const V3<S> a = sys.links[b - 1].joint_axis.template cast<S>();
    SV<S> F{ws.IA[b].A * a, ws.IA[b].B.transpose() * a};
    for (int k = b; k >= 1; --k) {
      const S m = F.ang.dot(sys.links[k - 1].joint_axis.template cast<S>()) + (k == b ? sys.links[b - 1].armature : 0.0);
      M(5 + b, 5 + k) = m;
      M(5 + k, 5 + b) = m;
      F = ws.X[k].forceToParent(F);
    }
    const V3<S> fl = R * F.lin;
    for (int k = 0; k < 3; ++k) {
      M(k, 5 + b) = fl[k];
      M(5 + b, k) = fl[k];
      M(3 + k, 5 + b) = F.ang[k];
      M(5 + b, 3 + k) = F.ang[k];
    }
  }
  // Base block from the satellite's motion subspace (w; Rᵀ v_lin).
  const Inertia<S>& Ic = ws.IA[0];
  M.template block<3, 3>(0, 0) = R * Ic.C * R.transpose();
  M.template block<3, 3>(0, 3) = R * Ic.B.transpose();
  M.template block<3, 3>(3, 0) = Ic.B * R.transpose();
  M.template block<3, 3>(3, 3) = Ic.A;
}

/// Kinetic energy Σ ½ v_bᵀ I_b v_b.
template <typename S, typename Q, typename V>
S kineticEnergy(const SpatialSystem& sys, Workspace<S>& ws, const Q& q, const V& v) {
  velocityPass(sys, ws, q, v);
  S T(0.0);
  for (int b = 0; b <= sys.joints(); ++b) T += 0.5 * ws.vel[b].dot(ws.I[b] * ws.vel[b]);
  for (int b = 1; b <= sys.joints(); ++b) T += 0.5 * sys.links[b - 1].armature * v[5 + b] * v[5 + b];
  return T;
}

/// Total momentum (angular about the world origin; linear), world frame.
template <typename S, typename Q, typename V>
SV<S> momentumAboutOrigin(const SpatialSystem& sys, Workspace<S>& ws, const Q& q, const V& v) {
  velocityPass(sys, ws, q, v);
  const int n = sys.joints();
  SV<S> h = ws.I[n] * ws.vel[n];
  for (int b = n; b >= 1; --b) {
    h = ws.X[b].forceToParent(h);
    h += ws.I[b - 1] * ws.vel[b - 1];
  }
  const V3<S> p0(q[0], q[1], q[2]);
  const V3<S> L = ws.R0 * h.lin;
  return SV<S>{ws.R0 * h.ang + cross(p0, L), L};
}

/// World poses: R[b] body b's frame → world, p[b] its origin; b = 0 the satellite.
template <typename S>
struct Poses {
  std::vector<M3<S>> R;
  std::vector<V3<S>> p;
};
template <typename S, typename Q>
void worldPoses(const SpatialSystem& sys, const Q& q, Poses<S>& out) {
  const int n = sys.joints();
  out.R.resize(n + 1);
  out.p.resize(n + 1);
  out.R[0] = quaternionRotation<S>(q[3], q[4], q[5], q[6]);
  out.p[0] = V3<S>(q[0], q[1], q[2]);
  for (int b = 1; b <= n; ++b) {
    const SpatialLink& L = sys.links[b - 1];
    out.p[b] = out.p[b - 1] + out.R[b - 1] * L.joint_origin.template cast<S>();
    out.R[b] = out.R[b - 1] * axisRotation<S>(L.joint_axis, S(q[6 + b]));
  }
}

/// Solves A X = B for a symmetric positive definite A by Cholesky, written out so that it
/// holds for any scalar.
template <typename S>
Mat<S> solveSpd(Mat<S> A, Mat<S> B) {
  using std::sqrt;
  const int m = static_cast<int>(A.rows());
  for (int j = 0; j < m; ++j) {
    S d = A(j, j);
    for (int k = 0; k < j; ++k) d -= A(j, k) * A(j, k);
    A(j, j) = sqrt(d);
    for (int i = j + 1; i < m; ++i) {
      S x = A(i, j);
      for (int k = 0; k < j; ++k) x -= A(i, k) * A(j, k);
      A(i, j) = x / A(j, j);
    }
  }
  for (int c = 0; c < B.cols(); ++c) {
    for (int i = 0; i < m; ++i) {
      for (int k = 0; k < i; ++k) B(i, c) -= A(i, k) * B(k, c);
      B(i, c) = B(i, c) / A(i, i);
    }
    for (int i = m - 1; i >= 0; --i) {
      for (int k = i + 1; k < m; ++k) B(i, c) -= A(k, i) * B(k, c);
      B(i, c) = B(i, c) / A(i, i);
    }
  }
  return B;
}

/// The generalized Jacobian J* (Umetani and Yoshida; 6 x n, rows: the end effector's linear
/// then angular velocity in the world frame) at zero momentum: the manipulator's Jacobian
/// less the satellite's motion, v_base = −M_bb⁻¹ M_bθ θ̇ (the first six rows of M v, the
/// momentum, vanish). Fills `poses` on the way.
template <typename S, typename Q>
Mat<S> generalizedJacobian(const SpatialSystem& sys, Workspace<S>& ws, const Q& q, Poses<S>& poses) {
  const int n = sys.joints();
  Mat<S> M;
  massMatrixCrba(sys, ws, q, M);
  const Mat<S> base_per_joint = solveSpd<S>(M.topLeftCorner(6, 6), M.topRightCorner(6, n));
  worldPoses(sys, q, poses);
  const V3<S> pee = poses.p[n] + poses.R[n] * sys.ee.template cast<S>();
  const V3<S> arm = pee - poses.p[0];
  Mat<S> J(6, n);
  for (int j = 0; j < n; ++j) {
    const V3<S> a = poses.R[j + 1] * sys.links[j].joint_axis.template cast<S>();
    const V3<S> v_base(base_per_joint(0, j), base_per_joint(1, j), base_per_joint(2, j));
    const V3<S> w_base = poses.R[0] * V3<S>(base_per_joint(3, j), base_per_joint(4, j), base_per_joint(5, j));
    const V3<S> linear = cross(a, V3<S>(pee - poses.p[j + 1])) - v_base - cross(w_base, arm);
    const V3<S> angular = a - w_base;
    for (int k = 0; k < 3; ++k) {
      J(k, j) = linear[k];
      J(3 + k, j) = angular[k];
    }
  }
  return J;
}

/// q̇ from v: [v_lin, ½ q ⊗ (0, w_b), θ̇]. \param[out] qdot size 7 + n.
template <typename Q, typename V, typename O>
void configurationRate(int n, const Q& q, const V& v, O& qdot) {
  for (int k = 0; k < 3; ++k) qdot[k] = v[k];
  const auto &qw = q[3], &qx = q[4], &qy = q[5], &qz = q[6];
  const auto &wx = v[3], &wy = v[4], &wz = v[5];
  qdot[3] = 0.5 * (-qx * wx - qy * wy - qz * wz);
  qdot[4] = 0.5 * (qw * wx + qy * wz - qz * wy);
  qdot[5] = 0.5 * (qw * wy + qz * wx - qx * wz);
  qdot[6] = 0.5 * (qw * wz + qx * wy - qy * wx);
  for (int i = 0; i < n; ++i) qdot[7 + i] = v[6 + i];
}

}  // namespace spacearm::spatial_detail
