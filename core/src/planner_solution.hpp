#pragma once
/// What the planar and the spatial planner do alike around a solve (internal to the planner
/// library): Ipopt on the transcription from its starting point, the refusal that names the
/// likeliest cause when the solve ends infeasible, and the plan read out of the solution.
/// The transcriptions share their layout ([s_0, u_0, …, s_K], continuity rows first, then
/// the terminal rows, then the path rows per node, keep-out rows first).
#include "planner_text.hpp"
#include "planner_transcription.hpp"

#include <spacearm/planner.hpp>
#include <spacearm/scenario.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace spacearm::planning {

/// The largest violation of the constraints and bounds at z, by group.
struct Violation {
  double dynamics = 0, terminal = 0, obstacles = 0, manipulability = 0;
  double worst() const { return std::max({dynamics, terminal, obstacles, manipulability}); }
};

/// `obstacle_rows`: the keep-out rows of each node (obstacles × links).
template <class Tr>
Violation violations(Tr& tr, int obstacle_rows, const VectorXd& z) {
  Violation v;
  const int m = tr.constraints(), nvar = tr.variables();
  VectorXd g(m), gl(m), gu(m), xl(nvar), xu(nvar);
  tr.bounds(xl.data(), xu.data(), gl.data(), gu.data());
  if (!tr.constraintValues(z.data(), g.data())) {
    v.dynamics = INFINITY;
    return v;
  }
  auto viol = [&](int r) { return std::max({0.0, gl[r] - g[r], g[r] - gu[r]}); };
  for (int r = 0; r < tr.continuityRows(); ++r) v.dynamics = std::max(v.dynamics, viol(r));
  for (int r = tr.terminalRow(); r < tr.pathRow(); ++r) v.terminal = std::max(v.terminal, viol(r));
  for (int i = 0; i < nvar; ++i) v.terminal = std::max({v.terminal, xl[i] - z[i], z[i] - xu[i]});
  const int P = std::max(1, tr.pathPerPoint());
  for (int r = tr.pathRow(); r < m; ++r) {
    if ((r - tr.pathRow()) % P < obstacle_rows) v.obstacles = std::max(v.obstacles, viol(r));
    else v.manipulability = std::max(v.manipulability, viol(r));
  }
  return v;
}

/// RK4 substeps per interval: `requested`, or enough for steps of at most 0.04 s (at least 2).
inline int defaultSubsteps(const PlannerSpec& P, int requested) {
  if (requested > 0) return requested;
  const double h = P.duration / P.intervals;
  return std::max(2, static_cast<int>(std::ceil(h / 0.04 - 1e-9)));
}

/// Solves tr from z0 with the scenario's planner settings and reads the plan out of the
/// solution: the nodes, the torques, the states at every substep. The margins are left to
/// the caller. Throws InputError naming the likeliest cause when the solve ends neither
/// converged nor feasible. `nq` is the size of a configuration in the state.
template <class Tr>
PlanResult solvePlan(Tr& tr, const VectorXd& z0, const Scenario& s, const PlannerOptions& options, int obstacle_rows,
                     const VectorXd& torque_limit, int nq, int substeps) {
  const PlannerSpec& P = s.reference.planner;
  const int K = tr.K(), n = tr.nu(), nv = tr.nx() - nq;
  SolveSettings settings;
  settings.max_iterations = P.max_iterations;
  settings.max_time_s = options.max_time_s;
  settings.tolerance = options.tolerance;
  settings.progress = options.progress;
  const SolveOutcome sol = solveIpopt(tr, z0, settings);

  const Violation viol = violations(tr, obstacle_rows, sol.z);
  constexpr double kFeasible = 1e-6;
  if (!sol.converged && !(viol.worst() <= kFeasible)) {
    // Name the likeliest cause from the final point.
    int saturated = 0;
    for (int k = 0; k < K; ++k)
      for (int i = 0; i < n; ++i)
        if (std::abs(sol.z[tr.controlOffset(k) + i]) > 0.98 * torque_limit[i]) ++saturated;
    const double frac = static_cast<double>(saturated) / (K * n);
    std::string cause;
    if (sol.stopped_for_time) cause = "the solve ran out of its " + fixed(options.max_time_s, 0) + " s budget";
    else if (viol.obstacles > kFeasible && viol.obstacles >= viol.manipulability)
      cause = "the keep-out zones leave no free path (a link enters one by " + fixed(viol.obstacles, 3) + " m)";
    else if (viol.manipulability > kFeasible)
      cause = "min_manipulability " + fixed(P.min_manipulability, 4) + " cannot be held along the way (short by " +
              fixed(viol.manipulability, 4) + ")";
    else if (frac > 0.25)
      cause = "the torque limit (" + fixed(torque_limit.maxCoeff(), 2) + " N m) is too low to reach the target in " +
              fixed(P.duration, 2) + " s (" + fixed(100 * frac, 0) + " % of the torques at the limit)";
    else
      cause = "the dynamics and the target cannot be met together (residual " + fixed(viol.worst(), 6) + ")";
    throw InputError(std::string(kPlannerKey) + ": no feasible plan: " + cause + "; Ipopt: " + sol.status + " after " +
                     std::to_string(sol.iterations) + " iterations");
  }

  PlanResult r;
  r.status = sol.status;
  r.converged = sol.converged;
  r.iterations = sol.iterations;
  r.solve_ms = sol.solve_ms;
  r.intervals = K;
  r.substeps = substeps;
  if (tr.hessianNonzeros() > 0) r.hessian = "finite-difference";
  const double h = tr.h();
  for (int k = 0; k <= K; ++k) {
    r.times.push_back(k * h);
    const VectorXd xk = sol.z.segment(tr.stateOffset(k), nq + nv);
    r.states.push_back(State{xk.head(nq), xk.tail(nv)});
    if (k < K) r.torques.push_back(sol.z.segment(tr.controlOffset(k), n));
  }
  r.cost = tr.objective(sol.z.data());
  r.effort = 2 * r.cost;
  std::vector<VectorXd> sub;
  for (int k = 0; k < K; ++k) {
    r.dense_times.push_back(r.times[k]);
    r.dense_states.push_back(r.states[k]);
    VectorXd xk(nq + nv);
    xk << r.states[k].q, r.states[k].v;
    tr.integrateInterval(xk, r.torques[k], sub);
    for (int j = 0; j + 1 < substeps; ++j) {
      r.dense_times.push_back(r.times[k] + (j + 1) * h / substeps);
      r.dense_states.push_back(State{sub[j].head(nq), sub[j].tail(nv)});
    }
  }
  r.dense_times.push_back(r.times[K]);
  r.dense_states.push_back(r.states[K]);
  return r;
}

}  // namespace spacearm::planning
