#include "test_support.hpp"

#include <spacearm/dynamics.hpp>
#include <spacearm/msac.hpp>
#include <spacearm/nmpc.hpp>
#include <spacearm/ocp.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/study.hpp>

#include <gtest/gtest.h>

#include <Eigen/Dense>

using namespace spacearm;
using namespace spacearm::test;

namespace {

/// A planar double integrator p̈ = u, discretized exactly (ZOH): the linear test plant.
class DoubleIntegrator : public ShootingModel {
 public:
  explicit DoubleIntegrator(double dt) : dt_(dt) {}
  int nx() const override { return 4; }
  int nu() const override { return 2; }
  int ny() const override { return 2; }
  void step(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd* Fx, MatrixXd* Fu) override {
    next.resize(4);
    next.head<2>() = x.head<2>() + dt_ * x.tail<2>() + 0.5 * dt_ * dt_ * u;
    next.tail<2>() = x.tail<2>() + dt_ * u;
    if (Fx) {
      Fx->setIdentity(4, 4);
      Fx->topRightCorner<2, 2>() = dt_ * Eigen::Matrix2d::Identity();
    }
    if (Fu) {
      Fu->resize(4, 2);
      Fu->topRows<2>() = 0.5 * dt_ * dt_ * Eigen::Matrix2d::Identity();
      Fu->bottomRows<2>() = dt_ * Eigen::Matrix2d::Identity();
    }
  }
  void output(const VectorXd& x, VectorXd& y, MatrixXd& Jy) override {
    y = x.head<2>();
    Jy.setZero(2, 4);
    Jy.leftCols<2>().setIdentity();
  }

 private:
  double dt_;
};

OcpProblem doubleIntegratorProblem(DoubleIntegrator& model, int N, double dt, double wu, double wdu, double bound) {
  OcpProblem p;
  p.model = &model;
  p.N = N;
  p.x0 = (VectorXd(4) << 0.1, -0.2, 0.3, 0.0).finished();
  p.y_ref.assign(N + 1, VectorXd::Zero(2));
  p.wy.assign(N + 1, VectorXd::Constant(2, 10.0));
  for (int k = 1; k <= N; ++k) p.y_ref[k] = Vector2d(0.5 * std::sin(0.7 * k * dt), 0.2 * k * dt);
  p.wy[N] *= 3.0;  // terminal weight
  p.wu = VectorXd::Constant(2, wu);
  p.wdu = VectorXd::Constant(2, wdu);
  p.u_ref.assign(N, VectorXd::Zero(2));
  p.u_prev = Vector2d(0.05, -0.05);
  p.u_min = VectorXd::Constant(2, -bound);
  p.u_max = VectorXd::Constant(2, bound);
  return p;
}

/// The unconstrained optimum by batch least squares: p_k = p0 + k dt v0 + Σ_j G_kj u_j.
std::vector<VectorXd> batchLeastSquares(const OcpProblem& p, double dt) {
  const int N = p.N, nu = 2;
  MatrixXd H = MatrixXd::Zero(N * nu, N * nu);
  VectorXd g = VectorXd::Zero(N * nu);
  for (int k = 1; k <= N; ++k) {
    MatrixXd Gk = MatrixXd::Zero(2, N * nu);
    for (int j = 0; j < k; ++j) Gk.block<2, 2>(0, j * nu) = ((k - j - 1) * dt * dt + 0.5 * dt * dt) * Eigen::Matrix2d::Identity();
    const Vector2d free = p.x0.head<2>() + k * dt * p.x0.tail<2>();
    const MatrixXd W = p.wy[k].asDiagonal();
    H += Gk.transpose() * W * Gk;
    g += Gk.transpose() * W * (free - p.y_ref[k]);
  }
  for (int k = 0; k < N; ++k) {
    H.block<2, 2>(k * nu, k * nu) += p.wu.asDiagonal();
    // Increments: ½ (u_k − u_{k−1})ᵀ W_Δu (u_k − u_{k−1}).
    H.block<2, 2>(k * nu, k * nu) += p.wdu.asDiagonal();
    if (k > 0) {
      H.block<2, 2>((k - 1) * nu, (k - 1) * nu) += p.wdu.asDiagonal();
      H.block<2, 2>(k * nu, (k - 1) * nu) -= p.wdu.asDiagonal();
      H.block<2, 2>((k - 1) * nu, k * nu) -= p.wdu.asDiagonal();
    } else {
      g -= (VectorXd::Zero(N * nu) + MatrixXd::Identity(N * nu, 2) * p.wdu.asDiagonal() * p.u_prev);
    }
  }
  const VectorXd u = H.ldlt().solve(-g);
  std::vector<VectorXd> out;
  for (int k = 0; k < N; ++k) out.push_back(u.segment<2>(k * nu));
  return out;
}

OcpIterate zeroGuess(const OcpProblem& p) {
  OcpIterate g;
  g.s.assign(p.N + 1, p.x0);
  g.u.assign(p.N, VectorXd::Zero(p.model->nu()));
  return g;
}

/// The paper scenario with a solver budget generous enough that results do not depend on
/// how busy the machine is.
Scenario paperForTests() {
  Scenario s = loadScenario(sourcePath("resources/scenarios/paper_square.json"));
  s.controller.nmpc.solver.method = "ipopt";  // these tests are about the interior-point solver
  s.controller.nmpc.solver.max_time_ms = 2000;
  return s;
}

/// A small OCP of the paper's system for derivative checks: N intervals, every output
/// weighted, a reference drifting away from the start by `drift` per node.
OcpProblem satelliteProblem(const Scenario& s, SatelliteShootingModel& model, int N, double weight, const Vector2d& drift,
                            double u_ref, double u_prev) {
  const int nx = model.nx(), nu = model.nu();
  OcpProblem p;
  p.model = &model;
  p.N = N;
  p.x0 = VectorXd::Zero(nx);
  p.x0 << s.initial.q, s.initial.v;
  p.y_ref.assign(N + 1, VectorXd::Zero(model.ny()));
  p.wy.assign(N + 1, VectorXd::Constant(model.ny(), weight));
  for (int k = 1; k <= N; ++k) p.y_ref[k].head<2>() = endEffector(s.system, s.initial.q) + k * drift;
  p.wu = VectorXd::Constant(nu, 0.01);
  p.wdu = VectorXd::Constant(nu, 0.02);
  p.u_ref.assign(N, VectorXd::Constant(nu, u_ref));
  p.u_prev = VectorXd::Constant(nu, u_prev);
  p.u_min = -s.system.torque_limit;
  p.u_max = s.system.torque_limit;
  return p;
}

}  // namespace

TEST(Ocp, LinearSystemMatchesBatchLeastSquares) {
  const double dt = 0.1;
  DoubleIntegrator model(dt);
  for (double wdu : {0.0, 0.5}) {
    OcpProblem p = doubleIntegratorProblem(model, 15, dt, 0.01, wdu, 1e3);
    auto solver = makeIpoptSolver();
    const OcpResult r = solver->solve(p, zeroGuess(p), OcpBudget{100, 1e4, 1e-10});
    ASSERT_EQ(r.status, OcpStatus::Solved) << r.message;
    const auto expected = batchLeastSquares(p, dt);
    for (int k = 0; k < p.N; ++k) EXPECT_LT((r.solution.u[k] - expected[k]).norm(), 1e-6) << "k=" << k << " wdu=" << wdu;
    // The states are the model's own propagation of those torques.
    VectorXd x = p.x0, next;
    for (int k = 0; k < p.N; ++k) {
      model.step(x, r.solution.u[k], next, nullptr, nullptr);
      x = next;
      EXPECT_LT((r.solution.s[k + 1] - x).norm(), 1e-7);
    }
    EXPECT_NEAR(r.cost, ocp::objective(p, ocp::pack(r.solution, 4, 2)), 1e-9);
  }
}

TEST(Ocp, TightTorqueBoundsAreActiveAndNeverViolated) {
  const double dt = 0.1, bound = 0.05;
  DoubleIntegrator model(dt);
  OcpProblem p = doubleIntegratorProblem(model, 15, dt, 0.0, 0.0, bound);
  const OcpResult r = makeIpoptSolver()->solve(p, zeroGuess(p), OcpBudget{200, 1e4, 1e-9});
  ASSERT_TRUE(r.status == OcpStatus::Solved || r.status == OcpStatus::Acceptable) << r.message;
  int active = 0;
  for (const auto& u : r.solution.u) {
    EXPECT_LE(u.cwiseAbs().maxCoeff(), bound);  // honour_original_bounds: never outside
    active += (u.cwiseAbs().array() > bound - 1e-6).count();
  }
  EXPECT_GT(active, 3);
  // The unconstrained optimum is outside the bounds, so the bound changed the answer.
  const auto free = batchLeastSquares(p, dt);
  EXPECT_GT(free[0].cwiseAbs().maxCoeff(), 2 * bound);
}

TEST(Ocp, ShootingConstraintJacobianAndGradientEqualFiniteDifferences) {
  const Scenario s = paperForTests();
  SatelliteShootingModel model(s.system, 0.05, 1, true);
  const int N = 6, nx = model.nx(), nu = model.nu();
  const OcpProblem p = satelliteProblem(s, model, N, 0.7, Vector2d(-0.01, 0.002), 0.1, 0.2);
  const int n = ocp::variables(N, nx, nu);
  const VectorXd z = randomVector(n, 500, 0.3) + VectorXd::Constant(n, 0.2);
  const VectorXd lambda = randomVector(N * nx, 501);
  const NlpEvaluation e = evaluateShootingNlp(p, z, lambda);
  const double h = 1e-6;
  MatrixXd jac_fd(N * nx, n);
  VectorXd grad_fd(n);
  for (int i = 0; i < n; ++i) {
    VectorXd zp = z, zm = z;
    zp[i] += h;
    zm[i] -= h;
    const auto ep = evaluateShootingNlp(p, zp, lambda), em = evaluateShootingNlp(p, zm, lambda);
    jac_fd.col(i) = (ep.g - em.g) / (2 * h);
    grad_fd[i] = (ep.f - em.f) / (2 * h);
  }
  EXPECT_LT((e.jac - jac_fd).cwiseAbs().maxCoeff(), 1e-6 * (1 + e.jac.cwiseAbs().maxCoeff()));
  EXPECT_LT((e.grad - grad_fd).cwiseAbs().maxCoeff(), 1e-6 * (1 + e.grad.cwiseAbs().maxCoeff()));
  EXPECT_NEAR(e.f, ocp::objective(p, z), 1e-12);
  // The Gauss-Newton Hessian is symmetric positive semi-definite.
  Eigen::SelfAdjointEigenSolver<MatrixXd> eig(e.hess);
  EXPECT_GT(eig.eigenvalues().minCoeff(), -1e-9);
}

TEST(Nmpc, WarmStartCutsIterationsOnThePaperScenario) {
  Scenario s = paperForTests();
  s.simulation.duration = 3.0;
  auto run = [&](bool warm) {
    auto c = std::make_unique<NmpcController>(s.system, s.controller.nmpc);
    c->setWarmStart(warm);
    Simulation sim(s, std::move(c));
    sim.run();
    return sim.metrics();
  };
  const Metrics warm = run(true), cold = run(false);
  EXPECT_EQ(warm.failures, 0);
  EXPECT_EQ(cold.failures, 0);
  EXPECT_LT(warm.iterations_mean * 2.0, cold.iterations_mean) << warm.iterations_mean << " vs " << cold.iterations_mean;
}

TEST(Nmpc, IterationLimitIsSurvivedWithTheShiftedPlan) {
  Scenario s = paperForTests();
  s.simulation.duration = 2.0;
  s.controller.nmpc.solver.max_iterations = 1;
  s.controller.nmpc.solver.tolerance = 1e-15;  // out of reach in one iteration, so every call hits the limit
  Simulation sim(s);
  sim.run();
  const Metrics m = sim.metrics();
  EXPECT_TRUE(m.completed);
  EXPECT_EQ(m.steps, 40);
  int limited = 0;
  for (const Sample& smp : sim.samples()) {
    if (smp.status == ControlStatus::IterationLimit) {
      ++limited;
      EXPECT_NE(smp.message.find("shifted previous plan"), std::string::npos);
    }
    EXPECT_TRUE(smp.u.allFinite());
  }
  EXPECT_GT(limited, 30);
  EXPECT_TRUE(sim.state().q.allFinite());
}

TEST(Nmpc, NonFiniteMeasurementIsSurvivedWithTheShiftedPlan) {
  const Scenario s = paperForTests();
  NmpcController c(s.system, s.controller.nmpc);
  auto ref = makeReference(s);
  State x = s.initial;
  std::vector<ReferencePoint> preview{ref->at(0)};
  ControlInput in{0.0, &x, &preview, 0.05, ref.get()};
  const ControlOutput good = c.compute(in);
  ASSERT_EQ(good.status, ControlStatus::Ok) << good.message;
  x.v[3] = std::nan("");
  in.t = 0.05;
  const ControlOutput bad = c.compute(in);
  EXPECT_NE(bad.status, ControlStatus::Ok);
  EXPECT_NE(bad.message.find("shifted previous plan"), std::string::npos) << bad.message;
  ASSERT_TRUE(bad.torque.allFinite());
  // It applies what the previous plan had for this instant.
  EXPECT_LT((bad.torque - c.lastSolution().u[0]).norm(), 1e-12);
}

TEST(Msac, AdaptiveGainsStayBoundedOver200Seconds) {
  Scenario s = paperScenario();
  s.controller.type = "msac";
  s.controller.msac.jacobian = "dynamic_inverse";
  s.reference.type = "circle";
  s.reference.radius = 0.08;
  s.reference.period = 200.0;
  s.reference.hold = 0.0;
  s.simulation.duration = 200.0;
  s.disturbances.torque_noise_std = Eigen::Vector2d(0.5, 0.5);
  Simulation sim(s);
  sim.run();
  ASSERT_TRUE(sim.metrics().completed);
  // σ-modification: |K_I| ≤ Γ_I max|y_e||e| / σ. The integral gains settle, they do not grow.
  auto maxGain = [&](double from, double to) {
    double g = 0;
    for (const Sample& smp : sim.samples())
      if (smp.t >= from && smp.t < to) g = std::max(g, smp.extras.at(0));
    return g;
  };
  const double early = maxGain(20, 100), late = maxGain(100, 200);
  EXPECT_LT(late, 1.5 * early) << early << " " << late;
  EXPECT_LT(late, 10 * s.controller.msac.gains.kp0);
  EXPECT_LT(sim.metrics().rms_error_m, 1e-3);
}

TEST(Msac, OnAFixedBaseTheVariantsAgreePairwise) {
  SystemParams sys = paperSystem();
  sys.satellite.mass = 1e12;
  sys.satellite.inertia = 1e12;
  for (unsigned k = 0; k < 5; ++k) {
    VectorXd q = VectorXd::Zero(5);
    q.tail<2>() = randomVector(2, 600 + k, 1.5);
    q[4] = std::copysign(std::max(0.8, std::abs(q[4])), q[4]);  // σ_min above the damping threshold
    const double d = 0.05;
    EXPECT_TRUE(msacMapping(sys, q, MsacJacobian::GeometricTranspose, d)
                    .isApprox(msacMapping(sys, q, MsacJacobian::DynamicTranspose, d), 1e-9));
    EXPECT_TRUE(msacMapping(sys, q, MsacJacobian::GeometricInverse, d)
                    .isApprox(msacMapping(sys, q, MsacJacobian::DynamicInverse, d), 1e-9));
    // Away from singularities the damped inverse is the inverse.
    const MatrixXd J = manipulatorJacobian(sys, q).topRows(2);
    EXPECT_TRUE((J * msacMapping(sys, q, MsacJacobian::GeometricInverse, d)).isApprox(Eigen::Matrix2d::Identity(), 1e-9));
  }
}

TEST(PaperFindings, NmpcTracksTheSquareBetterWithGentleTorques) {
  const Scenario s = paperForTests();
  std::map<std::string, Metrics> m;
  for (const auto& c : paperControllers()) {
    Simulation sim(withController(s, c));
    sim.run();
    m[c.label] = sim.metrics();
    EXPECT_EQ(m[c.label].failures, 0) << c.label;
  }
  const Metrics& nmpc = m["nmpc"];
  // The paper gives no figures; these bound what the converged solution of this OCP reaches.
  EXPECT_LT(nmpc.rms_error_m, 0.05e-3);
  EXPECT_LT(nmpc.max_error_m, 0.7e-3);
  EXPECT_LT(nmpc.max_abs_torque_Nm.maxCoeff(), 3.0);
  EXPECT_LT(nmpc.max_abs_torque_Nm.maxCoeff(), 50.0 / 10);  // far below the limit
  for (const auto& [label, mm] : m) {
    if (label == "nmpc") continue;
    EXPECT_LT(nmpc.rms_error_m, mm.rms_error_m) << label;
    EXPECT_GT(mm.max_torque_rate, 5 * nmpc.max_torque_rate) << label;  // torques jump at the corners
  }
  EXPECT_LT(m["msac:dynamic_inverse"].rms_error_m, m["msac:geometric_transpose"].rms_error_m);
  EXPECT_LT(nmpc.linear_momentum_drift, 1e-8);
  EXPECT_LT(nmpc.angular_momentum_drift, 1e-8);
}

TEST(PaperFindings, MsacTunedForAccuracyReachesTheTorqueLimit) {
  const Scenario s = loadScenario(sourcePath("resources/scenarios/paper_square_msac_high_gain.json"));
  Simulation sim(s);
  sim.run();
  const Metrics m = sim.metrics();
  EXPECT_NEAR(m.max_abs_torque_Nm.maxCoeff(), s.system.torque_limit.maxCoeff(), 1e-9);
  EXPECT_LT(m.rms_error_m, 0.1e-3);
}

TEST(Ocp, ExactHessianEqualsFiniteDifferencesOfTheLagrangianGradient) {
  const Scenario s = paperForTests();
  SatelliteShootingModel model(s.system, 0.05, 1, true);
  const int N = 4, nx = model.nx(), nu = model.nu();
  const OcpProblem p = satelliteProblem(s, model, N, 0.9, Vector2d(-0.05, 0.01), 0.0, 0.0);
  auto sc = [&](const VectorXd& x, const VectorXd& u, const VectorXd& l, MatrixXd& H) { model.stepCurvature(x, u, l, H); };
  auto oc = [&](const VectorXd& x, const VectorXd& w, MatrixXd& H) { model.outputCurvature(x, w, H); };
  const int n = ocp::variables(N, nx, nu);
  const VectorXd z = randomVector(n, 700, 0.3) + VectorXd::Constant(n, 0.2);
  const VectorXd lambda = randomVector(N * nx, 701);
  const NlpEvaluation e = evaluateShootingNlp(p, z, lambda, HessianKind::Exact, sc, oc);
  auto gradL = [&](const VectorXd& zz) {
    const NlpEvaluation ee = evaluateShootingNlp(p, zz, lambda);
    return VectorXd(ee.grad + ee.jac.transpose() * lambda);
  };
  const double h = 1e-6;
  MatrixXd Hfd(n, n);
  for (int i = 0; i < n; ++i) {
    VectorXd zp = z, zm = z;
    zp[i] += h;
    zm[i] -= h;
    Hfd.col(i) = (gradL(zp) - gradL(zm)) / (2 * h);
  }
  Hfd = 0.5 * (Hfd + Hfd.transpose());
  // The fixed initial state's rows do not matter to the solver; compare the rest.
  const MatrixXd A = e.hess.bottomRightCorner(n - nx, n - nx), B = Hfd.bottomRightCorner(n - nx, n - nx);
  EXPECT_LT((A - B).cwiseAbs().maxCoeff(), 1e-5 * (1 + B.cwiseAbs().maxCoeff()));
  // And it differs from Gauss-Newton, which leaves the constraints' curvature out.
  const NlpEvaluation gn = evaluateShootingNlp(p, z, lambda);
  EXPECT_GT((gn.hess - e.hess).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(Nmpc, ExactHessianNeedsTheFullPredictionModel) {
  Scenario s = paperForTests();
  s.controller.nmpc.solver.hessian = "exact";
  s.controller.nmpc.solver.prediction = "reduced";
  EXPECT_THROW(NmpcController(s.system, s.controller.nmpc), InputError);
}

TEST(Nmpc, ExactHessianTracksTheSquareLikeGaussNewton) {
  Scenario s = paperForTests();
  s.simulation.duration = 6.0;
  s.controller.nmpc.solver.prediction = "full";  // the exact Hessian is the full model's
  Simulation gn(s);
  gn.run();
  s.controller.nmpc.solver.hessian = "exact";
  Simulation ex(s);
  ex.run();
  EXPECT_EQ(ex.metrics().failures, 0);
  EXPECT_NEAR(ex.metrics().rms_error_m, gn.metrics().rms_error_m, 0.1 * gn.metrics().rms_error_m);
}

TEST(Msac, AJointSpaceReferenceIsRefusedBeforeTheRun) {
  Scenario s = paperScenario();
  s.controller.type = "msac";
  s.reference.type = "joint";
  s.reference.target_joints = Eigen::Vector2d(0.6, -0.4);
  try {
    Simulation sim(s);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("reference.type"), std::string::npos) << e.what();
  }
  s.controller.type = "nmpc";  // NMPC tracks it in joint space
  s.simulation.duration = 6.0;
  s.controller.nmpc.solver.max_time_ms = 2000;
  Simulation sim(s);
  sim.run();
  EXPECT_LT((sim.state().q.tail<2>() - s.reference.target_joints).norm(), 1e-3);
}

TEST(PaperFindings, ThePapersWeightsAloneMakeTheTorquesAlternate) {
  // W on the end-effector position alone weighs the nodes only: between them nothing is
  // penalised, and the least-squares optimum alternates the torque every interval. The
  // shipped scenario's light velocity weight damps it.
  auto alternation = [](const std::string& file, double& amplitude) {
    Scenario s = loadScenario(sourcePath("resources/scenarios/" + file));
    s.simulation.duration = 4.0;
    Simulation sim(s);
    sim.run();
    std::vector<double> u;
    for (const Sample& smp : sim.samples())
      if (smp.t >= 1.0) u.push_back(smp.u[0]);  // along the first side, after the start
    int flips = 0;
    amplitude = 0;
    for (size_t k = 2; k < u.size(); ++k) {
      if ((u[k] - u[k - 1]) * (u[k - 1] - u[k - 2]) < 0) ++flips;
      amplitude = std::max(amplitude, std::abs(u[k]));
    }
    return double(flips) / double(u.size() - 2);
  };
  double ringing = 0, damped = 0;
  EXPECT_GT(alternation("paper_square_paper_weights.json", ringing), 0.9);
  EXPECT_GT(ringing, 1.0);  // N m, on a side where the torque needed is near zero
  EXPECT_LT(alternation("paper_square.json", damped), 0.1);
  EXPECT_LT(damped, 0.1);
}

TEST(Controllers, DisplayNamesUseThePapersJacobianSymbols) {
  ControllerSpec c;
  c.type = "msac";
  const std::pair<const char*, const char*> names[] = {{"geometric_transpose", "MSAC J_Mᵀ"},
                                                       {"geometric_inverse", "MSAC J_M⁻¹"},
                                                       {"dynamic_transpose", "MSAC J_Dynᵀ"},
                                                       {"dynamic_inverse", "MSAC J_Dyn⁻¹"}};
  for (const auto& [jacobian, name] : names) {
    c.msac.jacobian = jacobian;
    EXPECT_EQ(controllerDisplayName(c), name);
  }
  c.type = "nmpc";
  c.nmpc.solver.method = "ipopt";
  EXPECT_EQ(controllerDisplayName(c), "NMPC");
  c.nmpc.solver.method = "rti";
  EXPECT_EQ(controllerDisplayName(c), "NMPC RTI");
  c.nmpc.solver.method = "sqp";
  EXPECT_EQ(controllerDisplayName(c), "NMPC SQP");
}
