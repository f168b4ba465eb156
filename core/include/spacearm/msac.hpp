#pragma once
/// Adaptive control in task space after the paper's eq. 20, u = J_M⁻¹ (K_p e_p − K_d e_v),
/// here with the errors taken as reference minus actual and the Jacobian term 𝒥 chosen:
///
///   e_p = r_ref − r_ee,  e_v = v_ref − v_ee,  y_e = e_v + α e_p
///   u   = u_ref + 𝒥 (K_p e_p + K_d e_v)
///   K_p = K_p0 + K_pP + K_pI,  K_pP = y_e e_pᵀ Γ_pP,  K̇_pI = y_e e_pᵀ Γ_pI − σ K_pI
///   K_d = K_d0 + K_dP + K_dI,  K_dP = y_e e_vᵀ Γ_dP,  K̇_dI = y_e e_vᵀ Γ_dI − σ K_dI
///
/// The paper gives the adaptation of K_p and K_d only by reference to its ref. [17] (Ulrich
/// and Sasiadek, "Modified simple adaptive control for a two-link space robot", ACC 2010).
/// The law above is this product's own:
/// a simple-adaptive-control gain adaptation (proportional plus integral terms driven by the
/// output error y_e, σ-modification leaking the integral ones so they stay bounded under
/// disturbances), not a transcription of [17]; in particular it has no reference model.
/// 𝒥 is J_Mᵀ (classical), J_M⁻¹, J_Dynᵀ or J_Dyn⁻¹ (J_Dyn by eq. 21), the inverses by
/// damped least squares near singular configurations.
#include <spacearm/controller.hpp>
#include <spacearm/controller_settings.hpp>
#include <spacearm/spatial.hpp>

#include <Eigen/Core>
#include <cmath>

namespace spacearm {

enum class MsacJacobian { GeometricTranspose, GeometricInverse, DynamicTranspose, DynamicInverse };
MsacJacobian msacJacobianFromString(const std::string& s);  ///< throws InputError

bool msacUsesDynamicJacobian(MsacJacobian variant);
bool msacUsesTranspose(MsacJacobian variant);

/// The gain adaptation above for a task of D coordinates (2 planar, 3 spatial): the
/// command K_p e_p + K_d e_v, with the integral gains carried from call to call.
template <int D>
class MsacAdaptation {
 public:
  using Vec = Eigen::Matrix<double, D, 1>;
  using Mat = Eigen::Matrix<double, D, D>;
  explicit MsacAdaptation(const MsacGains& gains) : g_(gains) { reset(); }
  void reset() {
    kp_i_.setZero();
    kd_i_.setZero();
    last_t_ = -1;
  }
  /// The command at time t; *kp_norm and *kd_norm get ‖K_p‖ and ‖K_d‖.
  Vec command(double t, const Vec& ep, const Vec& ev, double* kp_norm, double* kd_norm) {
    const Vec ye = ev + g_.alpha * ep;
    // Integral adaptive gains: K̇_I = y_e eᵀ Γ_I − σ K_I, the leak integrated exactly.
    const double dt = last_t_ < 0 ? 0.0 : t - last_t_;
    last_t_ = t;
    const double leak = std::exp(-g_.sigma * dt);
    kp_i_ = leak * kp_i_ + dt * g_.gamma_pi * ye * ep.transpose();
    kd_i_ = leak * kd_i_ + dt * g_.gamma_di * ye * ev.transpose();
    const Mat I = Mat::Identity();
    const Mat Kp = g_.kp0 * I + g_.gamma_pp * ye * ep.transpose() + kp_i_;
    const Mat Kd = g_.kd0 * I + g_.gamma_dp * ye * ev.transpose() + kd_i_;
    *kp_norm = Kp.norm();
    *kd_norm = Kd.norm();
    return Kp * ep + Kd * ev;
  }
  const Mat& integralKp() const { return kp_i_; }
  const Mat& integralKd() const { return kd_i_; }
  const MsacGains& gains() const { return g_; }

 private:
  MsacGains g_;
  Mat kp_i_, kd_i_;
  double last_t_ = -1;
};

/// 𝒥 (n x D) from the translational rows J (D x n) of the variant's Jacobian: Jᵀ, or the
/// damped least-squares inverse below.
MatrixXd msacMappingOf(const MatrixXd& J, bool transpose, double damping);

/// The task-space mapping 𝒥 (n x 2) of a variant at configuration q.
/// Damped least squares: J⁺ = Jᵀ (J Jᵀ + λ² 1)⁻¹ with λ² = damping² (1 − (σ_min/ε)²) for
/// σ_min < ε = 0.1 m (zero elsewhere), so the inverse is exact away from singularities.
MatrixXd msacMapping(const SystemParams& sys, const VectorXd& q, MsacJacobian variant, double damping);

class MsacController : public Controller {
 public:
  MsacController(const SystemParams& model, const MsacGains& gains, MsacJacobian variant, bool use_feedforward = true);
  /// The same from a scenario's settings (the Jacobian by name). Throws InputError for an
  /// unknown Jacobian.
  MsacController(const SystemParams& model, const MsacSettings& settings, bool use_feedforward = true)
      : MsacController(model, settings.gains, msacJacobianFromString(settings.jacobian), use_feedforward) {}
  std::string name() const override;
  double period() const override { return gains_.period; }
  ControlOutput compute(const ControlInput& in) override;
  void reset() override;
  std::vector<std::string> extraNames() const override { return {"kp_norm", "kd_norm"}; }

  const Eigen::Matrix2d& integralKp() const { return law_.integralKp(); }
  const Eigen::Matrix2d& integralKd() const { return law_.integralKd(); }

 private:
  SystemParams sys_;
  MsacGains gains_;
  MsacJacobian variant_;
  bool feedforward_;
  MsacAdaptation<2> law_;
};

/// The task-space mapping 𝒥 (n x 3) of a variant for a spatial system: the end effector's
/// position rows of the geometric (manipulatorJacobian) or generalized (dynamicJacobian)
/// Jacobian, transposed or inverted as for the planar system.
MatrixXd msacMapping(const SpatialSystem& sys, const VectorXd& q, MsacJacobian variant, double damping);

/// MSAC on a spatial system: the same law on the end effector's three coordinates.
class SpatialMsacController : public SpatialController {
 public:
  SpatialMsacController(const SpatialSystem& model, const MsacSettings& settings);
  std::string name() const override;
  double period() const override { return law_.gains().period; }
  ControlOutput compute(const SpatialControlInput& in) override;
  void reset() override { law_.reset(); }
  std::vector<std::string> extraNames() const override { return {"kp_norm", "kd_norm"}; }

 private:
  SpatialSystem sys_;
  MsacJacobian variant_;
  MsacAdaptation<3> law_;
};

}  // namespace spacearm
