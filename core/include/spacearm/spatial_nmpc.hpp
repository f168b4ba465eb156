#pragma once
/// NMPC on a spatial system: the planar NMPC's least-squares OCP (ocp.hpp) on the full
/// spatial model, x = [q; v] with the quaternion in q, RK4 on each shooting interval and the
/// quaternion scaled back to unit length, first derivatives by forward automatic
/// differentiation; solved by Ipopt, SQP or the real-time iteration as for the planar system.
#include <spacearm/controller.hpp>
#include <spacearm/controller_settings.hpp>
#include <spacearm/ocp.hpp>
#include <spacearm/spatial.hpp>

#include <memory>
#include <vector>

namespace spacearm {

/// x = [q (7 + n); v (6 + n)], u = joint torques (n), y = [r_ee (3), v_ee (3), θ̇ (n), θ (n)]
/// (the end effector's position and velocity in the world frame, the joint rates and angles),
/// and with `orientations` two more: the end effector's and the satellite's orientation
/// errors from their targets, each ½ vee(E − Eᵀ) = sin θ · axis for E = R_targetᵀ R (the
/// rotation from the target, in the target's frame): the axis-angle error to second order,
/// and smooth everywhere.
class SpatialShootingModel : public ShootingModel {
 public:
  SpatialShootingModel(const SpatialSystem& sys, double interval, int substeps, bool orientations = false);
  /// The orientations the errors are taken from (world frame): the end effector's last link
  /// and the satellite.
  void setOrientationTargets(const Eigen::Matrix3d& end_effector, const Eigen::Matrix3d& satellite);
  ~SpatialShootingModel() override;
  int nx() const override;
  int nu() const override;
  int ny() const override;
  void step(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd* Fx, MatrixXd* Fu) override;
  void output(const VectorXd& x, VectorXd& y, MatrixXd& Jy) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Re-plans at every control instant on a grid of T/N, warm-started from the previous plan
/// shifted by the elapsed time. Weighs the end effector's position and velocity
/// (controller.weights.ee_position and .ee_velocity, x, y, z), the joint rates, the torques
/// and their increments, and holds the end effector at its target orientation (else at its
/// orientation at the first call) and the satellite's attitude at that of the first call
/// (weights.ee_orientation, .base_attitude) as soft goals; a joint-space reference is
/// tracked in the joint angles with the mean position weight.
class SpatialNmpcController : public SpatialController {
 public:
  /// Throws InputError for settings the spatial form does not have.
  SpatialNmpcController(const SpatialSystem& model, const NmpcSettings& settings);
  ~SpatialNmpcController() override;
  std::string name() const override { return "nmpc"; }
  ControlOutput compute(const SpatialControlInput& in) override;
  void reset() override;

 private:
  void buildProblem(double t, const SpatialControlInput& in);
  SpatialSystem sys_;
  NmpcSettings settings_;
  std::unique_ptr<SpatialShootingModel> model_;
  /// Copies of model_ for the solver's other threads (controller.solver.threads − 1).
  std::vector<std::unique_ptr<SpatialShootingModel>> more_models_;
  std::unique_ptr<OcpSolver> solver_;  ///< ipopt or sqp; for rti, its first (cold) call
  std::unique_ptr<RtiSolver> rti_;
  OcpProblem problem_;
  OcpIterate previous_, guess_;
  bool have_previous_ = false, have_targets_ = false;
  double previous_time_ = 0;
  VectorXd u_applied_;
};

}  // namespace spacearm
