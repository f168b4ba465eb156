#pragma once
/// Second-order forward-mode automatic differentiation: a truncated Taylor number carrying
/// value, gradient and Hessian in N directions. The templated dynamics instantiated with it
/// give exact second derivatives (the NMPC's exact Lagrangian Hessian).
#include <Eigen/Core>
#include <cmath>

namespace spacearm::ad {

template <int N>
struct Taylor2 {
  using Grad = Eigen::Matrix<double, N, 1>;
  using Hess = Eigen::Matrix<double, N, N>;
  double val = 0.0;
  Grad g = Grad::Zero();
  Hess H = Hess::Zero();

  Taylor2() = default;
  Taylor2(double v) : val(v) {}  // NOLINT: constants convert implicitly
  static Taylor2 variable(double v, int i) {
    Taylor2 t(v);
    t.g[i] = 1.0;
    return t;
  }
  /// f(a) from f, f', f'' at a.val (the chain rule to second order).
  static Taylor2 apply(const Taylor2& a, double f, double df, double ddf) {
    Taylor2 r(f);
    r.g = df * a.g;
    r.H = df * a.H + ddf * (a.g * a.g.transpose());
    return r;
  }
  Taylor2& operator+=(const Taylor2& o) { val += o.val; g += o.g; H += o.H; return *this; }
  Taylor2& operator-=(const Taylor2& o) { val -= o.val; g -= o.g; H -= o.H; return *this; }
  Taylor2& operator*=(const Taylor2& o) { return *this = *this * o; }
  Taylor2& operator/=(const Taylor2& o) { return *this = *this / o; }
  Taylor2& operator+=(double o) { val += o; return *this; }
  Taylor2& operator-=(double o) { val -= o; return *this; }
  Taylor2& operator*=(double o) { val *= o; g *= o; H *= o; return *this; }
  Taylor2& operator/=(double o) { return *this *= 1.0 / o; }

  friend Taylor2 operator*(const Taylor2& a, const Taylor2& b) {
    Taylor2 r(a.val * b.val);
    r.g = a.g * b.val + b.g * a.val;
    r.H = a.H * b.val + b.H * a.val + a.g * b.g.transpose() + b.g * a.g.transpose();
    return r;
  }
  friend Taylor2 operator/(const Taylor2& a, const Taylor2& b) {
    const double inv = 1.0 / b.val;
    return a * apply(b, inv, -inv * inv, 2 * inv * inv * inv);
  }
};

template <int N> inline Taylor2<N> operator-(Taylor2<N> a) { return a *= -1.0; }
template <int N> inline Taylor2<N> operator+(Taylor2<N> a, const Taylor2<N>& b) { return a += b; }
template <int N> inline Taylor2<N> operator-(Taylor2<N> a, const Taylor2<N>& b) { return a -= b; }
template <int N> inline Taylor2<N> operator+(Taylor2<N> a, double b) { return a += b; }
template <int N> inline Taylor2<N> operator+(double a, Taylor2<N> b) { return b += a; }
template <int N> inline Taylor2<N> operator-(Taylor2<N> a, double b) { return a -= b; }
template <int N> inline Taylor2<N> operator-(double a, const Taylor2<N>& b) { return -b + a; }
template <int N> inline Taylor2<N> operator*(Taylor2<N> a, double b) { return a *= b; }
template <int N> inline Taylor2<N> operator*(double a, Taylor2<N> b) { return b *= a; }
template <int N> inline Taylor2<N> operator/(Taylor2<N> a, double b) { return a /= b; }
template <int N> inline Taylor2<N> operator/(double a, const Taylor2<N>& b) { return Taylor2<N>(a) / b; }
template <int N> inline bool operator<(const Taylor2<N>& a, const Taylor2<N>& b) { return a.val < b.val; }
template <int N> inline bool operator>(const Taylor2<N>& a, const Taylor2<N>& b) { return a.val > b.val; }
template <int N> inline bool operator<(const Taylor2<N>& a, double b) { return a.val < b; }
template <int N> inline bool operator>(const Taylor2<N>& a, double b) { return a.val > b; }

template <int N> inline Taylor2<N> sin(const Taylor2<N>& a) {
  const double s = std::sin(a.val), c = std::cos(a.val);
  return Taylor2<N>::apply(a, s, c, -s);
}
template <int N> inline Taylor2<N> cos(const Taylor2<N>& a) {
  const double s = std::sin(a.val), c = std::cos(a.val);
  return Taylor2<N>::apply(a, c, -s, -c);
}
template <int N> inline Taylor2<N> sqrt(const Taylor2<N>& a) {
  const double s = std::sqrt(a.val);
  return Taylor2<N>::apply(a, s, 0.5 / s, -0.25 / (s * a.val));
}
template <int N> inline Taylor2<N> abs(const Taylor2<N>& a) { return a.val < 0 ? -a : a; }
template <int N> inline double value(const Taylor2<N>& x) { return x.val; }

}  // namespace spacearm::ad

namespace Eigen {
template <int N>
struct NumTraits<spacearm::ad::Taylor2<N>> : NumTraits<double> {
  using Real = spacearm::ad::Taylor2<N>;
  using NonInteger = spacearm::ad::Taylor2<N>;
  using Nested = spacearm::ad::Taylor2<N>;
  using Literal = double;
  enum { IsComplex = 0, IsInteger = 0, IsSigned = 1, RequireInitialization = 1, ReadCost = N * N, AddCost = N * N, MulCost = 4 * N * N };
};
template <int N, typename BinaryOp>
struct ScalarBinaryOpTraits<spacearm::ad::Taylor2<N>, double, BinaryOp> { using ReturnType = spacearm::ad::Taylor2<N>; };
template <int N, typename BinaryOp>
struct ScalarBinaryOpTraits<double, spacearm::ad::Taylor2<N>, BinaryOp> { using ReturnType = spacearm::ad::Taylor2<N>; };
}  // namespace Eigen
