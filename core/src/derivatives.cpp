#include <spacearm/derivatives.hpp>
#include <spacearm/dynamics_impl.hpp>

namespace spacearm {

using D = ad::Dual<kAdChunk>;
using VecD = detail::Vec<D>;

struct DynamicsDerivatives::Impl {
  SystemParams sys;
  detail::Workspace<D> ws;
  VecD q, v, u, qdd;
};

DynamicsDerivatives::DynamicsDerivatives(const SystemParams& sys)
    : impl_(new Impl{sys, detail::Workspace<D>(sys.joints()), VecD(sys.dofs()), VecD(sys.dofs()), VecD(sys.joints()),
                     VecD(sys.dofs())}) {}
DynamicsDerivatives::~DynamicsDerivatives() = default;

void DynamicsDerivatives::compute(const VectorXd& q, const VectorXd& v, const VectorXd& u, VectorXd& qdd, MatrixXd& J) {
  Impl& m = *impl_;
  const int nv = m.sys.dofs(), n = m.sys.joints(), nin = 2 * nv + n;
  qdd.resize(nv);
  J.resize(nv, nin);
  for (int base = 0; base < nin; base += kAdChunk) {
    auto seed = [&](VecD& dst, const VectorXd& src, int offset) {
      for (int i = 0; i < src.size(); ++i) {
        dst[i] = D(src[i]);
        const int dir = offset + i - base;
        if (dir >= 0 && dir < kAdChunk) dst[i].der[dir] = 1.0;
      }
    };
    seed(m.q, q, 0);
    seed(m.v, v, nv);
    seed(m.u, u, 2 * nv);
    detail::forwardDynamics(m.sys, m.ws, m.q, m.v, m.u, m.qdd);
    const int cols = std::min(kAdChunk, nin - base);
    for (int i = 0; i < nv; ++i) {
      qdd[i] = m.qdd[i].val;
      J.row(i).segment(base, cols) = m.qdd[i].der.head(cols).transpose();
    }
  }
}

struct Rk4Derivatives::Impl {
  SystemParams sys;
  double h;
  int substeps;
  detail::Workspace<D> wsd;
  detail::Workspace<double> ws;
  detail::Rk4Buffers<D> bd;
  detail::Rk4Buffers<double> b;
  VecD x, u;
};

Rk4Derivatives::Rk4Derivatives(const SystemParams& sys, double h, int substeps) : impl_(new Impl) {
  Impl& m = *impl_;
  m.sys = sys;
  m.h = h;
  m.substeps = std::max(1, substeps);
  m.wsd.resize(sys.joints());
  m.ws.resize(sys.joints());
  m.bd.resize(sys.dofs());
  m.b.resize(sys.dofs());
  m.x.resize(2 * sys.dofs());
  m.u.resize(sys.joints());
}
Rk4Derivatives::~Rk4Derivatives() = default;

void Rk4Derivatives::compute(const VectorXd& x, const VectorXd& u, VectorXd& next, MatrixXd* Fx, MatrixXd* Fu) {
  Impl& m = *impl_;
  const int nv = m.sys.dofs(), n = m.sys.joints(), nx = 2 * nv, nin = nx + n;
  if (!Fx && !Fu) {
    next = x;
    detail::rk4Interval(m.sys, m.ws, m.b, next, u, m.h, m.substeps);
    return;
  }
  next.resize(nx);
  if (Fx) Fx->resize(nx, nx);
  if (Fu) Fu->resize(nx, n);
  for (int base = 0; base < nin; base += kAdChunk) {
    for (int i = 0; i < nx; ++i) {
      m.x[i] = D(x[i]);
      const int dir = i - base;
      if (dir >= 0 && dir < kAdChunk) m.x[i].der[dir] = 1.0;
    }
    for (int i = 0; i < n; ++i) {
      m.u[i] = D(u[i]);
      const int dir = nx + i - base;
      if (dir >= 0 && dir < kAdChunk) m.u[i].der[dir] = 1.0;
    }
    detail::rk4Interval(m.sys, m.wsd, m.bd, m.x, m.u, m.h, m.substeps);
    for (int r = 0; r < nx; ++r) {
      next[r] = m.x[r].val;
      for (int d = 0; d < kAdChunk && base + d < nin; ++d) {
        const int col = base + d;
        if (col < nx) {
          if (Fx) (*Fx)(r, col) = m.x[r].der[d];
        } else if (Fu) {
          (*Fu)(r, col - nx) = m.x[r].der[d];
        }
      }
    }
  }
}

void endEffectorJacobian(const SystemParams& sys, const VectorXd& q, Vector2d& ee, MatrixXd& J) {
  const Kinematics k = kinematics(sys, q);
  ee = k.ee;
  J.setZero(2, sys.dofs());
  J.leftCols<2>().setIdentity();
  J.col(2) = Vector2d(-(k.ee - k.base).y(), (k.ee - k.base).x());
  for (int j = 0; j < sys.joints(); ++j) J.col(3 + j) = Vector2d(-(k.ee - k.joints[j]).y(), (k.ee - k.joints[j]).x());
}

}  // namespace spacearm
