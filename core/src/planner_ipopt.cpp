// The planner's programs as an Ipopt::TNLP (the one planner file that knows Ipopt).
// Exact sparse first derivatives; the Hessian of the Lagrangian the program's own where it
// has one (the spatial planner's), else Ipopt's limited-memory quasi-Newton update.
#include "ipopt_status.hpp"
#include "planner_transcription.hpp"

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace spacearm::planning {

namespace {

using Ipopt::Index;
using Ipopt::Number;
using Clock = std::chrono::steady_clock;

class PlannerNlp : public Ipopt::TNLP {
 public:
  PlannerNlp(Nlp& p, const VectorXd& z0, const SolveSettings& s) : p_(p), z0_(z0), settings_(s) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = p_.variables();
    m = p_.constraints();
    nnz_jac = p_.jacobianNonzeros();
    nnz_h = p_.hessianNonzeros();
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index, Number* xl, Number* xu, Index, Number* gl, Number* gu) override {
    p_.bounds(xl, xu, gl, gu);
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number*, Number*, Index, bool init_lambda,
                          Number*) override {
    if (init_z || init_lambda) return false;
    if (init_x) Eigen::Map<VectorXd>(x, n) = z0_;
    return true;
  }

  bool eval_f(Index, const Number* x, bool, Number& f) override {
    f = p_.objective(x);
    return std::isfinite(f);
  }
  bool eval_grad_f(Index, const Number* x, bool, Number* g) override {
    p_.objectiveGradient(x, g);
    return true;
  }
  bool eval_g(Index, const Number* x, bool, Index, Number* g) override { return p_.constraintValues(x, g); }
  bool eval_jac_g(Index, const Number* x, bool, Index, Index, Index* iRow, Index* jCol, Number* values) override {
    if (!values) {
      p_.jacobianStructure(iRow, jCol);
      return true;
    }
    return p_.jacobianValues(x, values);
  }
  bool eval_h(Index, const Number* x, bool, Number obj_factor, Index, const Number* lambda, bool, Index, Index* iRow,
              Index* jCol, Number* values) override {
    if (!values) {
      p_.hessianStructure(iRow, jCol);
      return true;
    }
    return p_.hessianValues(x, obj_factor, lambda, values);
  }

  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number obj, Number inf_pr, Number, Number, Number,
                             Number, Number, Number, Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    iterations = iter;
    if (settings_.progress && !settings_.progress(iter, obj, inf_pr)) return false;
    const double s = std::chrono::duration<double>(Clock::now() - start).count();
    if (s > settings_.max_time_s) {
      stopped_for_time = true;
      return false;
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number obj, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    z = Eigen::Map<const VectorXd>(x, n);
    objective = obj;
  }

  Clock::time_point start = Clock::now();
  int iterations = 0;
  bool stopped_for_time = false;
  VectorXd z;
  double objective = 0;

 private:
  Nlp& p_;
  const VectorXd& z0_;
  const SolveSettings& settings_;
};


}  // namespace

SolveOutcome solveIpopt(Nlp& problem, const VectorXd& z0, const SolveSettings& settings) {
  // Declared before the application, so it is released after the application is gone.
  std::lock_guard<std::mutex> lock(ipoptMutex());
  const auto t0 = Clock::now();
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  auto opt = app->Options();
  opt->SetIntegerValue("print_level", 0);
  opt->SetStringValue("sb", "yes");
  opt->SetStringValue("linear_solver", "mumps");
  opt->SetIntegerValue("mumps_permuting_scaling", 0);
  // Limited-memory quasi-Newton Hessian of the Lagrangian. Measured against the alternative
  // of the objective's exact Hessian alone (constraint curvature dropped), which failed to
  // converge on the paper's system; an exact Hessian by differences of the AD Jacobians would
  // cost about 2(nx + nu) Jacobian passes per iteration.
  opt->SetStringValue("hessian_approximation", "limited-memory");
  opt->SetIntegerValue("limited_memory_max_history", 20);
  opt->SetStringValue("mu_strategy", "adaptive");
  opt->SetIntegerValue("max_iter", settings.max_iterations);
  opt->SetNumericValue("tol", settings.tolerance);
  opt->SetNumericValue("constr_viol_tol", 1e-9);
  opt->SetNumericValue("acceptable_tol", 1e3 * settings.tolerance);
  opt->SetNumericValue("acceptable_constr_viol_tol", 1e-7);
  opt->SetIntegerValue("acceptable_iter", 10);
  opt->SetStringValue("honor_original_bounds", "yes");
  // The effort objective is small next to the constraints (torques of a few N m over
  // intervals of a fraction of a second); scaling it up by 100 made the solves of the
  // shipped scenarios converge in the fewest iterations (10 and 1 took more, or a worse
  // local minimum).
  opt->SetNumericValue("obj_scaling_factor", 100.0);

  SolveOutcome out;
  Ipopt::SmartPtr<PlannerNlp> nlp = new PlannerNlp(problem, z0, settings);
  // A problem with its own Hessian gets Newton steps.
  if (problem.hessianNonzeros() > 0) opt->SetStringValue("hessian_approximation", "exact");
  Ipopt::ApplicationReturnStatus st = app->Initialize();
  if (st == Ipopt::Solve_Succeeded) {
    nlp->start = Clock::now();
    try {
      st = app->OptimizeTNLP(nlp);
    } catch (const std::exception&) {
      st = Ipopt::Unrecoverable_Exception;
    }
  }
  out.status = ipoptStatusName(st);
  out.converged = st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level;
  out.stopped_for_time = nlp->stopped_for_time;
  out.iterations = nlp->iterations;
  out.objective = nlp->objective;
  out.z = nlp->z.size() == problem.variables() ? nlp->z : z0;
  out.solve_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return out;
}

}  // namespace spacearm::planning
