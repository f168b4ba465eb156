#include <spacearm/ad.hpp>
#include <spacearm/dynamics.hpp>
#include <spacearm/reduced_model.hpp>

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace spacearm {

namespace {

using std::cos;
using std::sin;
using std::sqrt;

inline double crossZ(const Vector2d& a, const Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

}  // namespace

BarycentricModel::BarycentricModel(const SystemParams& sys) : joints(sys.joints()) {
  const int n = joints, nb = n + 1;
  if (n > kMaxJoints)
    throw std::invalid_argument("reduced model: expected at most " + std::to_string(kMaxJoints) + " joints, got " +
                                std::to_string(n));
  // a[i][j]: body i's centre of mass relative to the satellite's, in body j's frame
  // (rotated by φ_j); the end effector is row nb.
  std::vector<std::vector<Vector2d>> a(nb + 1, std::vector<Vector2d>(nb, Vector2d::Zero()));
  std::vector<double> mass(nb);
  inertia.resize(nb);
  mass[0] = sys.satellite.mass;
  inertia[0] = sys.satellite.inertia;
  for (int i = 1; i <= nb; ++i) {
    a[i][0] = sys.satellite.mount;
    for (int j = 1; j < std::min(i, nb); ++j) a[i][j] = Vector2d(sys.links[j - 1].length, 0);
    if (i < nb) {
      a[i][i] = Vector2d(sys.links[i - 1].com, 0);
      mass[i] = sys.links[i - 1].mass;
      inertia[i] = sys.links[i - 1].inertia;
    } else {
      a[i][n] = Vector2d(sys.links[n - 1].length, 0);
    }
  }
  const double mt = sys.totalMass();
  std::vector<Vector2d> b(nb, Vector2d::Zero());  // the system's centre of mass, likewise
  for (int i = 0; i < nb; ++i)
    for (int j = 0; j < nb; ++j) b[j] += mass[i] * a[i][j] / mt;
  A.setZero(nb, nb);
  B.setZero(nb, nb);
  for (int i = 0; i < nb; ++i)
    for (int j = 0; j < nb; ++j)
      for (int k = 0; k < nb; ++k) {
        const Vector2d vj = a[i][j] - b[j], vk = a[i][k] - b[k];
        A(j, k) += mass[i] * vj.dot(vk);
        B(j, k) += mass[i] * crossZ(vj, vk);
      }
  base_offset.resize(nb);
  ee_offset.resize(nb);
  for (int j = 0; j < nb; ++j) {
    base_offset[j] = a[0][j] - b[j];
    ee_offset[j] = a[nb][j] - b[j];
  }
}

namespace detail {

constexpr int kMaxJoints = BarycentricModel::kMaxJoints;
constexpr int kMaxBodies = kMaxJoints + 1;

/// The kernels below take the joint count NJ at compile time when NJ > 0 (the paper's small
/// arms: the loops unroll, which reorders no arithmetic), else from the model at run time.
template <int NJ>
inline int jointsOf(const BarycentricModel& m) {
  return NJ > 0 ? NJ : m.joints;
}
/// How many joints the fixed-size scratch holds: NJ itself, or the most a model may have.
template <int NJ>
constexpr int capacityOf() {
  return NJ > 0 ? NJ : kMaxJoints;
}

/// Scratch of the reduced vector field for scalar S, fixed-size (no heap).
template <typename S>
struct ReducedWork {
  std::array<S, kMaxBodies> c, s, sigma, phid, rhs, phidd, diag;
  std::array<S, kMaxBodies> rowsum;  ///< d_j = Σ_k D_jk, kept for the closed-form Jacobian
  S rowsum_total;                    ///< 1ᵀ D 1
  std::array<std::array<S, kMaxBodies>, kMaxBodies> D, G, L;
};

/// cos and sin of the bodies' angles relative to the satellite, ψ_j = θ_1 + … + θ_j.
template <int NJ = 0, typename S, typename Th>
void relativeAngles(const BarycentricModel& m, const Th& theta, ReducedWork<S>& w) {
  const int n = jointsOf<NJ>(m);
  S psi = S(0.0);
  w.c[0] = S(1.0);
  w.s[0] = S(0.0);
  for (int j = 1; j <= n; ++j) {
    psi = psi + theta[j - 1];
    w.c[j] = cos(psi);
    w.s[j] = sin(psi);
  }
}

/// D and G from the relative angles: cos/sin(φ_j − φ_k) by the difference formulas.
template <int NJ = 0, typename S>
void inertiaTerms(const BarycentricModel& m, ReducedWork<S>& w) {
  const int nb = jointsOf<NJ>(m) + 1;
  for (int j = 0; j < nb; ++j) {
    w.D[j][j] = S(m.inertia[j] + m.A(j, j));
    w.G[j][j] = S(0.0);
    for (int k = 0; k < j; ++k) {
      const S cd = w.c[j] * w.c[k] + w.s[j] * w.s[k];
      const S sd = w.s[j] * w.c[k] - w.c[j] * w.s[k];
      w.D[j][k] = m.A(j, k) * cd + m.B(j, k) * sd;
      w.D[k][j] = w.D[j][k];
      w.G[j][k] = m.B(j, k) * cd - m.A(j, k) * sd;
      w.G[k][j] = -w.G[j][k];
    }
  }
}

/// ω_s from the angular momentum: L = 1ᵀ D φ̇ with φ̇_j = ω_s + σ_j, σ_j = θ̇_1 + … + θ̇_j.
template <int NJ = 0, typename S, typename Thd>
S baseRate(const BarycentricModel& m, const Thd& dtheta, double L, ReducedWork<S>& w) {
  const int nb = jointsOf<NJ>(m) + 1;
  w.sigma[0] = S(0.0);
  for (int j = 1; j < nb; ++j) w.sigma[j] = w.sigma[j - 1] + dtheta[j - 1];
  S total = S(0.0), coupled = S(0.0);
  for (int j = 0; j < nb; ++j) {
    S row = S(0.0);
    for (int k = 0; k < nb; ++k) row = row + w.D[j][k];
    w.rowsum[j] = row;
    total = total + row;
    coupled = coupled + row * w.sigma[j];
  }
  w.rowsum_total = total;
  return (L - coupled) / total;
}

/// The reduced vector field: ω_s and θ̈ (n) for (θ, θ̇, u).
template <int NJ = 0, typename S, typename Th, typename Thd, typename U, typename Out>
S reducedField(const BarycentricModel& m, const Th& theta, const Thd& dtheta, const U& tau, double L, Out& ddtheta,
               ReducedWork<S>& w) {
  const int n = jointsOf<NJ>(m), nb = n + 1;
  relativeAngles<NJ>(m, theta, w);
  inertiaTerms<NJ>(m, w);
  const S omega = baseRate<NJ>(m, dtheta, L, w);
  for (int j = 0; j < nb; ++j) w.phid[j] = omega + w.sigma[j];
  for (int j = 0; j < nb; ++j) {
    // Q_j = τ_j − τ_{j+1}: joint j acts between bodies j − 1 and j.
    S r = S(0.0);
    if (j >= 1) r = r + tau[j - 1];
    if (j < n) r = r - tau[j];
    for (int k = 0; k < nb; ++k)
      if (k != j) r = r + w.G[j][k] * (w.phid[k] * w.phid[k]);
    w.rhs[j] = r;
  }
  // D φ̈ = rhs by LDLᵀ (D is symmetric positive definite).
  for (int j = 0; j < nb; ++j) {
    S d = w.D[j][j];
    for (int k = 0; k < j; ++k) d = d - w.L[j][k] * w.L[j][k] * w.diag[k];
    w.diag[j] = d;
    for (int i = j + 1; i < nb; ++i) {
      S v = w.D[i][j];
      for (int k = 0; k < j; ++k) v = v - w.L[i][k] * w.L[j][k] * w.diag[k];
      w.L[i][j] = v / d;
    }
  }
  for (int i = 0; i < nb; ++i) {
    S z = w.rhs[i];
    for (int k = 0; k < i; ++k) z = z - w.L[i][k] * w.phidd[k];
    w.phidd[i] = z;
  }
  for (int i = 0; i < nb; ++i) w.phidd[i] = w.phidd[i] / w.diag[i];
  for (int i = nb - 1; i >= 0; --i) {
    S z = w.phidd[i];
    for (int k = i + 1; k < nb; ++k) z = z - w.L[k][i] * w.phidd[k];
    w.phidd[i] = z;
  }
  for (int i = 0; i < n; ++i) ddtheta[i] = w.phidd[i + 1] - w.phidd[i];
  return omega;
}

/// The end effector's position and velocity about the centre of mass, in the satellite's
/// frame (Θ_s = 0); the caller rotates them by Θ_s.
template <int NJ = 0, typename S>
void endEffectorInBaseFrame(const BarycentricModel& m, const S& omega, const ReducedWork<S>& w, S* pos, S* vel) {
  const int nb = jointsOf<NJ>(m) + 1;
  pos[0] = pos[1] = vel[0] = vel[1] = S(0.0);
  for (int j = 0; j < nb; ++j) {
    const Vector2d& e = m.ee_offset[j];
    const S ex = w.c[j] * e.x() - w.s[j] * e.y(), ey = w.s[j] * e.x() + w.c[j] * e.y();
    pos[0] = pos[0] + ex;
    pos[1] = pos[1] + ey;
    const S rate = omega + w.sigma[j];
    vel[0] = vel[0] - rate * ey;
    vel[1] = vel[1] + rate * ex;
  }
}

/// One RK4 interval of the reduced state for scalar S: x = [Θ, θ, θ̇] (2n + 1) in place.
template <typename S, int NJ = 0>
struct ReducedRk4 {
  std::array<S, 2 * kMaxBodies> x0, xs, k1, k2, k3, k4;
  ReducedWork<S> w;

  void field(const BarycentricModel& m, const std::array<S, 2 * kMaxBodies>& x, const S* tau, double L,
             std::array<S, 2 * kMaxBodies>& dx) {
    const int n = jointsOf<NJ>(m);
    const S* theta = &x[1];
    const S* dtheta = &x[1 + n];
    S* ddtheta = &dx[1 + n];
    dx[0] = reducedField<NJ>(m, theta, dtheta, tau, L, ddtheta, w);
    for (int i = 0; i < n; ++i) dx[1 + i] = x[1 + n + i];
  }

  /// The outputs at the interval's start, from its first stage (when asked for).
  S ee_pos[2], ee_vel[2], omega0;

  void interval(const BarycentricModel& m, std::array<S, 2 * kMaxBodies>& x, const S* tau, double L, double h,
                int substeps, bool with_outputs = false) {
    const int nx = 2 * jointsOf<NJ>(m) + 1;
    const double dt = h / substeps;
    for (int st = 0; st < substeps; ++st) {
      x0 = x;
      field(m, x0, tau, L, k1);
      if (with_outputs && st == 0) {
        omega0 = k1[0];
        endEffectorInBaseFrame<NJ>(m, omega0, w, ee_pos, ee_vel);
      }
      for (int i = 0; i < nx; ++i) xs[i] = x0[i] + (0.5 * dt) * k1[i];
      field(m, xs, tau, L, k2);
      for (int i = 0; i < nx; ++i) xs[i] = x0[i] + (0.5 * dt) * k2[i];
      field(m, xs, tau, L, k3);
      for (int i = 0; i < nx; ++i) xs[i] = x0[i] + dt * k3[i];
      field(m, xs, tau, L, k4);
      for (int i = 0; i < nx; ++i) x[i] = x0[i] + (dt / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
  }
};

// --- Closed-form derivatives --------------------------------------------------------------
//
// With e_j = [j ≥ i] (body j moves with joint i), ∂Δ_jk/∂θ_i = e_j − e_k, and for j ≠ k
//   ∂D_jk/∂θ_i = G_jk (e_j − e_k),   ∂G_jk/∂θ_i = −D_jk (e_j − e_k)
// (g(t) = A cos t + B sin t has g' = G, g'' = −g); D's diagonal is constant, G's is zero.
// Every sum over the pairs with e_j ≠ e_k is a prefix or suffix sum along a row, so the
// whole Jacobian costs O(n²) besides the 3n solves with D's LDLᵀ factor.

/// J_f = ∂[ω_s, θ̇, θ̈]/∂[θ, θ̇, u] at one point, its non-trivial rows: the θ̇ rows are
/// [0 I 0] and ω_s has no u column. Directions z: θ_i → i − 1, θ̇_i → n + i − 1, u_i → 2n + i − 1.
template <int NJ>
struct FieldJacobian {
  static constexpr int kJ = capacityOf<NJ>();
  std::array<double, 2 * kJ> omega;                            ///< ∂ω_s/∂[θ, θ̇]
  std::array<std::array<double, 3 * kJ>, kJ> ddtheta;          ///< ∂θ̈_i/∂z
  std::array<double, kJ + 1> g;                                ///< g_j = Σ_k G_jk φ̇_k
  std::array<std::array<double, kJ + 1>, 3 * kJ> dphidd;       ///< ∂φ̈/∂z (solved in place)
};

/// ∂ω_s/∂[θ, θ̇] from the momentum constraint 1ᵀ D φ̇ = L, after baseRate() and with w.phid set:
///   ∂ω_s/∂θ_i = −1ᵀ(∂D/∂θ_i)φ̇ / 1ᵀD1 = Σ_{l<i} (γ_l φ̇_l + g_l) / 1ᵀD1,  γ_l = Σ_k G_lk,
///   ∂ω_s/∂θ̇_i = −Σ_{j≥i} d_j / 1ᵀD1.
/// (1ᵀ(∂D/∂θ_i)φ̇ = Σ_{j≥i, k<i} G_jk (φ̇_j + φ̇_k), and the antisymmetry of G_jk (φ̇_j + φ̇_k)
/// turns that double sum into minus the row sums of the bodies before joint i.) Also fills jac.g.
template <int NJ>
void baseRateJacobian(const BarycentricModel& m, const ReducedWork<double>& w, FieldJacobian<NJ>& jac) {
  const int n = jointsOf<NJ>(m), nb = n + 1;
  const double inv_total = 1.0 / w.rowsum_total;
  double before = 0;  // Σ_{l<i} (γ_l φ̇_l + g_l)
  for (int l = 0; l < nb; ++l) {
    double gamma = 0, g = 0;
    for (int k = 0; k < nb; ++k) {
      gamma += w.G[l][k];
      g += w.G[l][k] * w.phid[k];
    }
    jac.g[l] = g;
    if (l < n) {
      before += gamma * w.phid[l] + g;
      jac.omega[l] = before * inv_total;
    }
  }
  double after = 0;  // Σ_{j≥i} d_j
  for (int i = n; i >= 1; --i) {
    after += w.rowsum[i];
    jac.omega[n + i - 1] = -after * inv_total;
  }
}

/// Solves D x = b in place with the LDLᵀ factor reducedField() left in w; b's entries before
/// `first` are zero (the torque directions' right-hand sides start late).
template <int NJ>
void solveFactored(const BarycentricModel& m, const ReducedWork<double>& w, double* b, int first = 0) {
  const int nb = jointsOf<NJ>(m) + 1;
  for (int i = first + 1; i < nb; ++i) {
    double z = b[i];
    for (int k = first; k < i; ++k) z -= w.L[i][k] * b[k];
    b[i] = z;
  }
  for (int i = 0; i < nb; ++i) b[i] /= w.diag[i];
  for (int i = nb - 1; i >= 0; --i) {
    double z = b[i];
    for (int k = i + 1; k < nb; ++k) z -= w.L[k][i] * b[k];
    b[i] = z;
  }
}

/// J_f at the point reducedField<NJ, double>() has just evaluated into w.
/// D ∂φ̈ = ∂rhs − (∂D) φ̈ with rhs_j = Q_j + Σ_k G_jk φ̇_k², ∂φ̇_k/∂θ_i = ∂ω_s/∂θ_i and
/// ∂φ̇_k/∂θ̇_i = ∂ω_s/∂θ̇_i + e_k, so, with M_jk = D_jk φ̇_k² + G_jk φ̈_k (j ≠ k),
///   θ_i:  2 g_j ∂ω_s/∂θ_i − Σ_k (e_j − e_k) M_jk   (= −Σ_{k<i} M_jk for j ≥ i, +Σ_{k≥i} M_jk for j < i),
///   θ̇_i: 2 g_j ∂ω_s/∂θ̇_i + 2 Σ_{k≥i} G_jk φ̇_k,
///   u_i:  ∂Q_j/∂τ_i = δ_ji − δ_{j,i−1};
/// and θ̈_i = φ̈_i − φ̈_{i−1}.
template <int NJ>
void fieldJacobian(const BarycentricModel& m, const ReducedWork<double>& w, FieldJacobian<NJ>& jac) {
  const int n = jointsOf<NJ>(m), nb = n + 1;
  baseRateJacobian(m, w, jac);
  auto M = [&](int j, int k) { return w.D[j][k] * (w.phid[k] * w.phid[k]) + w.G[j][k] * w.phidd[k]; };
  for (int j = 0; j < nb; ++j) {
    const double g2 = 2.0 * jac.g[j];
    double prefix = 0;  // Σ_{k<i} M_jk for the joints i ≤ j
    for (int i = 1; i <= j; ++i) {
      prefix += M(j, i - 1);
      jac.dphidd[i - 1][j] = g2 * jac.omega[i - 1] - prefix;
    }
    double suffix = 0;  // Σ_{k≥i} M_jk for the joints i > j
    for (int i = n; i > j; --i) {
      suffix += M(j, i);
      jac.dphidd[i - 1][j] = g2 * jac.omega[i - 1] + suffix;
    }
    double rate_suffix = 0;  // Σ_{k≥i} G_jk φ̇_k
    for (int i = n; i >= 1; --i) {
      rate_suffix += w.G[j][i] * w.phid[i];
      jac.dphidd[n + i - 1][j] = g2 * jac.omega[n + i - 1] + 2.0 * rate_suffix;
    }
  }
  for (int z = 0; z < 2 * n; ++z) solveFactored<NJ>(m, w, jac.dphidd[z].data());
  for (int i = 1; i <= n; ++i) {
    double* b = jac.dphidd[2 * n + i - 1].data();
    for (int j = 0; j < nb; ++j) b[j] = 0;
    b[i - 1] = -1;  // τ_i turns body i − 1 back …
    b[i] = 1;       // … and body i forward
    solveFactored<NJ>(m, w, b, i - 1);
  }
  for (int i = 0; i < n; ++i)
    for (int z = 0; z < 3 * n; ++z) jac.ddtheta[i][z] = jac.dphidd[z][i + 1] - jac.dphidd[z][i];
}

/// ∂r_ee, ∂v_ee (in the satellite's frame) per direction of (θ, θ̇).
using PlanarColumn = std::array<double, 2>;

/// The derivatives of endEffectorInBaseFrame()'s outputs in (θ, θ̇): with p_j = R(ψ_j) e_j,
/// r = Σ_j p_j and v = Σ_j φ̇_j k × p_j,
///   ∂r/∂θ_i = k × Σ_{j≥i} p_j,
///   ∂v/∂θ_i = ∂ω_s/∂θ_i k × r − Σ_{j≥i} φ̇_j p_j,
///   ∂v/∂θ̇_i = ∂ω_s/∂θ̇_i k × r + k × Σ_{j≥i} p_j.
template <int NJ>
void endEffectorJacobianInBaseFrame(const BarycentricModel& m, const ReducedWork<double>& w,
                                    const FieldJacobian<NJ>& jac, const double* pos, PlanarColumn* dpos,
                                    PlanarColumn* dvel) {
  const int n = jointsOf<NJ>(m);
  double px = 0, py = 0, vx = 0, vy = 0;  // Σ_{j≥i} p_j and Σ_{j≥i} φ̇_j p_j
  for (int i = n; i >= 1; --i) {
    const Vector2d& e = m.ee_offset[i];
    const double ex = w.c[i] * e.x() - w.s[i] * e.y(), ey = w.s[i] * e.x() + w.c[i] * e.y();
    px += ex;
    py += ey;
    vx += w.phid[i] * ex;
    vy += w.phid[i] * ey;
    const double dw = jac.omega[i - 1], dwd = jac.omega[n + i - 1];
    dpos[i - 1] = {-py, px};
    dvel[i - 1] = {-dw * pos[1] - vx, dw * pos[0] - vy};
    dpos[n + i - 1] = {0.0, 0.0};
    dvel[n + i - 1] = {-dwd * pos[1] - py, dwd * pos[0] + px};
  }
}

/// One RK4 interval in double with its tangent T = ∂x/∂[θ(0), θ̇(0), u] ((2n + 1) x 3n; the
/// column of Θ_s(0) is e_0 throughout since nothing depends on Θ_s). Each stage s has the
/// input tangent X_s (X_1 = T, X_2 = T + h/2 K_1, X_3 = T + h/2 K_2, X_4 = T + h K_3) and
/// K_s = J_f(x_s) [X_s; ∂u]; then T ← T + h/6 (K_1 + 2K_2 + 2K_3 + K_4). The values repeat
/// ReducedRk4<double>'s arithmetic exactly, so they equal the plain step's bit for bit.
template <int NJ>
struct ReducedRk4Tangent {
  static constexpr int kJ = capacityOf<NJ>();
  using Vec = std::array<double, 2 * kJ + 1>;
  using Tangent = std::array<std::array<double, 3 * kJ>, 2 * kJ + 1>;
  Vec x0, xs, k1, k2, k3, k4;
  Tangent T, Xs, K1, K2, K3, K4;
  ReducedWork<double> w;
  FieldJacobian<NJ> jac;

  /// The outputs at the interval's start with their derivatives in (θ, θ̇) (when asked for).
  double ee_pos[2], ee_vel[2], omega0;
  std::array<PlanarColumn, 2 * kJ> ee_dpos, ee_dvel;
  std::array<double, 2 * kJ> domega0;

  /// ẋ and K = J_f [X; ∂u] at x; X = [0; I; 0] (the interval's start) when `seed`.
  void stage(const BarycentricModel& m, const Vec& x, const Tangent& X, bool seed, const double* tau, double L,
             Vec& dx, Tangent& K) {
    const int n = jointsOf<NJ>(m), n2 = 2 * n, nd = 3 * n;
    const double* theta = &x[1];
    const double* dtheta = &x[1 + n];
    double* ddtheta = &dx[1 + n];
    dx[0] = reducedField<NJ>(m, theta, dtheta, tau, L, ddtheta, w);
    for (int i = 0; i < n; ++i) dx[1 + i] = x[1 + n + i];
    fieldJacobian(m, w, jac);
    if (seed) {
      for (int c = 0; c < nd; ++c) K[0][c] = c < n2 ? jac.omega[c] : 0.0;
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < nd; ++c) {
          K[1 + i][c] = c == n + i ? 1.0 : 0.0;
          K[1 + n + i][c] = jac.ddtheta[i][c];
        }
      return;
    }
    // Θ̇_s = ω_s: row 0 is ∂ω_s/∂[θ, θ̇] X; the θ rows copy X's θ̇ rows; the θ̈ rows add ∂θ̈/∂u.
    for (int c = 0; c < nd; ++c) K[0][c] = 0.0;
    for (int a = 0; a < n2; ++a) {
      const double ja = jac.omega[a];
      for (int c = 0; c < nd; ++c) K[0][c] += ja * X[1 + a][c];
    }
    for (int i = 0; i < n; ++i) {
      for (int c = 0; c < nd; ++c) K[1 + i][c] = X[1 + n + i][c];
      auto& row = K[1 + n + i];
      const auto& J = jac.ddtheta[i];
      for (int c = 0; c < n2; ++c) row[c] = 0.0;
      for (int c = n2; c < nd; ++c) row[c] = J[c];
      for (int a = 0; a < n2; ++a) {
        const double ja = J[a];
        for (int c = 0; c < nd; ++c) row[c] += ja * X[1 + a][c];
      }
    }
  }

  void interval(const BarycentricModel& m, Vec& x, const double* tau, double L, double h, int substeps,
                bool with_outputs) {
    const int n = jointsOf<NJ>(m), nx = 2 * n + 1, nd = 3 * n;
    const double dt = h / substeps;
    for (int r = 0; r < nx; ++r)
      for (int c = 0; c < nd; ++c) T[r][c] = r == c + 1 ? 1.0 : 0.0;
    // X_s = T + a K (rows θ, θ̇ only: J_f has no Θ_s column).
    auto advance = [&](double a, const Tangent& K) {
      for (int r = 1; r < nx; ++r)
        for (int c = 0; c < nd; ++c) Xs[r][c] = T[r][c] + a * K[r][c];
    };
    for (int st = 0; st < substeps; ++st) {
      x0 = x;
      stage(m, x0, T, st == 0, tau, L, k1, K1);
      if (with_outputs && st == 0) {
        omega0 = k1[0];
        endEffectorInBaseFrame<NJ>(m, omega0, w, ee_pos, ee_vel);
        endEffectorJacobianInBaseFrame(m, w, jac, ee_pos, ee_dpos.data(), ee_dvel.data());
        for (int a = 0; a < 2 * n; ++a) domega0[a] = jac.omega[a];
      }
      for (int i = 0; i < nx; ++i) xs[i] = x0[i] + (0.5 * dt) * k1[i];
      advance(0.5 * dt, K1);
      stage(m, xs, Xs, false, tau, L, k2, K2);
      for (int i = 0; i < nx; ++i) xs[i] = x0[i] + (0.5 * dt) * k2[i];
      advance(0.5 * dt, K2);
      stage(m, xs, Xs, false, tau, L, k3, K3);
      for (int i = 0; i < nx; ++i) xs[i] = x0[i] + dt * k3[i];
      advance(dt, K3);
      stage(m, xs, Xs, false, tau, L, k4, K4);
      for (int i = 0; i < nx; ++i) x[i] = x0[i] + (dt / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
      for (int r = 0; r < nx; ++r)
        for (int c = 0; c < nd; ++c)
          T[r][c] += (dt / 6.0) * (K1[r][c] + 2.0 * K2[r][c] + 2.0 * K3[r][c] + K4[r][c]);
    }
  }
};

}  // namespace detail

VectorXd reducedState(const State& x) {
  const int n = static_cast<int>(x.q.size()) - 3;
  VectorXd xr(2 * n + 1);
  xr << x.q[2], x.q.tail(n), x.v.tail(n);
  return xr;
}

ConservedMomenta conservedMomenta(const SystemParams& sys, const State& x) {
  const Momentum p = momentum(sys, x.q, x.v);
  ConservedMomenta c;
  c.com = centreOfMass(sys, x.q);
  c.com_velocity = p.linear / sys.totalMass();
  // About the centre of mass: L_O = L_c + c × p.
  c.angular = p.angular - crossZ(c.com, p.linear);
  return c;
}

State fullState(const BarycentricModel& m, const VectorXd& xr, const ConservedMomenta& p, double t) {
  const int n = m.joints, nb = n + 1;
  detail::ReducedWork<double> w;
  detail::relativeAngles(m, xr.segment(1, n), w);
  detail::inertiaTerms(m, w);
  const double omega = detail::baseRate(m, xr.tail(n), p.angular, w);
  const double th = xr[0], c0 = cos(th), s0 = sin(th);
  Vector2d r = p.com + t * p.com_velocity, v = p.com_velocity;
  for (int j = 0; j < nb; ++j) {
    const Vector2d& o = m.base_offset[j];
    const double cj = c0 * w.c[j] - s0 * w.s[j], sj = s0 * w.c[j] + c0 * w.s[j];
    const Vector2d ro(cj * o.x() - sj * o.y(), sj * o.x() + cj * o.y());
    r += ro;
    v += (omega + w.sigma[j]) * Vector2d(-ro.y(), ro.x());
  }
  State x;
  x.q.resize(3 + n);
  x.v.resize(3 + n);
  x.q << r, th, xr.segment(1, n);
  x.v << v, omega, xr.tail(n);
  return x;
}

Vector2d endEffectorAboutCentreOfMass(const BarycentricModel& m, const VectorXd& xr) {
  Vector2d p = Vector2d::Zero();
  double phi = xr[0];
  for (int j = 0; j <= m.joints; ++j) {
    if (j > 0) phi += xr[j];
    const double c = cos(phi), s = sin(phi);
    const Vector2d& e = m.ee_offset[j];
    p += Vector2d(c * e.x() - s * e.y(), s * e.x() + c * e.y());
  }
  return p;
}

VectorXd reducedDerivative(const BarycentricModel& m, const VectorXd& xr, const VectorXd& u, double L) {
  const int n = m.joints;
  detail::ReducedWork<double> w;
  VectorXd dx(2 * n + 1);
  Eigen::Ref<VectorXd> ddtheta = dx.tail(n);
  dx[0] = detail::reducedField(m, xr.segment(1, n), xr.tail(n), u, L, ddtheta, w);
  dx.segment(1, n) = xr.tail(n);
  return dx;
}

// ---------------------------------------------------------------------------------------

namespace {

/// One shooting interval with its sensitivities and the outputs with their Jacobian: in
/// closed form (AnalyticStepper) or by forward AD (AdStepper, the reference).
class StepperBase {
 public:
  virtual ~StepperBase() = default;
  virtual void step(const BarycentricModel& m, double L, double h, int substeps, const VectorXd& x, const VectorXd& u,
                    VectorXd& next, MatrixXd* Fx, MatrixXd* Fu) = 0;
  virtual void output(const BarycentricModel& m, double L, const VectorXd& x, VectorXd& y, MatrixXd& Jy) = 0;
  /// step() with the sensitivities and output() at x, sharing the first stage's work.
  virtual void stepWithOutput(const BarycentricModel& m, double L, double h, int substeps, const VectorXd& x,
                              const VectorXd& u, VectorXd& next, MatrixXd& Fx, MatrixXd& Fu, VectorXd& y,
                              MatrixXd& Jy) = 0;
};

/// The interval without derivatives (both steppers share it, so their values agree exactly).
template <int NJ>
void plainInterval(const BarycentricModel& m, double L, double h, int substeps, const VectorXd& x, const VectorXd& u,
                   VectorXd& next, detail::ReducedRk4<double, NJ>& rk4) {
  const int n = m.joints, nx = 2 * n + 1;
  std::array<double, detail::kMaxBodies> tau;
  for (int i = 0; i < n; ++i) tau[i] = u[i];
  std::array<double, 2 * detail::kMaxBodies> xv;
  for (int i = 0; i < nx; ++i) xv[i] = x[i];
  rk4.interval(m, xv, tau.data(), L, h, substeps);
  for (int i = 0; i < nx; ++i) next[i] = xv[i];
}

/// step() and stepWithOutput() of a stepper whose `run` computes the interval with its
/// derivatives (and the outputs when asked) and whose `plain_` integrates without them.
template <class Derived, int NJ>
class StepperWith : public StepperBase {
 public:
  void step(const BarycentricModel& m, double L, double h, int substeps, const VectorXd& x, const VectorXd& u,
            VectorXd& next, MatrixXd* Fx, MatrixXd* Fu) override {
    if (!Fx && !Fu) return plainInterval(m, L, h, substeps, x, u, next, plain_);
    self().run(m, L, h, substeps, x, u, next, Fx, Fu, nullptr, nullptr);
  }
  void stepWithOutput(const BarycentricModel& m, double L, double h, int substeps, const VectorXd& x,
                      const VectorXd& u, VectorXd& next, MatrixXd& Fx, MatrixXd& Fu, VectorXd& y,
                      MatrixXd& Jy) override {
    self().run(m, L, h, substeps, x, u, next, &Fx, &Fu, &y, &Jy);
  }

 protected:
  detail::ReducedRk4<double, NJ> plain_;

 private:
  Derived& self() { return static_cast<Derived&>(*this); }
};

/// The outputs' rows other than r_ee, v_ee and ω_s: Θ_s, θ̇, θ (exact, linear).
inline void linearOutputs(int n, const VectorXd& x, VectorXd& y, MatrixXd& Jy) {
  y[4] = x[0];
  Jy(4, 0) = 1.0;
  for (int i = 0; i < n; ++i) {
    y[6 + i] = x[1 + n + i];
    Jy(6 + i, 1 + n + i) = 1.0;
    y[6 + n + i] = x[1 + i];
    Jy(6 + n + i, 1 + i) = 1.0;
  }
}

/// Writes r_ee, v_ee (rotated by Θ_s) and ω_s with their derivatives in directions
/// base … base + K − 1 of (θ, θ̇) (directions beyond 2n are ignored).
template <typename D>
void curvedOutputs(int n, double th, const D* pos, const D* vel, const D& omega, int base, int K, VectorXd& y,
                   MatrixXd& Jy) {
  const double c0 = cos(th), s0 = sin(th);
  // Rotate by Θ_s; ∂/∂Θ_s of a rotated vector is k × it.
  const D px = c0 * pos[0] - s0 * pos[1], py = s0 * pos[0] + c0 * pos[1];
  const D vx = c0 * vel[0] - s0 * vel[1], vy = s0 * vel[0] + c0 * vel[1];
  const D* rows[5] = {&px, &py, &vx, &vy, &omega};
  for (int r = 0; r < 5; ++r) {
    const int row = r < 4 ? r : 5;
    y[row] = rows[r]->val;
    for (int d = 0; d < K && base + d < 2 * n; ++d) Jy(row, 1 + base + d) = rows[r]->der[d];
  }
  Jy(0, 0) = -py.val;
  Jy(1, 0) = px.val;
  Jy(2, 0) = -vy.val;
  Jy(3, 0) = vx.val;
}

/// curvedOutputs() from closed-form derivatives: the same rotation applied to the values
/// (hence the same rounding) and to each (θ, θ̇) column.
inline void curvedOutputs(int n, double th, const double* pos, const double* vel, double omega,
                          const detail::PlanarColumn* dpos, const detail::PlanarColumn* dvel, const double* domega,
                          VectorXd& y, MatrixXd& Jy) {
  const double c0 = cos(th), s0 = sin(th);
  const double px = c0 * pos[0] - s0 * pos[1], py = s0 * pos[0] + c0 * pos[1];
  const double vx = c0 * vel[0] - s0 * vel[1], vy = s0 * vel[0] + c0 * vel[1];
  y[0] = px;
  y[1] = py;
  y[2] = vx;
  y[3] = vy;
  y[5] = omega;
  for (int a = 0; a < 2 * n; ++a) {
    Jy(0, 1 + a) = c0 * dpos[a][0] - s0 * dpos[a][1];
    Jy(1, 1 + a) = s0 * dpos[a][0] + c0 * dpos[a][1];
    Jy(2, 1 + a) = c0 * dvel[a][0] - s0 * dvel[a][1];
    Jy(3, 1 + a) = s0 * dvel[a][0] + c0 * dvel[a][1];
    Jy(5, 1 + a) = domega[a];
  }
  Jy(0, 0) = -py;
  Jy(1, 0) = px;
  Jy(2, 0) = -vy;
  Jy(3, 0) = vx;
}

/// Exact derivatives in closed form (detail::fieldJacobian chained through RK4's stages),
/// for NJ joints (0: any number, at run time).
template <int NJ>
class AnalyticStepper final : public StepperWith<AnalyticStepper<NJ>, NJ> {
  friend class StepperWith<AnalyticStepper<NJ>, NJ>;

 public:
  void output(const BarycentricModel& m, double L, const VectorXd& x, VectorXd& y, MatrixXd& Jy) override {
    const int n = m.joints, nb = n + 1;
    detail::ReducedRk4Tangent<NJ>& t = tangent_;
    detail::relativeAngles<NJ>(m, x.segment(1, n), t.w);
    detail::inertiaTerms<NJ>(m, t.w);
    const double omega = detail::baseRate<NJ>(m, x.tail(n), L, t.w);
    for (int j = 0; j < nb; ++j) t.w.phid[j] = omega + t.w.sigma[j];
    detail::baseRateJacobian(m, t.w, t.jac);
    double pos[2], vel[2];
    detail::endEffectorInBaseFrame<NJ>(m, omega, t.w, pos, vel);
    detail::endEffectorJacobianInBaseFrame(m, t.w, t.jac, pos, t.ee_dpos.data(), t.ee_dvel.data());
    Jy.setZero();
    curvedOutputs(n, x[0], pos, vel, omega, t.ee_dpos.data(), t.ee_dvel.data(), t.jac.omega.data(), y, Jy);
    linearOutputs(n, x, y, Jy);
  }

 private:
  void run(const BarycentricModel& m, double L, double h, int substeps, const VectorXd& x, const VectorXd& u,
           VectorXd& next, MatrixXd* Fx, MatrixXd* Fu, VectorXd* y, MatrixXd* Jy) {
    const int n = m.joints, nx = 2 * n + 1;
    std::array<double, detail::kMaxBodies> tau;
    for (int i = 0; i < n; ++i) tau[i] = u[i];
    detail::ReducedRk4Tangent<NJ>& t = tangent_;
    typename detail::ReducedRk4Tangent<NJ>::Vec xv;
    for (int i = 0; i < nx; ++i) xv[i] = x[i];
    t.interval(m, xv, tau.data(), L, h, substeps, y != nullptr);
    for (int r = 0; r < nx; ++r) next[r] = xv[r];
    // T's columns are (θ, θ̇, u); Θ_s(0)'s column of ∂F/∂x is e_0.
    if (Fx)
      for (int r = 0; r < nx; ++r) {
        (*Fx)(r, 0) = r == 0 ? 1.0 : 0.0;
        for (int a = 0; a < 2 * n; ++a) (*Fx)(r, 1 + a) = t.T[r][a];
      }
    if (Fu)
      for (int r = 0; r < nx; ++r)
        for (int i = 0; i < n; ++i) (*Fu)(r, i) = t.T[r][2 * n + i];
    if (y) {
      Jy->setZero();
      curvedOutputs(n, x[0], t.ee_pos, t.ee_vel, t.omega0, t.ee_dpos.data(), t.ee_dvel.data(), t.domega0.data(), *y,
                    *Jy);
      linearOutputs(n, x, *y, *Jy);
    }
  }

  detail::ReducedRk4Tangent<NJ> tangent_;
};

/// Exact derivatives by forward AD for one derivative width K (directions θ, θ̇, u: 3n ≤ K,
/// else in chunks): the reference the closed form is tested against.
template <int K>
class AdStepper final : public StepperWith<AdStepper<K>, 0> {
  friend class StepperWith<AdStepper<K>, 0>;

 public:
  using D = ad::Dual<K>;

  void output(const BarycentricModel& m, double L, const VectorXd& x, VectorXd& y, MatrixXd& Jy) override {
    const int n = m.joints, nstate = 2 * n;  // directions θ, θ̇
    Jy.setZero();
    for (int base = 0; base < nstate; base += K) {
      std::array<D, detail::kMaxBodies> theta, dtheta;
      for (int i = 0; i < n; ++i) {
        theta[i] = D(x[1 + i]);
        dtheta[i] = D(x[1 + n + i]);
      }
      for (int d = 0; d < K && base + d < nstate; ++d) {
        const int dir = base + d;
        if (dir < n) theta[dir].der[d] = 1.0;
        else dtheta[dir - n].der[d] = 1.0;
      }
      detail::ReducedWork<D>& w = dual_.w;
      detail::relativeAngles(m, theta, w);
      detail::inertiaTerms(m, w);
      const D omega = detail::baseRate(m, dtheta, L, w);
      D pos[2], vel[2];
      detail::endEffectorInBaseFrame(m, omega, w, pos, vel);
      curvedOutputs(n, x[0], pos, vel, omega, base, K, y, Jy);
    }
    linearOutputs(n, x, y, Jy);
  }

 private:
  void run(const BarycentricModel& m, double L, double h, int substeps, const VectorXd& x, const VectorXd& u,
           VectorXd& next, MatrixXd* Fx, MatrixXd* Fu, VectorXd* y, MatrixXd* Jy) {
    const int n = m.joints, nx = 2 * n + 1, ndir = 3 * n;
    if (Fx) {
      Fx->setZero();
      (*Fx)(0, 0) = 1.0;  // Θ_s enters nothing but itself
    }
    if (Jy) Jy->setZero();
    for (int base = 0; base < ndir; base += K) {
      // Directions: θ_i → i, θ̇_i → n + i, u_i → 2n + i (Θ_s has none).
      for (int i = 0; i < nx; ++i) xd_[i] = D(x[i]);
      for (int i = 0; i < n; ++i) ud_[i] = D(u[i]);
      for (int d = 0; d < K && base + d < ndir; ++d) {
        const int dir = base + d;
        if (dir < 2 * n) xd_[1 + dir].der[d] = 1.0;
        else ud_[dir - 2 * n].der[d] = 1.0;
      }
      dual_.interval(m, xd_, ud_.data(), L, h, substeps, y != nullptr);
      if (y) curvedOutputs(n, x[0], dual_.ee_pos, dual_.ee_vel, dual_.omega0, base, K, *y, *Jy);
      for (int r = 0; r < nx; ++r) {
        next[r] = xd_[r].val;
        for (int d = 0; d < K && base + d < ndir; ++d) {
          const int dir = base + d;
          if (dir < 2 * n) {
            if (Fx) (*Fx)(r, 1 + dir) = xd_[r].der[d];
          } else if (Fu) {
            (*Fu)(r, dir - 2 * n) = xd_[r].der[d];
          }
        }
      }
    }
    if (y) linearOutputs(n, x, *y, *Jy);
  }

  detail::ReducedRk4<D> dual_;
  std::array<D, 2 * detail::kMaxBodies> xd_;
  std::array<D, detail::kMaxBodies> ud_;
};

std::unique_ptr<StepperBase> makeAnalyticStepper(int joints) {
  // The paper's arm and its neighbours with the joint count fixed at compile time.
  switch (joints) {
    case 1: return std::make_unique<AnalyticStepper<1>>();
    case 2: return std::make_unique<AnalyticStepper<2>>();
    case 3: return std::make_unique<AnalyticStepper<3>>();
    case 4: return std::make_unique<AnalyticStepper<4>>();
    case 5: return std::make_unique<AnalyticStepper<5>>();
    case 6: return std::make_unique<AnalyticStepper<6>>();
    default: return std::make_unique<AnalyticStepper<0>>();
  }
}

std::unique_ptr<StepperBase> makeAdStepper(int joints) {
  // The smallest width that covers (θ, θ̇, u) in one pass, else passes of 24.
  switch (joints) {
    case 1: return std::make_unique<AdStepper<3>>();
    case 2: return std::make_unique<AdStepper<6>>();
    case 3: return std::make_unique<AdStepper<9>>();
    case 4: return std::make_unique<AdStepper<12>>();
    default: return std::make_unique<AdStepper<24>>();
  }
}

}  // namespace

struct ReducedShootingModel::Impl {
  BarycentricModel model;
  double h;
  int substeps;
  double angular = 0;
  std::unique_ptr<StepperBase> analytic;   // the default
  std::unique_ptr<StepperBase> automatic;  // forward AD, made when first asked for
  StepperBase* stepper;
  Impl(const SystemParams& sys, double hh, int ss)
      : model(sys), h(hh), substeps(std::max(1, ss)), analytic(makeAnalyticStepper(model.joints)),
        stepper(analytic.get()) {}
};

ReducedShootingModel::ReducedShootingModel(const SystemParams& sys, double interval, int substeps)
    : impl_(new Impl(sys, interval, substeps)) {}
ReducedShootingModel::~ReducedShootingModel() = default;
int ReducedShootingModel::nx() const { return 2 * impl_->model.joints + 1; }
int ReducedShootingModel::nu() const { return impl_->model.joints; }
int ReducedShootingModel::ny() const { return 6 + 2 * impl_->model.joints; }
void ReducedShootingModel::setAngularMomentum(double L) { impl_->angular = L; }
void ReducedShootingModel::setAnalyticDerivatives(bool analytic) {
  if (!analytic && !impl_->automatic) impl_->automatic = makeAdStepper(impl_->model.joints);
  impl_->stepper = analytic ? impl_->analytic.get() : impl_->automatic.get();
}
bool ReducedShootingModel::analyticDerivatives() const { return impl_->stepper == impl_->analytic.get(); }
const BarycentricModel& ReducedShootingModel::barycentric() const { return impl_->model; }

void ReducedShootingModel::step(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd* Fx, MatrixXd* Fu) {
  const int nx = this->nx(), nu = this->nu();
  if (next.size() != nx) next.resize(nx);
  if (Fx && (Fx->rows() != nx || Fx->cols() != nx)) Fx->resize(nx, nx);
  if (Fu && (Fu->rows() != nx || Fu->cols() != nu)) Fu->resize(nx, nu);
  impl_->stepper->step(impl_->model, impl_->angular, impl_->h, impl_->substeps, x, u, next, Fx, Fu);
}

void ReducedShootingModel::stepWithOutput(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd& Fx,
                                          MatrixXd& Fu, VectorXd& y, MatrixXd& Jy) {
  const int nx = this->nx(), nu = this->nu(), ny = this->ny();
  if (next.size() != nx) next.resize(nx);
  if (Fx.rows() != nx || Fx.cols() != nx) Fx.resize(nx, nx);
  if (Fu.rows() != nx || Fu.cols() != nu) Fu.resize(nx, nu);
  if (y.size() != ny) y.resize(ny);
  if (Jy.rows() != ny || Jy.cols() != nx) Jy.resize(ny, nx);
  impl_->stepper->stepWithOutput(impl_->model, impl_->angular, impl_->h, impl_->substeps, x, u, next, Fx, Fu, y, Jy);
}

void ReducedShootingModel::output(const VectorXd& x, VectorXd& y, MatrixXd& Jy) {
  const int nx = this->nx(), ny = this->ny();
  if (y.size() != ny) y.resize(ny);
  if (Jy.rows() != ny || Jy.cols() != nx) Jy.resize(ny, nx);
  impl_->stepper->output(impl_->model, impl_->angular, x, y, Jy);
}

}  // namespace spacearm
