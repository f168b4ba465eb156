// A controller type of one's own, in one file: a joint-space PD that holds the arm's start
// angles, registered with its factory and its parameters. The scenario file then takes it
// ("controller": {"type": "hold", "hold": {"kp": …}}), strictly, like the built-in ones,
// and the simulator runs it.
#include <spacearm/controller.hpp>
#include <spacearm/parameter_declarer.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>

#include <cstdio>

namespace {

using namespace spacearm;

class HoldController : public Controller {
 public:
  HoldController(VectorXd start, double kp, double kd) : start_(std::move(start)), kp_(kp), kd_(kd) {}
  std::string name() const override { return "hold"; }
  // Every 2 ms: a stiff joint loop sampled at the scenario's 50 ms would not be stable.
  double period() const override { return 0.002; }
  ControlOutput compute(const ControlInput& in) override {
    const int n = static_cast<int>(start_.size());
    ControlOutput out;
    out.torque = -kp_ * (in.state->q.tail(n) - start_) - kd_ * in.state->v.tail(n);
    return out;
  }

 private:
  VectorXd start_;
  double kp_, kd_;
};

double value(const Scenario& s, const char* key) { return findParameter(s, key)->get(s); }

}  // namespace

int main() {
  registerController({"hold", "Hold", "a joint PD that holds the start angles",
                      [](const Scenario& s) -> std::unique_ptr<Controller> {
                        const int n = s.system.joints();
                        return std::make_unique<HoldController>(s.initial.q.tail(n), value(s, "controller.hold.kp"),
                                                                value(s, "controller.hold.kd"));
                      },
                      [](ParameterDeclarer& d) {
                        documented(nonNegative(d.setting("controller.hold.kp", "Hold", "K_p", "N·m/rad", 20.0)),
                                   "Stiffness of each joint about its start angle");
                        documented(nonNegative(d.setting("controller.hold.kd", "Hold", "K_d", "N·m·s/rad", 5.0)),
                                   "Damping of each joint");
                      }});
  // The paper's system with the arm's joints set moving: the controller brings them back to
  // where they started. Written as a file and read back, with an override, as a user would.
  Scenario paper = paperScenario();
  paper.controller.type = "hold";
  paper.controller.settings["controller.hold.kp"] = 40;
  paper.simulation.duration = 3;
  paper.initial.v.tail(2) << 0.2, -0.1;
  const Scenario s = parseScenario(scenarioToJson(paper), ".", {"controller.hold.kd=8"});
  std::printf("controller %s, kp %g, kd %g\n", s.controller.type.c_str(), value(s, "controller.hold.kp"),
              value(s, "controller.hold.kd"));
  Simulation sim(s);
  sim.run();
  const SimulationResult run = sim.result();
  const int n = s.system.joints();
  const VectorXd drift = run.endState().q.tail(n) - s.initial.q.tail(n);
  std::printf("after %.1f s the joints are %.2e rad from their start\n", run.endTime(), drift.cwiseAbs().maxCoeff());
  try {
    parseScenario(scenarioToJson(s), ".", {"controller.hold.kp=-1"});
  } catch (const InputError& e) {
    std::printf("refused: %s\n", e.what());
  }
  return 0;
}
