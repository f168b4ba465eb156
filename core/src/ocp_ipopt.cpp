// The one file that knows Ipopt: the multiple-shooting OCP as an Ipopt::TNLP.
#include <spacearm/ocp.hpp>

#include "ipopt_status.hpp"

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <chrono>
#include <cmath>

namespace spacearm {

namespace {

using Ipopt::Index;
using Ipopt::Number;
using Clock = std::chrono::steady_clock;

class ShootingNlp : public Ipopt::TNLP {
 public:
  HessianKind hessian = HessianKind::GaussNewton;
  StepCurvature step_curvature;
  OutputCurvature output_curvature;

  const OcpProblem* p = nullptr;
  const OcpIterate* guess = nullptr;
  OcpBudget budget;
  Clock::time_point start;
  bool stopped_for_time = false;
  int iterations = 0;
  VectorXd z_final, lambda_final, zl_final, zu_final;
  double obj_final = 0;
  Ipopt::SolverReturn status = Ipopt::INTERNAL_ERROR;

  void prepare() {
    nx = p->model->nx();
    nu = p->model->nu();
    N = p->N;
    ny = p->model->ny();
    y.assign(N + 1, VectorXd());
    Jy.assign(N + 1, MatrixXd());
    next.assign(N, VectorXd());
    Fx.assign(N, MatrixXd());
    Fu.assign(N, MatrixXd());
    outputs_at = values_at = jacobians_at = -1;
    version = 0;
    stopped_for_time = false;
    iterations = 0;
    start = Clock::now();
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = ocp::variables(N, nx, nu);
    m = constraints();
    nnz_jac = N * (nx + nx * nx + nx * nu) + 2 * (m - N * nx);
    nnz_h = N * (nx * (nx + 1) / 2) + N * nu + (N - 1) * nu;
    if (hessian == HessianKind::Exact) nnz_h += N * ((nx + nu) * (nx + nu + 1) / 2);
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    for (Index i = 0; i < n; ++i) { xl[i] = -1e20; xu[i] = 1e20; }
    for (int i = 0; i < nx; ++i) xl[i] = xu[i] = p->x0[i];  // s_0 = x̂: fixed, made a parameter
    for (int k = 0; k < N; ++k)
      for (int i = 0; i < nu; ++i) {
        xl[ocp::controlOffset(k, nx, nu) + i] = p->u_min[i];
        xu[ocp::controlOffset(k, nx, nu) + i] = p->u_max[i];
      }
    for (Index j = 0; j < N * nx; ++j) gl[j] = gu[j] = 0.0;
    if (p->hasIncrementBounds()) {
      // The first torque step is a bound on u_0 around u_prev; the later ones are rows.
      for (int i = 0; i < nu; ++i) {
        const double b = p->incrementBound(0)[i];
        xl[ocp::controlOffset(0, nx, nu) + i] = std::max(p->u_min[i], p->u_prev[i] - b);
        xu[ocp::controlOffset(0, nx, nu) + i] = std::min(p->u_max[i], p->u_prev[i] + b);
      }
      for (int k = 1; k < N; ++k)
        for (int i = 0; i < nu; ++i) {
          const Index j = N * nx + (k - 1) * nu + i;
          gl[j] = -p->incrementBound(k)[i];
          gu[j] = p->incrementBound(k)[i];
        }
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* zl, Number* zu, Index m,
                          bool init_lambda, Number* lambda) override {
    if (init_x) {
      Eigen::Map<VectorXd> z(x, n);
      z = ocp::pack(*guess, nx, nu);
      z.head(nx) = p->x0;
    }
    if (init_z) {
      if (!guess->has_multipliers) return false;
      Eigen::Map<VectorXd>(zl, n) = guess->z_lower;
      Eigen::Map<VectorXd>(zu, n) = guess->z_upper;
    }
    if (init_lambda) {
      if (!guess->has_multipliers) return false;
      Eigen::Map<VectorXd>(lambda, m) = guess->lambda;
    }
    return true;
  }

  bool eval_f(Index n, const Number* x, bool new_x, Number& f) override {
    touch(new_x);
    if (!outputs(x)) return false;
    f = 0;
    for (int k = 1; k <= N; ++k) {
      const VectorXd e = y[k] - p->y_ref[k];
      f += 0.5 * e.dot(p->wy[k].cwiseProduct(e));
    }
    for (int k = 0; k < N; ++k) {
      const auto u = control(x, k);
      const VectorXd eu = u - p->u_ref[k], du = u - previousControl(x, k);
      f += 0.5 * eu.dot(p->wu.cwiseProduct(eu)) + 0.5 * du.dot(p->incrementWeight(k).cwiseProduct(du));
    }
    return std::isfinite(f);
  }

  bool eval_grad_f(Index n, const Number* x, bool new_x, Number* grad) override {
    touch(new_x);
    if (!outputs(x)) return false;
    Eigen::Map<VectorXd> g(grad, n);
    g.setZero();
    for (int k = 1; k <= N; ++k)
      g.segment(ocp::stateOffset(k, nx, nu), nx) = Jy[k].transpose() * p->wy[k].cwiseProduct(y[k] - p->y_ref[k]);
    for (int k = 0; k < N; ++k) {
      const auto u = control(x, k);
      const VectorXd du = p->incrementWeight(k).cwiseProduct(u - previousControl(x, k));
      g.segment(ocp::controlOffset(k, nx, nu), nu) += p->wu.cwiseProduct(u - p->u_ref[k]) + du;
      if (k > 0) g.segment(ocp::controlOffset(k - 1, nx, nu), nu) -= du;
    }
    return g.allFinite();
  }

  bool eval_g(Index n, const Number* x, bool new_x, Index m, Number* g) override {
    touch(new_x);
    if (!values(x)) return false;
    for (int k = 0; k < N; ++k)
      Eigen::Map<VectorXd>(g + k * nx, nx) = state(x, k + 1) - next[k];
    if (p->hasIncrementBounds())
      for (int k = 1; k < N; ++k)
        Eigen::Map<VectorXd>(g + N * nx + (k - 1) * nu, nu) = control(x, k) - control(x, k - 1);
    return true;
  }

  bool eval_jac_g(Index n, const Number* x, bool new_x, Index m, Index nele, Index* iRow, Index* jCol,
                  Number* values_out) override {
    Index e = 0;
    if (!values_out) {
      for (int k = 0; k < N; ++k) {
        const int row = k * nx, cs = ocp::stateOffset(k, nx, nu), cu = ocp::controlOffset(k, nx, nu),
                  cn = ocp::stateOffset(k + 1, nx, nu);
        for (int i = 0; i < nx; ++i) {
          for (int j = 0; j < nx; ++j) { iRow[e] = row + i; jCol[e++] = cs + j; }
          for (int j = 0; j < nu; ++j) { iRow[e] = row + i; jCol[e++] = cu + j; }
          iRow[e] = row + i;
          jCol[e++] = cn + i;
        }
      }
      if (p->hasIncrementBounds())
        for (int k = 1; k < N; ++k)
          for (int i = 0; i < nu; ++i) {
            const Index row = N * nx + (k - 1) * nu + i;
            iRow[e] = row;
            jCol[e++] = ocp::controlOffset(k, nx, nu) + i;
            iRow[e] = row;
            jCol[e++] = ocp::controlOffset(k - 1, nx, nu) + i;
          }
      return true;
    }
    touch(new_x);
    if (!jacobians(x)) return false;
    for (int k = 0; k < N; ++k)
      for (int i = 0; i < nx; ++i) {
        for (int j = 0; j < nx; ++j) values_out[e++] = -Fx[k](i, j);
        for (int j = 0; j < nu; ++j) values_out[e++] = -Fu[k](i, j);
        values_out[e++] = 1.0;
      }
    if (p->hasIncrementBounds())
      for (int k = 1; k < N; ++k)
        for (int i = 0; i < nu; ++i) {
          values_out[e++] = 1.0;
          values_out[e++] = -1.0;
        }
    return true;
  }

  bool eval_h(Index n, const Number* x, bool new_x, Number obj_factor, Index m, const Number* lambda,
              bool new_lambda, Index nele, Index* iRow, Index* jCol, Number* values_out) override {
    Index e = 0;
    if (!values_out) {
      for (int k = 1; k <= N; ++k) {
        const int o = ocp::stateOffset(k, nx, nu);
        for (int i = 0; i < nx; ++i)
          for (int j = 0; j <= i; ++j) { iRow[e] = o + i; jCol[e++] = o + j; }
      }
      for (int k = 0; k < N; ++k)
        for (int i = 0; i < nu; ++i) {
          iRow[e] = jCol[e] = ocp::controlOffset(k, nx, nu) + i;
          ++e;
        }
      for (int k = 1; k < N; ++k)
        for (int i = 0; i < nu; ++i) {
          iRow[e] = ocp::controlOffset(k, nx, nu) + i;
          jCol[e++] = ocp::controlOffset(k - 1, nx, nu) + i;
        }
      if (hessian == HessianKind::Exact)
        for (int k = 0; k < N; ++k) {
          const int o = ocp::stateOffset(k, nx, nu);
          for (int i = 0; i < nx + nu; ++i)
            for (int j = 0; j <= i; ++j) { iRow[e] = o + i; jCol[e++] = o + j; }
        }
      return true;
    }
    touch(new_x);
    if (!outputs(x)) return false;
    MatrixXd H;
    for (int k = 1; k <= N; ++k) {
      H = Jy[k].transpose() * p->wy[k].asDiagonal() * Jy[k];  // Gauss-Newton: Σ Jᵀ W J
      if (hessian == HessianKind::Exact && output_curvature) {
        MatrixXd Hc;
        output_curvature(state(x, k), p->wy[k].cwiseProduct(y[k] - p->y_ref[k]), Hc);
        H += Hc;
      }
      H *= obj_factor;
      for (int i = 0; i < nx; ++i)
        for (int j = 0; j <= i; ++j) values_out[e++] = H(i, j);
    }
    for (int k = 0; k < N; ++k)
      for (int i = 0; i < nu; ++i) {
        // u_k appears in the increments to u_{k−1} and (except the last) to u_{k+1}.
        const double inc = p->incrementWeight(k)[i] + (k + 1 < N ? p->incrementWeight(k + 1)[i] : 0.0);
        values_out[e++] = obj_factor * (p->wu[i] + inc);
      }
    for (int k = 1; k < N; ++k)
      for (int i = 0; i < nu; ++i) values_out[e++] = -obj_factor * p->incrementWeight(k)[i];
    if (hessian == HessianKind::Exact) {
      MatrixXd Hs;
      for (int k = 0; k < N; ++k) {
        // Constraint s_{k+1} − F(s_k, u_k): its curvature is −∇²(λ_kᵀ F).
        if (step_curvature) step_curvature(state(x, k), control(x, k), Eigen::Map<const VectorXd>(lambda + k * nx, nx), Hs);
        else Hs.setZero(nx + nu, nx + nu);
        for (int i = 0; i < nx + nu; ++i)
          for (int j = 0; j <= i; ++j) values_out[e++] = -Hs(i, j);
      }
    }
    return true;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number, Number, Number, Number, Number, Number,
                             Number, Number, Index, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    iterations = iter;
    // Only a wall-clock budget stops for time; under an iterations budget the result must
    // not depend on the machine (the time is still measured, in solve_ms).
    if (!budget.enforce_time) return true;
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    if (ms > budget.max_time_ms) {
      stopped_for_time = true;
      return false;
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn st, Index n, const Number* x, const Number* zl, const Number* zu, Index m,
                         const Number* g, const Number* lambda, Number obj, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    status = st;
    z_final = Eigen::Map<const VectorXd>(x, n);
    zl_final = Eigen::Map<const VectorXd>(zl, n);
    zu_final = Eigen::Map<const VectorXd>(zu, n);
    lambda_final = Eigen::Map<const VectorXd>(lambda, m);
    obj_final = obj;
  }

 private:
  int nx = 0, nu = 0, N = 0, ny = 0;
  long version = 0, outputs_at = -1, values_at = -1, jacobians_at = -1;
  std::vector<VectorXd> y, next;
  std::vector<MatrixXd> Jy, Fx, Fu;

  /// Continuity (N·nx), then the torque steps' bounds u_k − u_{k−1} (k ≥ 1) if any.
  Index constraints() const { return N * nx + (p->hasIncrementBounds() ? (N - 1) * nu : 0); }
  void touch(bool new_x) {
    if (new_x) ++version;
  }
  Eigen::Map<const VectorXd> state(const Number* x, int k) const {
    return Eigen::Map<const VectorXd>(x + ocp::stateOffset(k, nx, nu), nx);
  }
  Eigen::Map<const VectorXd> control(const Number* x, int k) const {
    return Eigen::Map<const VectorXd>(x + ocp::controlOffset(k, nx, nu), nu);
  }
  VectorXd previousControl(const Number* x, int k) const { return k == 0 ? p->u_prev : VectorXd(control(x, k - 1)); }

  bool outputs(const Number* x) {
    if (outputs_at == version) return true;
    for (int k = 1; k <= N; ++k) {
      p->model->output(state(x, k), y[k], Jy[k]);
      if (!y[k].allFinite() || !Jy[k].allFinite()) return false;
    }
    outputs_at = version;
    return true;
  }
  bool values(const Number* x) {
    if (values_at == version || jacobians_at == version) return true;
    for (int k = 0; k < N; ++k) {
      p->model->step(state(x, k), control(x, k), next[k], nullptr, nullptr);
      if (!next[k].allFinite()) return false;
    }
    values_at = version;
    return true;
  }
  bool jacobians(const Number* x) {
    if (jacobians_at == version) return true;
    for (int k = 0; k < N; ++k) {
      p->model->step(state(x, k), control(x, k), next[k], &Fx[k], &Fu[k]);
      if (!next[k].allFinite() || !Fx[k].allFinite() || !Fu[k].allFinite()) return false;
    }
    jacobians_at = values_at = version;
    return true;
  }
};

class IpoptOcpSolver : public OcpSolver {
 public:
  IpoptOcpSolver(HessianKind hessian, StepCurvature sc, OutputCurvature oc) {
    std::lock_guard<std::mutex> lock(ipoptMutex());
    app_ = IpoptApplicationFactory();
    nlp_ = new ShootingNlp;
    nlp_->hessian = hessian;
    nlp_->step_curvature = std::move(sc);
    nlp_->output_curvature = std::move(oc);
    auto opt = app_->Options();
    opt->SetIntegerValue("print_level", 0);
    opt->SetStringValue("sb", "yes");
    opt->SetStringValue("linear_solver", "mumps");
    opt->SetStringValue("hessian_approximation", "exact");
    opt->SetStringValue("mu_strategy", "monotone");
    opt->SetStringValue("honor_original_bounds", "yes");
    // Torque and rate limits are hard: Ipopt would otherwise relax them by 1e-8.
    opt->SetNumericValue("bound_relax_factor", 0.0);
    opt->SetStringValue("nlp_scaling_method", "none");
    // The KKT systems are small and well scaled: MUMPS's MC64 permutation and scaling cost
    // a third of a warm-started call and buy nothing here.
    opt->SetIntegerValue("mumps_permuting_scaling", 0);
    opt->SetIntegerValue("mumps_scaling", 0);
    app_->Initialize();
  }

  ~IpoptOcpSolver() override {
    std::lock_guard<std::mutex> lock(ipoptMutex());
    app_ = nullptr;
    nlp_ = nullptr;
  }

  OcpResult solve(const OcpProblem& problem, const OcpIterate& guess, const OcpBudget& budget) override {
    // Waiting for another thread's solve is not this solve's time.
    std::lock_guard<std::mutex> lock(ipoptMutex());
    const auto t0 = Clock::now();
    auto opt = app_->Options();
    opt->SetIntegerValue("max_iter", budget.max_iterations);
    opt->SetNumericValue("tol", budget.tolerance);
    opt->SetNumericValue("acceptable_tol", 100 * budget.tolerance);
    // A wall-clock budget is enforced in intermediate_callback (Ipopt 3.11 times CPU from Initialize).
    const int constraint_count =
        problem.N * problem.model->nx() + (problem.hasIncrementBounds() ? (problem.N - 1) * problem.model->nu() : 0);
    const bool warm = guess.has_multipliers && guess.lambda.size() == constraint_count;
    opt->SetStringValue("warm_start_init_point", warm ? "yes" : "no");
    opt->SetNumericValue("mu_init", warm ? 1e-6 : 1e-1);
    if (warm) {
      opt->SetNumericValue("warm_start_bound_push", 1e-9);
      opt->SetNumericValue("warm_start_mult_bound_push", 1e-9);
      opt->SetNumericValue("warm_start_bound_frac", 1e-9);
      opt->SetNumericValue("warm_start_slack_bound_frac", 1e-9);
      opt->SetNumericValue("warm_start_slack_bound_push", 1e-9);
    }
    nlp_->p = &problem;
    nlp_->guess = &guess;
    nlp_->budget = budget;
    nlp_->prepare();
    const int nx = problem.model->nx(), nu = problem.model->nu();
    const bool same = shape_ == std::make_tuple(problem.N, nx, nu, problem.hasIncrementBounds());
    Ipopt::ApplicationReturnStatus st;
    try {
      st = same ? app_->ReOptimizeTNLP(nlp_) : app_->OptimizeTNLP(nlp_);
    } catch (const std::exception& e) {
      st = Ipopt::Unrecoverable_Exception;
    }
    shape_ = std::make_tuple(problem.N, nx, nu, problem.hasIncrementBounds());

    OcpResult r;
    r.iterations = nlp_->iterations;
    r.message = ipoptStatusName(st);
    switch (st) {
      case Ipopt::Solve_Succeeded: r.status = OcpStatus::Solved; break;
      case Ipopt::Solved_To_Acceptable_Level: r.status = OcpStatus::Acceptable; break;
      case Ipopt::Maximum_Iterations_Exceeded: r.status = OcpStatus::IterationLimit; break;
      case Ipopt::Maximum_CpuTime_Exceeded: r.status = OcpStatus::TimeLimit; break;
      case Ipopt::User_Requested_Stop: r.status = nlp_->stopped_for_time ? OcpStatus::TimeLimit : OcpStatus::Failed; break;
      case Ipopt::Invalid_Number_Detected: r.status = OcpStatus::NonFinite; break;
      default: r.status = OcpStatus::Failed; break;
    }
    if (nlp_->z_final.size() == ocp::variables(problem.N, nx, nu)) {
      ocp::unpack(nlp_->z_final, problem.N, nx, nu, r.solution);
      r.solution.lambda = nlp_->lambda_final;
      r.solution.z_lower = nlp_->zl_final;
      r.solution.z_upper = nlp_->zu_final;
      r.solution.has_multipliers = true;
      r.cost = nlp_->obj_final;
      if (!nlp_->z_final.allFinite()) r.status = OcpStatus::NonFinite;
    } else if (r.status == OcpStatus::Solved || r.status == OcpStatus::Acceptable) {
      r.status = OcpStatus::Failed;
    }
    nlp_->z_final.resize(0);
    r.solve_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    return r;
  }

 private:

  Ipopt::SmartPtr<Ipopt::IpoptApplication> app_;
  Ipopt::SmartPtr<ShootingNlp> nlp_;
  std::tuple<int, int, int, bool> shape_{-1, -1, -1, false};
};

}  // namespace

std::mutex& ipoptMutex() {
  static std::mutex m;
  return m;
}

std::string ipoptStatusName(Ipopt::ApplicationReturnStatus st) {
  switch (st) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
  }
  return "Unknown";
}

NlpEvaluation evaluateShootingNlp(const OcpProblem& problem, const VectorXd& z, const VectorXd& lambda,
                                  HessianKind hessian, StepCurvature sc, OutputCurvature oc) {
  Ipopt::SmartPtr<ShootingNlp> nlp = new ShootingNlp;
  nlp->hessian = hessian;
  nlp->step_curvature = std::move(sc);
  nlp->output_curvature = std::move(oc);
  nlp->p = &problem;
  nlp->prepare();
  Index n, m, nnz_jac, nnz_h;
  Ipopt::TNLP::IndexStyleEnum style;
  nlp->get_nlp_info(n, m, nnz_jac, nnz_h, style);
  NlpEvaluation e;
  e.grad.resize(n);
  e.g.resize(m);
  nlp->eval_f(n, z.data(), true, e.f);
  nlp->eval_grad_f(n, z.data(), false, e.grad.data());
  nlp->eval_g(n, z.data(), false, m, e.g.data());
  std::vector<Index> r(nnz_jac), c(nnz_jac);
  std::vector<Number> v(nnz_jac);
  nlp->eval_jac_g(n, z.data(), false, m, nnz_jac, r.data(), c.data(), nullptr);
  nlp->eval_jac_g(n, z.data(), false, m, nnz_jac, nullptr, nullptr, v.data());
  e.jac = MatrixXd::Zero(m, n);
  for (Index k = 0; k < nnz_jac; ++k) e.jac(r[k], c[k]) += v[k];
  std::vector<Index> hr(nnz_h), hc(nnz_h);
  std::vector<Number> hv(nnz_h);
  nlp->eval_h(n, z.data(), false, 1.0, m, lambda.data(), true, nnz_h, hr.data(), hc.data(), nullptr);
  nlp->eval_h(n, z.data(), false, 1.0, m, lambda.data(), true, nnz_h, nullptr, nullptr, hv.data());
  e.hess = MatrixXd::Zero(n, n);
  for (Index k = 0; k < nnz_h; ++k) {
    e.hess(hr[k], hc[k]) += hv[k];
    if (hr[k] != hc[k]) e.hess(hc[k], hr[k]) += hv[k];
  }
  return e;
}

std::unique_ptr<OcpSolver> makeIpoptSolver(HessianKind hessian, StepCurvature sc, OutputCurvature oc) {
  return std::make_unique<IpoptOcpSolver>(hessian, std::move(sc), std::move(oc));
}

}  // namespace spacearm
