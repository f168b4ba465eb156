// A fixed-gain task-space PD through the transpose of the generalized Jacobian J*
// (Umetani–Yoshida): u = J*ᵀ (K_p e_p + K_d e_v), the baseline that shows what MSAC's
// adaptation adds, on planar and spatial systems. The whole controller type is this file:
// the laws, their factories and their parameters (controller.pd.*).
#include <spacearm/controller.hpp>
#include <spacearm/dynamics.hpp>
#include <spacearm/parameter_declarer.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/spatial.hpp>
#include <spacearm/spatial_reference.hpp>

namespace spacearm {

namespace {

constexpr const char* kKp = "controller.pd.kp";
constexpr const char* kKd = "controller.pd.kd";
constexpr const char* kPeriod = "controller.pd.period";

/// False, with the reason in `out`, for a reference without an end-effector point.
bool hasEndEffectorPoint(bool has_ee, ControlOutput& out) {
  if (has_ee) return true;
  out.status = ControlStatus::SolverFailure;
  out.message = "pd tracks end-effector references only";
  return false;
}

class PdController : public Controller {
 public:
  PdController(const SystemParams& model, double kp, double kd, double period, bool feedforward)
      : sys_(model), kp_(kp), kd_(kd), period_(period), feedforward_(feedforward) {}

  std::string name() const override { return "pd"; }
  double period() const override { return period_; }

  ControlOutput compute(const ControlInput& in) override {
    const State& x = *in.state;
    const ReferencePoint& r = in.preview->front();
    ControlOutput out;
    out.torque = VectorXd::Zero(sys_.joints());
    if (feedforward_ && r.u_ff.size() == sys_.joints()) out.torque = r.u_ff;
    if (!hasEndEffectorPoint(r.has_ee, out)) return out;
    const Vector2d ep = r.p - endEffector(sys_, x.q);
    const Vector2d ev = r.v - endEffectorVelocity(sys_, x.q, x.v);
    out.torque += dynamicJacobian(sys_, x.q).topRows(2).transpose() * (kp_ * ep + kd_ * ev);
    return out;
  }

 private:
  SystemParams sys_;
  double kp_, kd_, period_;
  bool feedforward_;
};

/// The same law on a spatial system: u = J*ᵀ (K_p e_p + K_d e_v) with the translational
/// rows of the 6 × n generalized Jacobian, e_p and e_v in the world frame.
class SpatialPdController : public SpatialController {
 public:
  SpatialPdController(const SpatialSystem& model, double kp, double kd, double period)
      : sys_(model), kp_(kp), kd_(kd), period_(period) {}

  std::string name() const override { return "pd"; }
  double period() const override { return period_; }

  ControlOutput compute(const SpatialControlInput& in) override {
    const State& x = *in.state;
    const SpatialReferencePoint& r = in.preview->front();
    ControlOutput out;
    out.torque = VectorXd::Zero(sys_.joints());
    if (!hasEndEffectorPoint(r.has_ee, out)) return out;
    const Vector3d ep = r.p - kinematics(sys_, x.q).ee;
    const Vector3d ev = r.v - endEffectorVelocity(sys_, x.q, x.v).head<3>();
    out.torque = dynamicJacobian(sys_, x.q).topRows(3).transpose() * (kp_ * ep + kd_ * ev);
    return out;
  }

 private:
  SpatialSystem sys_;
  double kp_, kd_, period_;
};

void declarePdParameters(ParameterDeclarer& d) {
  const std::string g = "PD";
  documented(nonNegative(d.setting(kKp, g, "K_p", "N/m", 400.0)), "Proportional gain on the end-effector position error");
  documented(nonNegative(d.setting(kKd, g, "K_d", "N·s/m", 40.0)), "Derivative gain on the end-effector velocity error");
  documented(positive(d.setting(kPeriod, g, "PD period", "s", 0.002)),
             "The PD's own update period (it runs faster than the control period)");
}

double setting(const Scenario& s, const char* key) { return findParameter(s, key)->get(s); }

}  // namespace

void registerPd() {
  registerController({"pd", "PD J*ᵀ", "a fixed-gain PD through the transpose of the generalized Jacobian",
                      [](const Scenario& s) -> std::unique_ptr<Controller> {
                        if (s.reference.type == "joint")
                          throw InputError(
                              "controller.type: \"pd\" tracks end-effector references; reference.type \"joint\" needs \"nmpc\"");
                        const bool ff = s.reference.type == "planned" && s.reference.feedforward;
                        return std::make_unique<PdController>(s.system, setting(s, kKp), setting(s, kKd),
                                                              setting(s, kPeriod), ff);
                      },
                      declarePdParameters, [](const Scenario& s) -> std::unique_ptr<SpatialController> {
                        if (s.reference.type == "joint")
                          throw InputError("controller.type: \"pd\" tracks end-effector references, not reference.type \"joint\"");
                        return std::make_unique<SpatialPdController>(*s.spatial, setting(s, kKp), setting(s, kKd),
                                                                     setting(s, kPeriod));
                      }});
}

}  // namespace spacearm
