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
#include <type_traits>
#include <vector>

namespace spacearm::spatial_detail {

using std::cos;
using std::sin;
using std::sqrt;

template <typename S> using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
template <typename S> using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <typename S> using V3 = Eigen::Matrix<S, 3, 1>;
template <typename S> using M3 = Eigen::Matrix<S, 3, 3>;

/// A spatial motion (ang = ω, lin = v) or force (ang = n, lin = f) vector.
template <typename S>
struct SV {
  V3<S> ang, lin;
  static SV zero() { return SV{V3<S>::Zero(), V3<S>::Zero()}; }
  SPACEARM_AD_INLINE SV& operator+=(const SV& o) { ang += o.ang; lin += o.lin; return *this; }
  SPACEARM_AD_INLINE SV& operator-=(const SV& o) { ang -= o.ang; lin -= o.lin; return *this; }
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
template <typename S> SPACEARM_AD_INLINE SV<S> crossForce(const SV<S>& a, const SV<S>& f) {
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
  SPACEARM_AD_INLINE SV<T> operator*(const SV<T>& m) const {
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

/// A rigid body's inertia about its frame's origin, kept as its mass m, centre of mass c and
/// tensor Ic about the centre of mass: its product with a motion vector (ω; v) is
/// (Ic ω + c × p; p), p = m (v − c × ω), two thirds of the general product's work.
struct RigidInertia {
  double m = 0;
  Vector3d c = Vector3d::Zero();
  Matrix3d Ic = Matrix3d::Zero();
  template <typename T>
  SPACEARM_AD_INLINE SV<T> operator*(const SV<T>& x) const {
    const V3<T> cw = cross(c, x.ang);
    const V3<T> p((x.lin[0] - cw[0]) * m, (x.lin[1] - cw[1]) * m, (x.lin[2] - cw[2]) * m);
    const V3<T> cp = cross(c, p);
    SV<T> out;
    for (int i = 0; i < 3; ++i)
      out.ang[i] = Ic(i, 0) * x.ang[0] + Ic(i, 1) * x.ang[1] + Ic(i, 2) * x.ang[2] + cp[i];
    out.lin = p;
    return out;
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

/// R M Rᵀ for a symmetric M and the turn by (c, s) about e_K: only the plane's 2x2 block
/// and the two entries coupling it to e_K change; the result is symmetric again.
template <int K, typename S> SPACEARM_AD_INLINE void planeRotateSymmetric(M3<S>& M, const S& c, const S& s) {
  constexpr int I = (K + 1) % 3, J = (K + 2) % 3;
  const S a = M(I, I), b = M(I, J), d = M(J, J), mi = M(I, K), mj = M(J, K);
  const S cc = c * c, ss = s * s, cs = c * s;
  const S twice_csb = 2.0 * (cs * b);
  M(I, I) = cc * a - twice_csb + ss * d;
  M(J, J) = ss * a + twice_csb + cc * d;
  M(I, J) = M(J, I) = cs * (a - d) + (cc - ss) * b;
  M(I, K) = M(K, I) = c * mi - s * mj;
  M(J, K) = M(K, J) = s * mi + c * mj;
}

/// M [r]× (row l: M's row l × r).
template <typename S, typename T> SPACEARM_AD_INLINE M3<S> timesSkew(const M3<S>& M, const Eigen::Matrix<T, 3, 1>& r) {
  M3<S> P;
  for (int l = 0; l < 3; ++l) {
    P(l, 0) = M(l, 1) * r[2] - M(l, 2) * r[1];
    P(l, 1) = M(l, 2) * r[0] - M(l, 0) * r[2];
    P(l, 2) = M(l, 0) * r[1] - M(l, 1) * r[0];
  }
  return P;
}
/// [r]× M (column m: r × M's column m).
template <typename S, typename T> SPACEARM_AD_INLINE M3<S> skewTimes(const Eigen::Matrix<T, 3, 1>& r, const M3<S>& M) {
  M3<S> P;
  for (int m = 0; m < 3; ++m) {
    P(0, m) = r[1] * M(2, m) - r[2] * M(1, m);
    P(1, m) = r[2] * M(0, m) - r[0] * M(2, m);
    P(2, m) = r[0] * M(1, m) - r[1] * M(0, m);
  }
  return P;
}

/// Calls f(std::integral_constant<int, K>) for a joint about ±e_K (K = kind: 0, 1, 2) or
/// a general axis (K = −1), so that each body's step is compiled for its kind of axis.
template <class F> SPACEARM_AD_INLINE decltype(auto) withAxisKind(int kind, F&& f) {
  switch (kind) {
    case 0: return f(std::integral_constant<int, 0>{});
    case 1: return f(std::integral_constant<int, 1>{});
    case 2: return f(std::integral_constant<int, 2>{});
    default: return f(std::integral_constant<int, -1>{});
  }
}

/// Plücker transform from a parent's frame to a child's, for a revolute joint: the child's
/// axes are the parent's turned by the joint rotation (R, child to parent coordinates),
/// its origin is at r in the parent's coordinates. A joint about a coordinate axis ±e_k,
/// the common case, is applied as a plane rotation by (c, s); any other axis through the
/// full matrix R. The members templated on K are for a known kind of axis (K = k);
/// the others dispatch on k.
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
  template <int K> SPACEARM_AD_INLINE V3<S> rotate(V3<S> x) const {
    if constexpr (K >= 0) {
      planeRotate<K>(x, c, s);
      return x;
    } else {
      return R * x;
    }
  }
  /// Rᵀ x (parent to child coordinates).
  template <int K> SPACEARM_AD_INLINE V3<S> rotateBack(V3<S> x) const {
    if constexpr (K >= 0) {
      planeRotateBack<K>(x, c, s);
      return x;
    } else {
      return R.transpose() * x;
    }
  }
  /// R M Rᵀ.
  template <int K> SPACEARM_AD_INLINE M3<S> rotate(M3<S> M) const {
    if constexpr (K >= 0) {
      planeRotate<K>(M, c, s);
      return M;
    } else {
      return R * M * R.transpose();
    }
  }
  /// Parent motion vector to child coordinates.
  template <int K> SPACEARM_AD_INLINE SV<S> motion(const SV<S>& m) const {
    return SV<S>{rotateBack<K>(m.ang), rotateBack<K>(m.lin - cross(r, m.ang))};
  }
  SV<S> motion(const SV<S>& m) const {
    return withAxisKind(k, [&](auto K) { return motion<decltype(K)::value>(m); });
  }
  /// Child force vector to parent coordinates (Xᵀ f).
  template <int K> SPACEARM_AD_INLINE SV<S> forceToParent(const SV<S>& f) const {
    const V3<S> fl = rotate<K>(f.lin);
    return SV<S>{rotate<K>(f.ang) + cross(r, fl), fl};
  }
  SV<S> forceToParent(const SV<S>& f) const {
    return withAxisKind(k, [&](auto K) { return forceToParent<decltype(K)::value>(f); });
  }
  /// Adds the child inertia I in parent coordinates (Xᵀ I X) to P: rotate the blocks,
  /// then shift them by r. With rx = [r]×: A' = A − B rx + rx Bᵀ − rx C rx,
  /// B' = B + rx C, C' = C, where rx Bᵀ = −(B rx)ᵀ since rxᵀ = −rx.
  template <int K> SPACEARM_AD_INLINE void addToParent(const Inertia<S>& I, Inertia<S>& P) const {
    M3<S> A = I.A, C = I.C;
    M3<S> B = rotate<K>(I.B);
    if constexpr (K >= 0) {
      planeRotateSymmetric<K>(A, c, s);
      planeRotateSymmetric<K>(C, c, s);
    } else {
      A = R * A * R.transpose();
      C = R * C * R.transpose();
    }
    const M3<S> rxC = skewTimes(r, C), Brx = timesSkew(B, r), rxCrx = timesSkew(rxC, r);
    // A' is symmetric: its upper triangle, mirrored.
    for (int i = 0; i < 3; ++i) {
      for (int j = i; j < 3; ++j) {
        const S a = A(i, j) - Brx(i, j) - Brx(j, i) - rxCrx(i, j);
        P.A(i, j) += a;
        if (j != i) P.A(j, i) += a;
      }
    }
    P.B += B + rxC;
    P.C += C;
  }
  void addToParent(const Inertia<S>& I, Inertia<S>& P) const {
    withAxisKind(k, [&](auto K) { addToParent<decltype(K)::value>(I, P); });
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
  std::vector<RigidInertia> rigid;  ///< the same, for products with motion vectors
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
    rigid.resize(n + 1);
    rigid[0] = RigidInertia{sys.satellite.mass, Vector3d::Zero(), inertiaTensor(sys.satellite.inertia)};
    for (int b = 1; b <= n; ++b) {
      const SpatialLink& L = sys.links[b - 1];
      rigid[b] = RigidInertia{L.mass, L.com, inertiaTensor(L.inertia)};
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

/// w × (t e_K): the cross product with a multiple of a coordinate axis.
template <int K, typename S> SPACEARM_AD_INLINE V3<S> crossAxis(const V3<S>& w, const S& t) {
  constexpr int I = (K + 1) % 3, J = (K + 2) % 3;
  V3<S> out;
  out[I] = w[J] * t;
  out[J] = -(w[I] * t);
  out[K] = S(0.0);
  return out;
}

/// aᵀ x for the joint axis a of kind K (±e_K, or general for K = −1).
template <int K, typename S> SPACEARM_AD_INLINE S alongAxis(const Vector3d& a, const V3<S>& x) {
  if constexpr (K >= 0) {
    return a[K] > 0 ? x[K] : S(-x[K]);
  } else {
    return dotConstant(a, x);
  }
}

/// Body b's transform, velocity and velocity-product acceleration, for its kind of axis K.
template <int K, typename S, typename Q, typename V>
SPACEARM_AD_INLINE void velocityStep(const SpatialLink& L, Workspace<S>& ws, int b, const Q& q, const V& v) {
  Xform<S>& X = ws.X[b];
  X.set(L.joint_axis, K, S(q[6 + b]), L.joint_origin);
  SV<S> vel = X.template motion<K>(ws.vel[b - 1]);
  if constexpr (K >= 0) {
    const S rate = L.joint_axis[K] > 0 ? S(v[5 + b]) : S(-v[5 + b]);
    vel.ang[K] += rate;
    ws.c[b] = SV<S>{crossAxis<K>(vel.ang, rate), crossAxis<K>(vel.lin, rate)};
  } else {
    const V3<S> sq = scaled(L.joint_axis, S(v[5 + b]));
    vel.ang += sq;
    ws.c[b] = SV<S>{cross(vel.ang, sq), cross(vel.lin, sq)};
  }
  ws.vel[b] = vel;
}

/// Fills the transforms, the satellite's rotation and the bodies' velocities and
/// velocity-product accelerations c_b = v_b ×ₘ s_b θ̇_b.
template <typename S, typename Q, typename V>
void velocityPass(const SpatialSystem& sys, Workspace<S>& ws, const Q& q, const V& v) {
  const int n = sys.joints();
  ws.R0 = quaternionRotation<S>(q[3], q[4], q[5], q[6]);
  ws.vb = ws.R0.transpose() * V3<S>(v[0], v[1], v[2]);
  ws.vel[0] = SV<S>{V3<S>(v[3], v[4], v[5]), ws.vb};
  ws.c[0] = SV<S>::zero();
  for (int b = 1; b <= n; ++b)
    withAxisKind(ws.axis_kind[b], [&](auto K) { velocityStep<decltype(K)::value>(sys.links[b - 1], ws, b, q, v); });
}

/// Solves A x = b for the symmetric positive definite 6x6 inertia A by L D Lᵀ (no square
/// roots on the way).
template <typename S> inline SV<S> solveInertia(const Inertia<S>& I, const SV<S>& rhs) {
  auto entry = [&](int i, int j) -> const S& {  // i ≥ j: the lower triangle of [[A, B], [Bᵀ, C]]
    if (j >= 3) return I.C(i - 3, j - 3);
    return i < 3 ? I.A(i, j) : I.B(j, i - 3);
  };
  S L[6][6], D[6], inv_d[6], Ld[6];
  for (int j = 0; j < 6; ++j) {
    S d = entry(j, j);
    for (int k = 0; k < j; ++k) {
      Ld[k] = L[j][k] * D[k];
      d -= L[j][k] * Ld[k];
    }
    D[j] = d;
    inv_d[j] = 1.0 / d;
    for (int i = j + 1; i < 6; ++i) {
      S t = entry(i, j);
      for (int k = 0; k < j; ++k) t -= L[i][k] * Ld[k];
      L[i][j] = t * inv_d[j];
    }
  }
  S y[6] = {rhs.ang[0], rhs.ang[1], rhs.ang[2], rhs.lin[0], rhs.lin[1], rhs.lin[2]};
  for (int i = 1; i < 6; ++i)
    for (int k = 0; k < i; ++k) y[i] -= L[i][k] * y[k];
  for (int i = 0; i < 6; ++i) y[i] *= inv_d[i];
  for (int i = 4; i >= 0; --i)
    for (int k = i + 1; k < 6; ++k) y[i] -= L[k][i] * y[k];
  return SV<S>{V3<S>(y[0], y[1], y[2]), V3<S>(y[3], y[4], y[5])};
}

/// The articulated-body algorithm's step from body b to its parent, for b's kind of axis
/// K: b's articulated inertia and bias force less what its joint takes, added to the
/// parent's.
template <int K, typename S, typename U>
SPACEARM_AD_INLINE void articulateStep(const SpatialLink& L, Workspace<S>& ws, int b, const U& tau) {
  const Inertia<S>& IA = ws.IA[b];
  // U = IA s, s = (a; 0); D = sᵀ U + the drive's inertia; u = τ − sᵀ p^A.
  SV<S>& Ub = ws.U[b];
  S D;
  if constexpr (K >= 0) {
    const double sign = L.joint_axis[K];
    for (int i = 0; i < 3; ++i) {
      Ub.ang[i] = IA.A(i, K) * sign;
      Ub.lin[i] = IA.B(K, i) * sign;
    }
    D = IA.A(K, K);
  } else {
    const Vector3d& a = L.joint_axis;
    for (int i = 0; i < 3; ++i) {
      Ub.ang[i] = IA.A(i, 0) * a[0] + IA.A(i, 1) * a[1] + IA.A(i, 2) * a[2];
      Ub.lin[i] = IA.B(0, i) * a[0] + IA.B(1, i) * a[1] + IA.B(2, i) * a[2];
    }
    D = dotConstant(a, Ub.ang);
  }
  const S Dinv = 1.0 / (D + L.armature);
  ws.Dinv[b] = Dinv;
  const S u = S(tau[b - 1]) - alongAxis<K>(L.joint_axis, ws.pA[b].ang);
  ws.u[b] = u;
  const V3<S> Ua = Ub.ang * Dinv, Ul = Ub.lin * Dinv;
  // Ia = IA − U Uᵀ / D, whose A and C blocks stay symmetric.
  Inertia<S> Ia;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) Ia.B(i, j) = IA.B(i, j) - Ua[i] * Ub.lin[j];
    for (int j = i; j < 3; ++j) {
      Ia.A(i, j) = IA.A(i, j) - Ua[i] * Ub.ang[j];
      Ia.C(i, j) = IA.C(i, j) - Ul[i] * Ub.lin[j];
      if (j != i) {
        Ia.A(j, i) = Ia.A(i, j);
        Ia.C(j, i) = Ia.C(i, j);
      }
    }
  }
  SV<S> pa = ws.pA[b];
  pa += Ia * ws.c[b];
  pa.ang += Ua * u;
  pa.lin += Ul * u;
  const Xform<S>& X = ws.X[b];
  X.template addToParent<K>(Ia, ws.IA[b - 1]);
  ws.pA[b - 1] += X.template forceToParent<K>(pa);
}

/// Body b's acceleration and its joint's, from its parent's, for b's kind of axis K.
template <int K, typename S>
SPACEARM_AD_INLINE S accelerationStep(const SpatialLink& L, Workspace<S>& ws, int b) {
  SV<S> ab = ws.X[b].template motion<K>(ws.acc[b - 1]);
  ab += ws.c[b];
  const S qdd = (ws.u[b] - ws.U[b].dot(ab)) * ws.Dinv[b];
  if constexpr (K >= 0) {
    ab.ang[K] += L.joint_axis[K] > 0 ? qdd : S(-qdd);
  } else {
    ab.ang += scaled(L.joint_axis, qdd);
  }
  ws.acc[b] = ab;
  return qdd;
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
    ws.pA[b] = crossForce<S>(ws.vel[b], ws.rigid[b] * ws.vel[b]);
  }
  ws.pA[0] -= SV<S>{ws.R0.transpose() * ext_torque, ws.R0.transpose() * ext_force};
  for (int b = n; b >= 1; --b)
    withAxisKind(ws.axis_kind[b], [&](auto K) { articulateStep<decltype(K)::value>(sys.links[b - 1], ws, b, tau); });
  SV<S> a0 = solveInertia<S>(ws.IA[0], ws.pA[0]);
  a0.ang = -a0.ang;
  a0.lin = -a0.lin;
  ws.acc[0] = a0;
  for (int b = 1; b <= n; ++b)
    vdot[5 + b] = withAxisKind(ws.axis_kind[b], [&](auto K) { return accelerationStep<decltype(K)::value>(sys.links[b - 1], ws, b); });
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
    withAxisKind(ws.axis_kind[b], [&](auto K) {
      constexpr int k = decltype(K)::value;
      SV<S> ab = ws.X[b].template motion<k>(ws.acc[b - 1]);
      ab += ws.c[b];
      const Vector3d& a = sys.links[b - 1].joint_axis;
      if constexpr (k >= 0) {
        ab.ang[k] += a[k] > 0 ? S(vdot[5 + b]) : S(-vdot[5 + b]);
      } else {
        ab.ang += scaled(a, S(vdot[5 + b]));
      }
      ws.acc[b] = ab;
    });
  }
  for (int b = 0; b <= n; ++b) {
    ws.pA[b] = ws.rigid[b] * ws.acc[b];
    ws.pA[b] += crossForce<S>(ws.vel[b], ws.rigid[b] * ws.vel[b]);
  }
  for (int b = n; b >= 1; --b) {
    withAxisKind(ws.axis_kind[b], [&](auto K) {
      constexpr int k = decltype(K)::value;
      const SpatialLink& L = sys.links[b - 1];
      out[5 + b] = alongAxis<k>(L.joint_axis, ws.pA[b].ang) + L.armature * S(vdot[5 + b]);
      ws.pA[b - 1] += ws.X[b].template forceToParent<k>(ws.pA[b]);
    });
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
  for (int b = n; b >= 1; --b)
    withAxisKind(ws.axis_kind[b], [&](auto K) { ws.X[b].template addToParent<decltype(K)::value>(ws.IA[b], ws.IA[b - 1]); });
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
  for (int b = 0; b <= sys.joints(); ++b) T += 0.5 * ws.vel[b].dot(ws.rigid[b] * ws.vel[b]);
  for (int b = 1; b <= sys.joints(); ++b) T += 0.5 * sys.links[b - 1].armature * v[5 + b] * v[5 + b];
  return T;
}

/// Total momentum (angular about the world origin; linear), world frame.
template <typename S, typename Q, typename V>
SV<S> momentumAboutOrigin(const SpatialSystem& sys, Workspace<S>& ws, const Q& q, const V& v) {
  velocityPass(sys, ws, q, v);
  const int n = sys.joints();
  SV<S> h = ws.rigid[n] * ws.vel[n];
  for (int b = n; b >= 1; --b) {
    h = ws.X[b].forceToParent(h);
    h += ws.rigid[b - 1] * ws.vel[b - 1];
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
