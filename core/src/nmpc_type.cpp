// The NMPC as a controller type: its factory and its section of the scenario's parameters.
#include <spacearm/controller.hpp>
#include <spacearm/nmpc.hpp>
#include <spacearm/parameter_declarer.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/spatial_nmpc.hpp>

#include <set>

namespace spacearm {

namespace {

void declareNmpcKeys(ParameterDeclarer& d) {
  const std::string gn = "NMPC";
  documented(positive(d.number("controller.horizon", gn, "Horizon T", "s",
                             [](Scenario& s) -> double& { return s.controller.nmpc.horizon; })),
           "Prediction horizon (the paper: 1 s)");
  documented(d.integer("controller.intervals", gn, "Intervals N", [](Scenario& s) -> int& { return s.controller.nmpc.intervals; }),
           "Shooting intervals over the horizon (the paper: 20)");
  auto weight = [&](const std::string& name, const std::string& label, const std::string& unit,
                    std::function<double&(Scenario&)> field, const std::string& text) {
    documented(nonNegative(d.number("controller.weights." + name, gn, label, unit, std::move(field))), text);
  };
  weight("ee_position.x", "Weight e.e. position x", "1/m²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.ee_position.x(); }, "The paper's W (10)");
  weight("ee_position.y", "Weight e.e. position y", "1/m²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.ee_position.y(); }, "The paper's W (10)");
  weight("ee_velocity.x", "Weight e.e. velocity x", "s²/m²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.ee_velocity.x(); },
         "On the end effector's velocity error; damps the torques' alternation between nodes");
  weight("ee_velocity.y", "Weight e.e. velocity y", "s²/m²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.ee_velocity.y(); },
         "On the end effector's velocity error; damps the torques' alternation between nodes");
  weight("base_attitude", "Weight satellite attitude", "1/rad²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.base_attitude; },
         "On the satellite's attitude, held at its initial value");
  weight("base_rate", "Weight satellite rate", "s²/rad²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.base_rate; }, "On the satellite's angular rate");
  weight("joint_rates", "Weight joint rates", "s²/rad²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.joint_rates; },
         "On the joint rates (their reference's, for a joint motion)");
  weight("torques", "Weight torques", "1/(N·m)²", [](Scenario& s) -> double& { return s.controller.nmpc.weights.torques; },
         "On the torques' departure from the plan's feed-forward (zero without a plan)");
  weight("torque_increments", "Weight torque increments", "1/(N·m)²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.torque_increments; },
         "On each step of the torques, u_k − u_{k−1}, the first from the torque applied before");
  weight("torque_rate", "Weight torque rate", "s²/(N·m)²",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.torque_rate; },
         "On ((u_k − u_{k−1})/Δt_k)²: Δt is the control period for the applied torque's step, T/N after it");
  weight("terminal", "Terminal weight factor", "",
         [](Scenario& s) -> double& { return s.controller.nmpc.weights.terminal; },
         "Factor on the last node's position and velocity weights");
  documented(nonNegative(d.number("controller.torque_rate_limit", gn, "Torque rate limit", "N·m/s",
                                [](Scenario& s) -> double& { return s.controller.nmpc.torque_rate_limit; })),
           "Hard bound on each joint torque's rate, an actuator's slew limit (0: none): the applied torque's "
           "step over a control period and the plan's over T/N");

  documented(d.text([](Scenario& s) -> std::string& { return s.controller.nmpc.solver.method; }, "controller.solver.method",
                  gn, "Solver method", {"ipopt", "rti", "sqp"}, {"Ipopt", "RTI", "SQP"}),
           "ipopt: interior point, each call to convergence; rti: one Gauss–Newton SQP iteration per call, split "
           "into a preparation before the state is measured and a feedback once it is; sqp: the same QP iterated "
           "to convergence");
  documented(d.text([](Scenario& s) -> std::string& { return s.controller.nmpc.solver.budget; }, "controller.solver.budget",
                  gn, "Solver budget", {"iterations", "wall_clock"}, {"Iterations", "Wall clock"}),
           "iterations: max_iterations bounds a call and its time is only measured, so a run does not depend on "
           "the machine; wall_clock: max_time_ms is enforced (at most the control period)");
  documented(d.text([](Scenario& s) -> std::string& { return s.controller.nmpc.solver.prediction; },
                  "controller.solver.prediction", gn, "Prediction model", {"reduced", "full"}, {"Reduced", "Full"}),
           "reduced: base attitude, joint angles and rates with the momenta held (exact for a free-floating "
           "system); full: all 2(n+3) states. The exact Hessian needs full");
  documented(d.integer("controller.solver.max_iterations", gn, "Solver iterations per call",
                     [](Scenario& s) -> int& { return s.controller.nmpc.solver.max_iterations; }),
           "Iteration limit of one call");
  documented(d.integer("controller.solver.qp_max_iterations", gn, "QP iterations per call",
                     [](Scenario& s) -> int& { return s.controller.nmpc.solver.qp_max_iterations; }),
           "Active-set iterations of the box QP that RTI and SQP solve when a torque bound is active");
  documented(positive(d.number("controller.solver.max_time_ms", gn, "Solver time per call", "ms",
                             [](Scenario& s) -> double& { return s.controller.nmpc.solver.max_time_ms; })),
           "Enforced with the wall-clock budget, else only measured");
  documented(d.text([](Scenario& s) -> std::string& { return s.controller.nmpc.solver.hessian; }, "controller.solver.hessian",
                  gn, "Hessian", {"gauss_newton", "exact"}, {"Gauss–Newton", "Exact"}),
           "Ipopt's Hessian: Gauss–Newton, or exact (with prediction full)");
  documented(d.integer("controller.solver.substeps", gn, "RK4 substeps per interval",
                     [](Scenario& s) -> int& { return s.controller.nmpc.solver.substeps; }),
           "RK4 steps of the prediction model per shooting interval");
  Parameter& threads = documented(d.integer("controller.solver.threads", gn, "Solver threads",
                                            [](Scenario& s) -> int& { return s.controller.nmpc.solver.threads; }),
                                  "Threads that linearise a spatial system's shooting intervals in RTI and SQP, each "
                                  "thread a contiguous run of them; the plan is the same to the bit with any number");
  threads.max = 16;
  threads.applies = [](const Scenario& s) { return s.spatial.has_value(); };
  documented(positive(d.number("controller.solver.tolerance", gn, "Solver tolerance", "",
                             [](Scenario& s) -> double& { return s.controller.nmpc.solver.tolerance; })),
           "Convergence tolerance of Ipopt and SQP");
  documented(d.boolean("controller.solver.delay_compensation", gn, "Delay compensation",
                     [](Scenario& s) -> bool& { return s.controller.nmpc.solver.delay_compensation; }),
           "With simulation.delay, plan from the state predicted at t + delay by the model driven by the "
           "torques already sent, instead of from the measured state");

}

/// The keys, with those the spatial form has no use for yet kept to planar scenarios, and
/// the end effector's third weight for spatial ones.
void declareNmpcParameters(ParameterDeclarer& d) {
  std::vector<Parameter> keys;
  ParameterDeclarer own(keys);
  declareNmpcKeys(own);
  static const std::set<std::string> planar_only = {
      "controller.weights.base_rate",   "controller.weights.torque_rate", "controller.torque_rate_limit",
      "controller.solver.prediction",   "controller.solver.hessian",      "controller.solver.delay_compensation"};
  for (Parameter& p : keys) {
    if (planar_only.count(p.key))
      p.applies = [also = p.applies](const Scenario& s) { return !s.spatial && (!also || also(s)); };
    d.adopt(std::move(p));
  }
  Parameter& z = documented(nonNegative(d.number("controller.weights.ee_position.z", "NMPC", "Weight e.e. position z",
                                                 "1/m²", [](Scenario& s) -> double& {
                                                   return s.controller.nmpc.weights.ee_position_z;
                                                 })),
                            "A spatial system's third coordinate");
  z.applies = [](const Scenario& s) { return s.spatial.has_value(); };
  Parameter& vz = documented(nonNegative(d.number("controller.weights.ee_velocity.z", "NMPC", "Weight e.e. velocity z",
                                                  "s²/m²", [](Scenario& s) -> double& {
                                                    return s.controller.nmpc.weights.ee_velocity_z;
                                                  })),
                             "A spatial system's third coordinate");
  vz.applies = z.applies;
  Parameter& orientation = documented(
      nonNegative(d.number("controller.weights.ee_orientation", "NMPC", "Weight e.e. orientation", "1/rad²",
                           [](Scenario& s) -> double& { return s.controller.nmpc.weights.ee_orientation; })),
      "On a spatial end effector's orientation (sin θ · axis of its turn from ee_orientation_target), a soft goal");
  orientation.applies = z.applies;
  const char* quaternion[4] = {"qw", "qx", "qy", "qz"};
  static const Eigen::Vector4d identity(1, 0, 0, 0);  // until a file or --set gives the target
  for (int k = 0; k < 4; ++k) {
    Parameter& p = d.numberIn("controller.ee_orientation_target." + std::to_string(k), "NMPC",
                              std::string("Target e.e. orientation ") + quaternion[k], "", [k](Scenario& s) -> double* {
                                auto& target = s.controller.nmpc.ee_orientation_target;
                                if (!target) target = identity;
                                return &(*target)[k];
                              });
    p.get = [k](const Scenario& s) {
      const auto& target = s.controller.nmpc.ee_orientation_target;
      return (target ? *target : identity)[k];
    };
    p.applies = z.applies;
    p.present = [](const Scenario& s) { return s.controller.nmpc.ee_orientation_target.has_value(); };
    p.default_text = "the orientation at the start";
    p.doc = "The unit quaternion [qw, qx, qy, qz] (within 1e-9) that turns the last link's frame into the world frame, "
            "held by weights.ee_orientation";
  }
}

}  // namespace

void registerNmpc() {
  registerController({"nmpc", "NMPC", "the nonlinear model predictive controller", [](const Scenario& s) {
                        const bool ff = s.reference.type == "planned" && s.reference.feedforward;
                        return std::make_unique<NmpcController>(s.system, s.controller.nmpc, ff);
                      },
                      declareNmpcParameters, [](const Scenario& s) -> std::unique_ptr<SpatialController> {
                        return std::make_unique<SpatialNmpcController>(*s.spatial, s.controller.nmpc);
                      }});
}

}  // namespace spacearm
