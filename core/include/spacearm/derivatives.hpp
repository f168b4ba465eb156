#pragma once
/// Exact first derivatives of the dynamics by forward-mode automatic differentiation
/// (ad::Dual over the templated dynamics), evaluated in chunks of kChunk directions.
#include <spacearm/dynamics.hpp>

#include <memory>

namespace spacearm {

/// Derivative directions evaluated per pass (the paper's planar 2-link system has
/// 2·5 + 2 = 12 inputs, so one pass covers its whole state and control).
constexpr int kAdChunk = 12;

/// Forward dynamics and its Jacobian. Reuse one per thread; nothing allocates per call.
class DynamicsDerivatives {
 public:
  explicit DynamicsDerivatives(const SystemParams& sys);
  ~DynamicsDerivatives();
  /// \param[out] qdd nv; \param[out] J nv x (2 nv + n): ∂q̈/∂[q, v, u].
  void compute(const VectorXd& q, const VectorXd& v, const VectorXd& u, VectorXd& qdd, MatrixXd& J);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One explicit RK4 step of length h (substeps times) of the state x = [q; v] under a
/// constant torque u (paper eq. 15): x⁺ = F(x, u), with ∂F/∂x and ∂F/∂u by AD.
class Rk4Derivatives {
 public:
  Rk4Derivatives(const SystemParams& sys, double h, int substeps);
  ~Rk4Derivatives();
  /// \param[in] x size 2nv, u size n; \param[out] next size 2nv; Fx 2nv x 2nv; Fu 2nv x n.
  void compute(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd* Fx, MatrixXd* Fu);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// End-effector position (2) and its Jacobian w.r.t. q (2 x nv).
void endEffectorJacobian(const SystemParams& sys, const VectorXd& q, Vector2d& ee, MatrixXd& J);

}  // namespace spacearm
