#pragma once
/// Forward-mode automatic differentiation: a dual number with a fixed number of
/// derivative directions. The dynamics are templated on the scalar, so instantiating
/// them with Dual<N> yields exact first derivatives in N directions at once.
#include <Eigen/Core>
#include <cmath>

namespace spacearm::ad {

template <int N>
struct Dual {
  using Deriv = Eigen::Matrix<double, N, 1>;
  double val = 0.0;
  Deriv der = Deriv::Zero();

  Dual() = default;
  Dual(double v) : val(v), der(Deriv::Zero()) {}  // NOLINT: constants convert implicitly
  Dual(double v, const Deriv& d) : val(v), der(d) {}

  /// A variable: value v, seeded with unit derivative in direction i.
  static Dual variable(double v, int i) {
    Dual d(v);
    d.der[i] = 1.0;
    return d;
  }

  Dual& operator+=(const Dual& o) { val += o.val; der += o.der; return *this; }
  Dual& operator-=(const Dual& o) { val -= o.val; der -= o.der; return *this; }
  Dual& operator*=(const Dual& o) { der = der * o.val + o.der * val; val *= o.val; return *this; }
  Dual& operator/=(const Dual& o) {
    const double inv = 1.0 / o.val;
    der = (der - o.der * (val * inv)) * inv;
    val *= inv;
    return *this;
  }
  Dual& operator+=(double o) { val += o; return *this; }
  Dual& operator-=(double o) { val -= o; return *this; }
  Dual& operator*=(double o) { val *= o; der *= o; return *this; }
  Dual& operator/=(double o) { val /= o; der /= o; return *this; }
};

template <int N> inline Dual<N> operator-(const Dual<N>& a) { return Dual<N>(-a.val, -a.der); }
template <int N> inline Dual<N> operator+(const Dual<N>& a) { return a; }
template <int N> inline Dual<N> operator+(Dual<N> a, const Dual<N>& b) { return a += b; }
template <int N> inline Dual<N> operator-(Dual<N> a, const Dual<N>& b) { return a -= b; }
template <int N> inline Dual<N> operator*(const Dual<N>& a, const Dual<N>& b) {
  return Dual<N>(a.val * b.val, a.der * b.val + b.der * a.val);
}
template <int N> inline Dual<N> operator/(Dual<N> a, const Dual<N>& b) { return a /= b; }
template <int N> inline Dual<N> operator+(Dual<N> a, double b) { return a += b; }
template <int N> inline Dual<N> operator+(double a, Dual<N> b) { return b += a; }
template <int N> inline Dual<N> operator-(Dual<N> a, double b) { return a -= b; }
template <int N> inline Dual<N> operator-(double a, const Dual<N>& b) { return Dual<N>(a - b.val, -b.der); }
template <int N> inline Dual<N> operator*(Dual<N> a, double b) { return a *= b; }
template <int N> inline Dual<N> operator*(double a, Dual<N> b) { return b *= a; }
template <int N> inline Dual<N> operator/(Dual<N> a, double b) { return a /= b; }
template <int N> inline Dual<N> operator/(double a, const Dual<N>& b) {
  const double inv = 1.0 / b.val;
  return Dual<N>(a * inv, b.der * (-a * inv * inv));
}

template <int N> inline bool operator<(const Dual<N>& a, const Dual<N>& b) { return a.val < b.val; }
template <int N> inline bool operator>(const Dual<N>& a, const Dual<N>& b) { return a.val > b.val; }
template <int N> inline bool operator<(const Dual<N>& a, double b) { return a.val < b; }
template <int N> inline bool operator>(const Dual<N>& a, double b) { return a.val > b; }

template <int N> inline Dual<N> sin(const Dual<N>& a) { return Dual<N>(std::sin(a.val), a.der * std::cos(a.val)); }
template <int N> inline Dual<N> cos(const Dual<N>& a) { return Dual<N>(std::cos(a.val), a.der * (-std::sin(a.val))); }
template <int N> inline Dual<N> sqrt(const Dual<N>& a) {
  const double s = std::sqrt(a.val);
  return Dual<N>(s, a.der * (0.5 / s));
}
template <int N> inline Dual<N> abs(const Dual<N>& a) { return a.val < 0 ? -a : a; }
template <int N> inline bool isfinite(const Dual<N>& a) { return std::isfinite(a.val) && a.der.allFinite(); }

/// The value of a scalar, whether it is a plain double or a dual number.
inline double value(double x) { return x; }
template <int N> inline double value(const Dual<N>& x) { return x.val; }

}  // namespace spacearm::ad

namespace Eigen {
template <int N>
struct NumTraits<spacearm::ad::Dual<N>> : NumTraits<double> {
  using Real = spacearm::ad::Dual<N>;
  using NonInteger = spacearm::ad::Dual<N>;
  using Nested = spacearm::ad::Dual<N>;
  using Literal = double;
  enum { IsComplex = 0, IsInteger = 0, IsSigned = 1, RequireInitialization = 1, ReadCost = N + 1, AddCost = N + 1, MulCost = 3 * N + 1 };
};
template <int N, typename BinaryOp>
struct ScalarBinaryOpTraits<spacearm::ad::Dual<N>, double, BinaryOp> { using ReturnType = spacearm::ad::Dual<N>; };
template <int N, typename BinaryOp>
struct ScalarBinaryOpTraits<double, spacearm::ad::Dual<N>, BinaryOp> { using ReturnType = spacearm::ad::Dual<N>; };
}  // namespace Eigen
