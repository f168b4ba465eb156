#pragma once
/// The optimal planner on a spatial system (internal to the planner library): the planar
/// planner's problem (planner_transcription.hpp) on the spatial model,
///
///   min  Σ_k ½ h u_kᵀ u_k
///   s.t. s_0 = x̂,  s_{k+1} − F(s_k, u_k) = 0          (M RK4 substeps, the quaternion scaled
///                                                        back to unit length after each)
///        r_ee(q_K) − r_target = 0  or  θ_K = θ_target,  θ̇_K = 0
///        −u_max ≤ u_k ≤ u_max
///        d(c_o, segment_i(q_k)) − (r_o + margin) ≥ 0      (every sphere o, every link i)
///        √det(J Jᵀ) − w_min ≥ 0                          (J: J*'s translational rows, 3 x n)
///
/// with x = [q (7 + n); v (6 + n)] as in spatial.hpp. The path constraints hold at the nodes
/// k = 1..K; the plan's margins are then measured on a grid between them. First derivatives
/// are exact: the interval map's from the spatial NMPC's shooting model, the constraints'
/// by forward AD through the templated kinematics.
#include "planner_transcription.hpp"

#include <spacearm/planner.hpp>
#include <spacearm/spatial.hpp>
#include <spacearm/spatial_reference.hpp>

#include <memory>
#include <string>
#include <vector>

namespace spacearm {
class SpatialShootingModel;
}

namespace spacearm::planning {

struct SpatialProblemSpec {
  double duration = 1.0;
  int intervals = 10;
  int substeps = 2;
  bool target_is_ee = true;
  Vector3d target_ee = Vector3d::Zero();
  VectorXd target_joints;                  ///< n
  std::vector<SphereObstacle> obstacles;   ///< radius already includes the margin
  double min_manipulability = 0;           ///< 0: no singularity constraint
};

/// √det(J Jᵀ) of the generalized Jacobian's translational rows J (3 x n) at q (size 7 + n);
/// √det(JᵀJ) for fewer than three joints.
double spatialManipulability(const SpatialSystem& sys, const VectorXd& q);

/// The path constraints at q: one per sphere and link (distance minus radius, sphere-major),
/// then the manipulability minus its bound.
int pathConstraintCount(const SpatialSystem& sys, const SpatialProblemSpec& spec);
void pathConstraints(const SpatialSystem& sys, const SpatialProblemSpec& spec, const VectorXd& q, VectorXd& out);

class SpatialTranscription : public ShootingLayout {
 public:
  SpatialTranscription(const SpatialSystem& sys, const SpatialProblemSpec& spec, const VectorXd& x0);
  ~SpatialTranscription() override;

  int nq() const { return nq_; }
  int nv() const { return nv_; }
  int constraints() const override { return rows_; }
  int jacobianNonzeros() const override { return nnz_; }
  int continuityRows() const { return K_ * nx_; }
  int terminalRow() const { return K_ * nx_; }
  int terminalRows() const { return spec_.target_is_ee ? 3 : 0; }
  int pathRow() const { return terminalRow() + terminalRows(); }
  int pathPerPoint() const { return P_; }

  void bounds(double* xl, double* xu, double* gl, double* gu) const override;
  bool constraintValues(const double* z, double* g) override;
  void jacobianStructure(int* rows, int* cols) const override;
  bool jacobianValues(const double* z, double* values) override;
  /// The exact Hessian of the Lagrangian, block by block: for each interval the block of
  /// [s_k, u_k] (the interval map's and node k's path constraints' curvature, the
  /// objective's h I on u_k), and the block of q_K (the terminal and last path
  /// constraints'). The curvature is the central difference of the AD Jacobians: with a
  /// limited-memory approximation instead the solves did not converge on a 6-DoF arm, whose
  /// wrist moves a body a hundred times lighter than the shoulder's.
  int hessianNonzeros() const override;
  void hessianStructure(int* rows, int* cols) const override;
  bool hessianValues(const double* z, double sigma, const double* lambda, double* values) override;

  /// The state after each of the M substeps of interval k from s with torque u (the last is
  /// F(s, u)).
  void integrateInterval(const VectorXd& s, const VectorXd& u, std::vector<VectorXd>& substates) const;

 private:
  SpatialSystem sys_;
  SpatialProblemSpec spec_;
  VectorXd x0_;
  int nq_, nv_, M_, P_;
  int rows_ = 0, nnz_ = 0;
  std::unique_ptr<SpatialShootingModel> interval_, substep_;
};

}  // namespace spacearm::planning

namespace spacearm {

/// planTrajectory, planMargins, plannedReference and planCsv for a spatial scenario.
PlanResult planSpatialTrajectory(const Scenario& s, const PlannerOptions& options);
PlanMargins spatialPlanMargins(const Scenario& s, const PlanResult& plan, int refine);
std::unique_ptr<SpatialReference> spatialPlannedReference(const PlanResult& plan, const Scenario& s);
std::string spatialPlanCsv(const Scenario& s, const PlanResult& plan);
/// comparePlanWithLine's row of a closed-loop run of spatial scenario s, its figures
/// against `end_point`; the closest approach of the plant's links to the keep-out spheres
/// at the control instants.
PlanComparisonRow spatialTrackedRow(const Scenario& s, const VectorXd& end_point);

}  // namespace spacearm
