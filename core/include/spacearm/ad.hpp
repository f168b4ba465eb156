#pragma once
/// Forward-mode automatic differentiation: a dual number with a fixed number of
/// derivative directions. The dynamics are templated on the scalar, so instantiating
/// them with Dual<N> yields exact first derivatives in N directions at once.
#include <Eigen/Core>
#include <cmath>

namespace spacearm::ad {

/// Every operation is a plain loop over the N directions, forced inline: the recursions
/// make thousands of these per call, and an out-of-line call or Eigen's expression
/// machinery per operation costs more than the arithmetic (about 20x the double
/// recursion's time before, for N = 8).
#define SPACEARM_AD_INLINE inline __attribute__((always_inline))

/// The N directional derivatives: a plain array (an Eigen vector here would put Eigen's
/// expression layers into every scalar operation), with Eigen views for reading out.
template <int N>
struct Derivatives {
  alignas(16) double d[N];
  SPACEARM_AD_INLINE double& operator[](int i) { return d[i]; }
  SPACEARM_AD_INLINE const double& operator[](int i) const { return d[i]; }
  double* data() { return d; }
  const double* data() const { return d; }
  /// The first k derivatives as an Eigen vector.
  Eigen::Map<const Eigen::VectorXd> head(int k) const { return Eigen::Map<const Eigen::VectorXd>(d, k); }
  bool allFinite() const { return head(N).allFinite(); }
};

template <int N>
struct Dual {
  using Deriv = Derivatives<N>;
  double val = 0.0;
  Deriv der;

  SPACEARM_AD_INLINE Dual() { fill(0.0); }
  SPACEARM_AD_INLINE Dual(double v) : val(v) { fill(0.0); }  // NOLINT: constants convert implicitly
  Dual(double v, const Deriv& d) : val(v), der(d) {}

  /// A variable: value v, seeded with unit derivative in direction i.
  static Dual variable(double v, int i) {
    Dual d(v);
    d.der[i] = 1.0;
    return d;
  }

  SPACEARM_AD_INLINE void fill(double x) {
    for (int i = 0; i < N; ++i) der.d[i] = x;
  }
  SPACEARM_AD_INLINE Dual& operator+=(const Dual& o) {
    val += o.val;
    for (int i = 0; i < N; ++i) der.d[i] += o.der.d[i];
    return *this;
  }
  SPACEARM_AD_INLINE Dual& operator-=(const Dual& o) {
    val -= o.val;
    for (int i = 0; i < N; ++i) der.d[i] -= o.der.d[i];
    return *this;
  }
  SPACEARM_AD_INLINE Dual& operator*=(const Dual& o) {
    for (int i = 0; i < N; ++i) der.d[i] = der.d[i] * o.val + o.der.d[i] * val;
    val *= o.val;
    return *this;
  }
  SPACEARM_AD_INLINE Dual& operator/=(const Dual& o) {
    const double inv = 1.0 / o.val, r = val * inv;
    for (int i = 0; i < N; ++i) der.d[i] = (der.d[i] - o.der.d[i] * r) * inv;
    val = r;
    return *this;
  }
  SPACEARM_AD_INLINE Dual& operator+=(double o) { val += o; return *this; }
  SPACEARM_AD_INLINE Dual& operator-=(double o) { val -= o; return *this; }
  SPACEARM_AD_INLINE Dual& operator*=(double o) {
    val *= o;
    for (int i = 0; i < N; ++i) der.d[i] *= o;
    return *this;
  }
  SPACEARM_AD_INLINE Dual& operator/=(double o) { return *this *= 1.0 / o; }

  /// f(val) with derivative df: the chain rule.
  SPACEARM_AD_INLINE Dual chain(double f, double df) const {
    Dual r;
    r.val = f;
    for (int i = 0; i < N; ++i) r.der.d[i] = der.d[i] * df;
    return r;
  }
};

template <int N> SPACEARM_AD_INLINE Dual<N> operator-(const Dual<N>& a) { return a.chain(-a.val, -1.0); }
template <int N> SPACEARM_AD_INLINE Dual<N> operator+(const Dual<N>& a) { return a; }
template <int N> SPACEARM_AD_INLINE Dual<N> operator+(Dual<N> a, const Dual<N>& b) { return a += b; }
template <int N> SPACEARM_AD_INLINE Dual<N> operator-(Dual<N> a, const Dual<N>& b) { return a -= b; }
template <int N> SPACEARM_AD_INLINE Dual<N> operator*(Dual<N> a, const Dual<N>& b) { return a *= b; }
template <int N> SPACEARM_AD_INLINE Dual<N> operator/(Dual<N> a, const Dual<N>& b) { return a /= b; }
template <int N> SPACEARM_AD_INLINE Dual<N> operator+(Dual<N> a, double b) { return a += b; }
template <int N> SPACEARM_AD_INLINE Dual<N> operator+(double a, Dual<N> b) { return b += a; }
template <int N> SPACEARM_AD_INLINE Dual<N> operator-(Dual<N> a, double b) { return a -= b; }
template <int N> SPACEARM_AD_INLINE Dual<N> operator-(double a, const Dual<N>& b) { return b.chain(a - b.val, -1.0); }
template <int N> SPACEARM_AD_INLINE Dual<N> operator*(Dual<N> a, double b) { return a *= b; }
template <int N> SPACEARM_AD_INLINE Dual<N> operator*(double a, Dual<N> b) { return b *= a; }
template <int N> SPACEARM_AD_INLINE Dual<N> operator/(Dual<N> a, double b) { return a /= b; }
template <int N> SPACEARM_AD_INLINE Dual<N> operator/(double a, const Dual<N>& b) {
  const double inv = 1.0 / b.val;
  return b.chain(a * inv, -a * inv * inv);
}

template <int N> inline bool operator<(const Dual<N>& a, const Dual<N>& b) { return a.val < b.val; }
template <int N> inline bool operator>(const Dual<N>& a, const Dual<N>& b) { return a.val > b.val; }
template <int N> inline bool operator<(const Dual<N>& a, double b) { return a.val < b; }
template <int N> inline bool operator>(const Dual<N>& a, double b) { return a.val > b; }

template <int N> inline Dual<N> sin(const Dual<N>& a) { return a.chain(std::sin(a.val), std::cos(a.val)); }
template <int N> inline Dual<N> cos(const Dual<N>& a) { return a.chain(std::cos(a.val), -std::sin(a.val)); }
template <int N> inline Dual<N> sqrt(const Dual<N>& a) {
  const double s = std::sqrt(a.val);
  return a.chain(s, 0.5 / s);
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
