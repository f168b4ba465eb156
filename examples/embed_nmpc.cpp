// The NMPC in a loop of one's own: the paper's satellite and arm, a square reference, the
// real-time iteration every 50 ms, the plant integrated by RK4; prints the torques.
#include <spacearm/nmpc.hpp>
#include <spacearm/reference.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>

#include <cstdio>

int main() {
  using namespace spacearm;
  const Scenario paper = paperScenario();  // the system, its initial state, the weights
  NmpcSettings settings = paper.controller.nmpc;
  settings.solver.method = "rti";
  NmpcController nmpc(paper.system, settings);
  const auto square = makeSquare(endEffector(paper.system, paper.initial.q), 0.2, 5.0, 180.0, true, 2.0);

  ForwardDynamics plant(paper.system);
  State x = paper.initial;
  const double period = 0.05, step = 0.001;
  for (int k = 0; k <= 40; ++k) {
    ControlInput in;
    in.t = k * period;
    in.state = &x;
    in.reference = square.get();
    in.control_period = period;
    const ControlOutput u = nmpc.compute(in);
    if (k % 4 == 0)
      std::printf("t = %4.2f s  u = (%+.4f, %+.4f) N m  %s\n", in.t, u.torque[0], u.torque[1], toString(u.status).c_str());
    for (int i = 0; i < 50; ++i) rk4Step(plant, x, u.torque, step);
  }
  return 0;
}
