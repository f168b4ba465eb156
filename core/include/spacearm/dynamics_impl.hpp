#pragma once
/// Templated planar free-floating dynamics. One implementation for any scalar S
/// (double, ad::Dual<N>). Parameters stay double; states, torques and results are S.
///
/// Planar spatial algebra, all in inertial coordinates about the inertial origin O:
///   motion vector m = (ω, v_Ox, v_Oy)  — v_O: velocity of the body point now at O,
///   force vector  f = (n_O, f_x, f_y).
/// Bodies: 0 the satellite, 1..n the links; body i's parent is i-1.
#include <spacearm/ad.hpp>
#include <spacearm/model.hpp>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

namespace spacearm::detail {

using std::cos;
using std::sin;
using std::sqrt;

template <typename S> using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
template <typename S> using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <typename S> using V2 = Eigen::Matrix<S, 2, 1>;
template <typename S> using V3 = Eigen::Matrix<S, 3, 1>;
template <typename S> using M3 = Eigen::Matrix<S, 3, 3>;

/// Planar cross product a × b (z component).
template <typename S> inline S cross(const V2<S>& a, const V2<S>& b) { return a.x() * b.y() - a.y() * b.x(); }
/// k × a (rotate by +90°).
template <typename S> inline V2<S> perp(const V2<S>& a) { return V2<S>(-a.y(), a.x()); }

/// Motion cross product m1 ×ₘ m2.
template <typename S> inline V3<S> crossMotion(const V3<S>& a, const V3<S>& b) {
  return V3<S>(S(0.0), a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]);
}
/// Force cross product m ×* f.
template <typename S> inline V3<S> crossForce(const V3<S>& m, const V3<S>& f) {
  return V3<S>(m[1] * f[2] - m[2] * f[1], -m[0] * f[2], m[0] * f[1]);
}
/// Spatial inertia about O of a body with mass m, inertia I about its CoM at c.
template <typename S> inline M3<S> spatialInertia(double m, double I, const V2<S>& c) {
  M3<S> M;
  M(0, 0) = I + m * (c.x() * c.x() + c.y() * c.y());
  M(0, 1) = -m * c.y(); M(1, 0) = M(0, 1);
  M(0, 2) = m * c.x();  M(2, 0) = M(0, 2);
  M(1, 1) = S(m); M(2, 2) = S(m);
  M(1, 2) = S(0.0); M(2, 1) = S(0.0);
  return M;
}
/// Distance from c to the segment [a, b]. The closest parameter t* is clamped to [0, 1] and
/// then held constant: by Danskin's theorem the gradient of min_t |a + t(b − a) − c| is the
/// partial gradient at t*, so this gives the exact (continuous) first derivative, also where
/// t* reaches an end of the segment. The tiny constant keeps √ differentiable at d = 0.
/// In the plane (D = 2) or in space (D = 3).
template <typename S, int D>
S segmentDistance(const Eigen::Matrix<S, D, 1>& a, const Eigen::Matrix<S, D, 1>& b, const Eigen::Matrix<double, D, 1>& c) {
  const Eigen::Matrix<S, D, 1> d = b - a;
  double len2 = 0, along = 0;
  for (int k = 0; k < D; ++k) {
    len2 += ad::value(d[k]) * ad::value(d[k]);
    along += (c[k] - ad::value(a[k])) * ad::value(d[k]);
  }
  const double t = len2 > 0 ? std::clamp(along / len2, 0.0, 1.0) : 0.0;
  S e2(0.0);
  for (int k = 0; k < D; ++k) {
    const S e = a[k] + d[k] * t - c[k];
    e2 += e * e;
  }
  return sqrt(e2 + 1e-14);
}

/// Solves A x = b for symmetric positive definite 3x3 A by Cholesky.
template <typename S> inline V3<S> solveSpd3(const M3<S>& A, const V3<S>& b) {
  const S l00 = sqrt(A(0, 0));
  const S l10 = A(1, 0) / l00, l20 = A(2, 0) / l00;
  const S l11 = sqrt(A(1, 1) - l10 * l10);
  const S l21 = (A(2, 1) - l20 * l10) / l11;
  const S l22 = sqrt(A(2, 2) - l20 * l20 - l21 * l21);
  const S y0 = b[0] / l00, y1 = (b[1] - l10 * y0) / l11, y2 = (b[2] - l20 * y0 - l21 * y1) / l22;
  const S x2 = y2 / l22, x1 = (y1 - l21 * x2) / l11, x0 = (y0 - l10 * x1 - l20 * x2) / l00;
  return V3<S>(x0, x1, x2);
}

/// Solves A x = b for a general 3x3 A by Cramer's rule (A well conditioned here).
template <typename S> inline V3<S> solve3(const M3<S>& A, const V3<S>& b) {
  auto det3 = [](const M3<S>& m) {
    return m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) - m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0)) +
           m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
  };
  const S inv = 1.0 / det3(A);
  V3<S> x;
  for (int k = 0; k < 3; ++k) {
    M3<S> Ak = A;
    Ak.col(k) = b;
    x[k] = det3(Ak) * inv;
  }
  return x;
}

/// Positions of the bodies for one configuration. Sizes: n joints, n CoMs, n angles.
template <typename S>
struct Frames {
  std::vector<V2<S>> joint, com;
  std::vector<S> angle;
  V2<S> base, ee;
  S base_angle;
  void resize(int n) { joint.resize(n); com.resize(n); angle.resize(n); }
};

template <typename S, typename Q>
void computeFrames(const SystemParams& sys, const Q& q, Frames<S>& fr) {
  const int n = sys.joints();
  fr.resize(n);
  fr.base = V2<S>(q[0], q[1]);
  fr.base_angle = q[2];
  S phi = q[2];
  const S c0 = cos(phi), s0 = sin(phi);
  const Vector2d& r = sys.satellite.mount;
  V2<S> p(fr.base.x() + c0 * r.x() - s0 * r.y(), fr.base.y() + s0 * r.x() + c0 * r.y());
  for (int i = 0; i < n; ++i) {
    phi = phi + q[3 + i];
    const S c = cos(phi), s = sin(phi);
    const LinkParams& L = sys.links[i];
    fr.joint[i] = p;
    fr.angle[i] = phi;
    fr.com[i] = V2<S>(p.x() + c * L.com, p.y() + s * L.com);
    p = V2<S>(p.x() + c * L.length, p.y() + s * L.length);
  }
  fr.ee = p;
}

/// Scratch of the recursions, made once per system and scalar.
template <typename S>
struct Workspace {
  Frames<S> fr;
  std::vector<V3<S>> s, vel, c, pA, U, acc;
  std::vector<M3<S>> I, IA;
  std::vector<S> D, u;
  explicit Workspace(int n = 0) { resize(n); }
  void resize(int n) {
    fr.resize(n);
    s.resize(n); c.resize(n); U.resize(n);
    vel.resize(n + 1); pA.resize(n + 1); acc.resize(n + 1);
    I.resize(n + 1); IA.resize(n + 1);
    D.resize(n); u.resize(n);
  }
};

/// Fills frames, joint motion subspaces s_i, body velocities, velocity-product
/// accelerations c_i and spatial inertias.
template <typename S, typename Q, typename V>
void velocityPass(const SystemParams& sys, const Q& q, const V& v, Workspace<S>& ws) {
  const int n = sys.joints();
  computeFrames(sys, q, ws.fr);
  const V2<S>& rs = ws.fr.base;
  const S w = v[2];
  ws.vel[0] = V3<S>(w, v[0] + w * rs.y(), v[1] - w * rs.x());
  ws.I[0] = spatialInertia<S>(sys.satellite.mass, sys.satellite.inertia, rs);
  for (int i = 0; i < n; ++i) {
    const V2<S>& p = ws.fr.joint[i];
    ws.s[i] = V3<S>(S(1.0), p.y(), -p.x());
    const V3<S> sq = ws.s[i] * v[3 + i];
    ws.vel[i + 1] = ws.vel[i] + sq;
    ws.c[i] = crossMotion<S>(ws.vel[i], sq);
    ws.I[i + 1] = spatialInertia<S>(sys.links[i].mass, sys.links[i].inertia, ws.fr.com[i]);
  }
}

/// Articulated-body algorithm, floating base. \param[out] qdd size nv.
template <typename S, typename Q, typename V, typename U, typename A>
void forwardDynamics(const SystemParams& sys, Workspace<S>& ws, const Q& q, const V& v, const U& tau,
                     A& qdd, const V2<S>& ext_force = V2<S>::Zero(), const S& ext_torque = S(0.0)) {
  const int n = sys.joints();
  velocityPass(sys, q, v, ws);
  for (int b = 0; b <= n; ++b) {
    ws.IA[b] = ws.I[b];
    ws.pA[b] = crossForce<S>(ws.vel[b], ws.I[b] * ws.vel[b]);
  }
  const V2<S>& rs = ws.fr.base;
  ws.pA[0] -= V3<S>(ext_torque + cross<S>(rs, ext_force), ext_force.x(), ext_force.y());
  for (int i = n - 1; i >= 0; --i) {
    const int b = i + 1;
    ws.U[i] = ws.IA[b] * ws.s[i];
    ws.D[i] = ws.s[i].dot(ws.U[i]);
    ws.u[i] = tau[i] - ws.s[i].dot(ws.pA[b]);
    const S invD = 1.0 / ws.D[i];
    const M3<S> Ia = ws.IA[b] - (ws.U[i] * invD) * ws.U[i].transpose();
    const V3<S> pa = ws.pA[b] + Ia * ws.c[i] + ws.U[i] * (ws.u[i] * invD);
    ws.IA[b - 1] += Ia;
    ws.pA[b - 1] += pa;
  }
  ws.acc[0] = -solveSpd3<S>(ws.IA[0], ws.pA[0]);
  for (int i = 0; i < n; ++i) {
    const V3<S> a = ws.acc[i] + ws.c[i];
    const S qddi = (ws.u[i] - ws.U[i].dot(a)) / ws.D[i];
    qdd[3 + i] = qddi;
    ws.acc[i + 1] = a + ws.s[i] * qddi;
  }
  // Spatial base acceleration to the generalized one: v_O = v_s + ω k × (O − r_s).
  const S w = v[2];
  const S wd = ws.acc[0][0];
  qdd[2] = wd;
  qdd[0] = ws.acc[0][1] - wd * rs.y() - w * v[1];
  qdd[1] = ws.acc[0][2] + wd * rs.x() + w * v[0];
}

/// Recursive Newton-Euler: generalized forces Q = M(q) q̈ + C(q, q̇) q̇. \param[out] Q size nv.
template <typename S, typename Q, typename V, typename A, typename T>
void inverseDynamics(const SystemParams& sys, Workspace<S>& ws, const Q& q, const V& v, const A& qdd, T& out) {
  const int n = sys.joints();
  velocityPass(sys, q, v, ws);
  const V2<S>& rs = ws.fr.base;
  const S w = v[2], wd = qdd[2];
  ws.acc[0] = V3<S>(wd, qdd[0] + wd * rs.y() + w * v[1], qdd[1] - wd * rs.x() - w * v[0]);
  for (int i = 0; i < n; ++i) ws.acc[i + 1] = ws.acc[i] + ws.c[i] + ws.s[i] * qdd[3 + i];
  for (int b = 0; b <= n; ++b) ws.pA[b] = ws.I[b] * ws.acc[b] + crossForce<S>(ws.vel[b], ws.I[b] * ws.vel[b]);
  for (int b = n; b >= 1; --b) {
    out[3 + b - 1] = ws.s[b - 1].dot(ws.pA[b]);
    ws.pA[b - 1] += ws.pA[b];
  }
  const V3<S>& f = ws.pA[0];
  out[0] = f[1];
  out[1] = f[2];
  out[2] = f[0] + rs.y() * f[1] - rs.x() * f[2];  // torque about r_s
}

/// Composite-rigid-body algorithm. \param[out] M nv x nv.
template <typename S, typename Q>
void massMatrixCrba(const SystemParams& sys, Workspace<S>& ws, const Q& q, Mat<S>& M) {
  const int n = sys.joints(), nv = n + 3;
  Vec<S> zero = Vec<S>::Zero(nv);
  velocityPass(sys, q, zero, ws);
  M.resize(nv, nv);
  // Composite inertias, accumulated tip to base.
  for (int b = 0; b <= n; ++b) ws.IA[b] = ws.I[b];
  for (int b = n; b >= 1; --b) ws.IA[b - 1] += ws.IA[b];
  const V2<S>& rs = ws.fr.base;
  // Base motion subspace: columns for vx_s, vy_s, ω_s.
  M3<S> Sb;
  Sb << S(0.0), S(0.0), S(1.0), S(1.0), S(0.0), rs.y(), S(0.0), S(1.0), -rs.x();
  for (int i = 0; i < n; ++i) {
    const V3<S> F = ws.IA[i + 1] * ws.s[i];
    for (int j = 0; j <= i; ++j) {
      const S mij = ws.s[j].dot(F);
      M(3 + i, 3 + j) = mij;
      M(3 + j, 3 + i) = mij;
    }
    const V3<S> mb = Sb.transpose() * F;
    for (int k = 0; k < 3; ++k) { M(k, 3 + i) = mb[k]; M(3 + i, k) = mb[k]; }
  }
  const M3<S> Mbb = Sb.transpose() * ws.IA[0] * Sb;
  M.template topLeftCorner<3, 3>() = Mbb;
}

/// Total spatial momentum about O: (Lz, px, py).
template <typename S, typename Q, typename V>
V3<S> spatialMomentum(const SystemParams& sys, Workspace<S>& ws, const Q& q, const V& v) {
  velocityPass(sys, q, v, ws);
  V3<S> h = V3<S>::Zero();
  for (int b = 0; b <= sys.joints(); ++b) h += ws.I[b] * ws.vel[b];
  return h;
}

/// Buffers of one RK4 interval for scalar S.
template <typename S>
struct Rk4Buffers {
  Vec<S> q, v, a1, a2, a3, a4, v2, v3, v4, qs;
  explicit Rk4Buffers(int nv = 0) { resize(nv); }
  void resize(int nv) {
    for (Vec<S>* p : {&q, &v, &a1, &a2, &a3, &a4, &v2, &v3, &v4, &qs}) p->resize(nv);
  }
};

/// One shooting interval: x = [q; v] ← RK4 over `substeps` steps of h/substeps with the
/// torque u held (paper eq. 15), for any scalar.
template <typename S, typename U>
void rk4Interval(const SystemParams& sys, Workspace<S>& ws, Rk4Buffers<S>& b, Vec<S>& x, const U& u, double h,
                 int substeps) {
  const int nv = sys.dofs();
  const double dt = h / substeps;
  for (int s = 0; s < substeps; ++s) {
    b.q = x.head(nv);
    b.v = x.tail(nv);
    forwardDynamics(sys, ws, b.q, b.v, u, b.a1);
    b.qs = b.q + (0.5 * dt) * b.v;
    b.v2 = b.v + (0.5 * dt) * b.a1;
    forwardDynamics(sys, ws, b.qs, b.v2, u, b.a2);
    b.qs = b.q + (0.5 * dt) * b.v2;
    b.v3 = b.v + (0.5 * dt) * b.a2;
    forwardDynamics(sys, ws, b.qs, b.v3, u, b.a3);
    b.qs = b.q + dt * b.v3;
    b.v4 = b.v + dt * b.a3;
    forwardDynamics(sys, ws, b.qs, b.v4, u, b.a4);
    x.head(nv) += (dt / 6.0) * (b.v + 2.0 * b.v2 + 2.0 * b.v3 + b.v4);
    x.tail(nv) += (dt / 6.0) * (b.a1 + 2.0 * b.a2 + 2.0 * b.a3 + b.a4);
  }
}

/// End-effector velocity: the last link's twist at the tip, v_O + ω k × r_ee.
template <typename S, typename Q, typename V>
V2<S> endEffectorVelocity(const SystemParams& sys, Workspace<S>& ws, const Q& q, const V& v) {
  velocityPass(sys, q, v, ws);
  const V3<S>& w = ws.vel[sys.joints()];
  return V2<S>(w[1] - w[0] * ws.fr.ee.y(), w[2] + w[0] * ws.fr.ee.x());
}

/// eq. (21)-(23): J_Dyn = J_M − J_S H2⁻¹ H3 for the translational rows (2 x n).
/// Planar forms: A = M_tot 1 (2x2), B = M_tot k×(c − r_s) (2x1), D = Σ m_i J_Ti (2xn),
/// E = I_s + Σ (I_i + m_i |r_i − r_s|²), F = Σ (I_i J_Ri + m_i (r_i − r_s) × J_Ti),
/// and r̃_s w = r_s × w.
template <typename S>
Mat<S> dynamicJacobianFromFrames(const SystemParams& sys, const Frames<S>& fr, bool with_rotation) {
  const int n = sys.joints();
  const double mt = sys.totalMass();
  V2<S> c = fr.base * sys.satellite.mass;
  for (int i = 0; i < n; ++i) c += fr.com[i] * sys.links[i].mass;
  c /= mt;
  const V2<S> B = perp<S>(V2<S>(c - fr.base)) * mt;
  S E = S(sys.satellite.inertia);
  Mat<S> D = Mat<S>::Zero(2, n), F = Mat<S>::Zero(1, n);
  for (int i = 0; i < n; ++i) {
    const LinkParams& L = sys.links[i];
    const V2<S> ri = fr.com[i] - fr.base;
    E += L.inertia + L.mass * ri.squaredNorm();
    for (int j = 0; j <= i; ++j) {
      const V2<S> jt = perp<S>(V2<S>(fr.com[i] - fr.joint[j]));  // J_Ti column j
      D(0, j) += L.mass * jt.x();
      D(1, j) += L.mass * jt.y();
      F(0, j) += L.inertia + L.mass * cross<S>(ri, jt);           // J_Ri column j is 1
    }
  }
  const V2<S>& rs = fr.base;
  M3<S> H2;
  H2(0, 0) = S(mt); H2(0, 1) = S(0.0); H2(0, 2) = B.x();
  H2(1, 0) = S(0.0); H2(1, 1) = S(mt); H2(1, 2) = B.y();
  H2(2, 0) = B.x() - rs.y() * mt;  // Bᵀ + r̃_s A
  H2(2, 1) = B.y() + rs.x() * mt;
  H2(2, 2) = E + cross<S>(rs, B);   // E + r̃_s B
  Mat<S> JDyn(with_rotation ? 3 : 2, n);
  const V2<S> ree = fr.ee - fr.base;
  for (int j = 0; j < n; ++j) {
    const V3<S> h3(D(0, j), D(1, j), F(0, j) + rs.x() * D(1, j) - rs.y() * D(0, j));
    const V3<S> x = solve3<S>(H2, h3);  // base twist per unit joint rate, negated below
    const V2<S> jm = perp<S>(V2<S>(fr.ee - fr.joint[j]));
    // J_S x = [x_v + x_ω k×(r_ee − r_s); x_ω]
    JDyn(0, j) = jm.x() - (x[0] - x[2] * ree.y());
    JDyn(1, j) = jm.y() - (x[1] + x[2] * ree.x());
    if (with_rotation) JDyn(2, j) = S(1.0) - x[2];
  }
  return JDyn;
}

}  // namespace spacearm::detail
