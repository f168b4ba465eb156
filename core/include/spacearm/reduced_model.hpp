#pragma once
/// The planar free-floating system on its reduced state, for fast prediction.
///
/// With no external force the system's centre of mass moves at constant velocity and the
/// angular momentum about it is constant (the momentum conservation behind the paper's
/// eqs. 21–23), so the base position and rate follow from x_r = [Θ_s, θ_1..n, θ̇_1..n]
/// (2n + 1 states instead of 2(n + 3)) and three constants. In the bodies' absolute angles
/// φ_0 = Θ_s, φ_j = Θ_s + θ_1 + … + θ_j, every body's position about the centre of mass is
/// Σ_j R(φ_j) V_ij with constant (barycentric) vectors V_ij, so the kinetic energy about the
/// centre of mass is ½ φ̇ᵀ D φ̇ with
///
///   D_jk = δ_jk I_j + A_jk cos(φ_j − φ_k) + B_jk sin(φ_j − φ_k),
///   A_jk = Σ_i m_i V_ij·V_ik,   B_jk = Σ_i m_i V_ij × V_ik,
///
/// and Lagrange's equations become D φ̈ = Q + G (φ̇ ∘ φ̇) with G_jk = ∂D_jk/∂φ_j
/// (antisymmetric) and Q_j = τ_j − τ_{j+1} the joint torques on the absolute angles.
/// The angular momentum about the centre of mass is 1ᵀ D φ̇, which fixes ω_s.
#include <spacearm/model.hpp>
#include <spacearm/ocp.hpp>

#include <memory>
#include <vector>

namespace spacearm {

/// The conserved quantities a reduced state leaves out.
struct ConservedMomenta {
  Vector2d com = Vector2d::Zero();           ///< the system's centre of mass at t = 0 [m]
  Vector2d com_velocity = Vector2d::Zero();  ///< its constant velocity [m/s]
  double angular = 0;                        ///< angular momentum about it [N m s]
};

/// Constant barycentric data of a planar chain: bodies 0 (the satellite) to n (the last link).
struct BarycentricModel {
  explicit BarycentricModel(const SystemParams& sys);
  int joints = 0;
  MatrixXd A, B;                      ///< (n+1) x (n+1), A symmetric, B antisymmetric
  VectorXd inertia;                   ///< I_j about each body's centre of mass (n+1)
  std::vector<Vector2d> base_offset;  ///< satellite CoM − system CoM = Σ_j R(φ_j) base_offset[j]
  std::vector<Vector2d> ee_offset;    ///< end effector − system CoM = Σ_j R(φ_j) ee_offset[j]
  /// The largest arm the reduced model takes (its scratch is fixed-size).
  static constexpr int kMaxJoints = 15;
};

/// x_r = [Θ_s, θ_1..n, θ̇_1..n] of a full state (size 2n + 1).
VectorXd reducedState(const State& x);
/// The momenta of a full state that the reduced state leaves out.
ConservedMomenta conservedMomenta(const SystemParams& sys, const State& x);
/// The full state of a reduced one, t seconds after the momenta were taken.
State fullState(const BarycentricModel& m, const VectorXd& xr, const ConservedMomenta& p, double t = 0);
/// The end effector about the centre of mass for a reduced state.
Vector2d endEffectorAboutCentreOfMass(const BarycentricModel& m, const VectorXd& xr);
/// ẋ_r = [ω_s, θ̇, θ̈] under the joint torques u (size n), for the angular momentum L about
/// the centre of mass.
VectorXd reducedDerivative(const BarycentricModel& m, const VectorXd& xr, const VectorXd& u, double L);

/// One shooting interval of the reduced model (RK4, `substeps` steps, torque held) with
/// exact ∂F/∂x, ∂F/∂u over (θ, θ̇, u) only (the dynamics do not depend on Θ_s): by default
/// in closed form, the vector field's Jacobian chained through RK4's stages by hand; by
/// forward AD as the reference (setAnalyticDerivatives(false)), equal to rounding.
/// Outputs as SatelliteShootingModel's, y = [r_ee (2), v_ee (2), Θ_s, ω_s, θ̇ (n), θ (n)], but
/// r_ee and v_ee relative to the centre of mass and its velocity: the caller subtracts the
/// centre of mass's motion from the references. No heap allocation per call.
class ReducedShootingModel : public ShootingModel {
 public:
  ReducedShootingModel(const SystemParams& sys, double interval, int substeps);
  ~ReducedShootingModel() override;
  int nx() const override;
  int nu() const override;
  int ny() const override;
  void step(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd* Fx, MatrixXd* Fu) override;
  void output(const VectorXd& x, VectorXd& y, MatrixXd& Jy) override;
  void stepWithOutput(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd& Fx, MatrixXd& Fu, VectorXd& y,
                      MatrixXd& Jy) override;
  /// The angular momentum about the centre of mass the prediction holds.
  void setAngularMomentum(double L);
  /// Closed-form derivatives (true, the default; for the paper's arm about 2.8x fewer
  /// instructions per interval) or forward AD (false, the reference).
  void setAnalyticDerivatives(bool analytic);
  bool analyticDerivatives() const;
  const BarycentricModel& barycentric() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace spacearm
