// MSAC as a controller type: its factory and its section of the scenario's parameters.
#include <spacearm/controller.hpp>
#include <spacearm/msac.hpp>
#include <spacearm/parameter_declarer.hpp>
#include <spacearm/scenario.hpp>

namespace spacearm {

namespace {

void declareMsacParameters(ParameterDeclarer& d) {
  const std::string gm = "MSAC";
  documented(d.text([](Scenario& s) -> std::string& { return s.controller.msac.jacobian; }, "controller.jacobian", gm,
                  "Jacobian variant", {"dynamic_inverse", "dynamic_transpose", "geometric_inverse", "geometric_transpose"},
                  {"J_Dyn⁻¹  dynamic, inverse", "J_Dynᵀ  dynamic, transpose", "J_M⁻¹  geometric, inverse",
                   "J_Mᵀ  geometric, transpose"}),
           "Which Jacobian maps the task-space law to joint torques");
  auto gain = [&](const std::string& name, const std::string& label, const std::string& unit,
                  std::function<double&(Scenario&)> field, const std::string& text) {
    documented(nonNegative(d.number("controller.gains." + name, gm, label, unit, std::move(field))), text);
  };
  gain("kp0", "K_p0", "", [](Scenario& s) -> double& { return s.controller.msac.gains.kp0; }, "Fixed proportional gain");
  gain("kd0", "K_d0", "", [](Scenario& s) -> double& { return s.controller.msac.gains.kd0; }, "Fixed derivative gain");
  gain("alpha", "α (y_e = e_v + α e_p)", "1/s", [](Scenario& s) -> double& { return s.controller.msac.gains.alpha; },
       "Weight of the position error in the adaptation's output error");
  gain("sigma", "σ-modification", "1/s", [](Scenario& s) -> double& { return s.controller.msac.gains.sigma; },
       "Leakage that keeps the adaptive gains bounded");
  gain("gamma_pp", "Γ_pP", "", [](Scenario& s) -> double& { return s.controller.msac.gains.gamma_pp; },
       "Proportional adaptation of K_p");
  gain("gamma_pi", "Γ_pI", "", [](Scenario& s) -> double& { return s.controller.msac.gains.gamma_pi; },
       "Integral adaptation of K_p");
  gain("gamma_dp", "Γ_dP", "", [](Scenario& s) -> double& { return s.controller.msac.gains.gamma_dp; },
       "Proportional adaptation of K_d");
  gain("gamma_di", "Γ_dI", "", [](Scenario& s) -> double& { return s.controller.msac.gains.gamma_di; },
       "Integral adaptation of K_d");
  gain("damping", "DLS damping", "m", [](Scenario& s) -> double& { return s.controller.msac.gains.damping; },
       "Damped least squares near singularities");
  documented(positive(d.number("controller.gains.period", gm, "MSAC period", "s",
                             [](Scenario& s) -> double& { return s.controller.msac.gains.period; })),
           "MSAC's own update period (it runs faster than the control period)");
}

}  // namespace

void registerMsac() {
  registerController({"msac", "MSAC", "the adaptive controller, with one of four Jacobians", [](const Scenario& s) {
                        if (s.reference.type == "joint")
                          throw InputError(
                              "controller.type: \"msac\" tracks end-effector references; reference.type \"joint\" needs \"nmpc\"");
                        const bool ff = s.reference.type == "planned" && s.reference.feedforward;
                        return std::make_unique<MsacController>(s.system, s.controller.msac, ff);
                      },
                      declareMsacParameters, [](const Scenario& s) -> std::unique_ptr<SpatialController> {
                        if (s.reference.type == "joint")
                          throw InputError(
                              "controller.type: \"msac\" tracks end-effector references, not reference.type \"joint\"");
                        return std::make_unique<SpatialMsacController>(*s.spatial, s.controller.msac);
                      }});
}

}  // namespace spacearm
