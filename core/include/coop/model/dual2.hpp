#pragma once
// Dual2: a second-order forward-mode automatic-differentiation scalar (value, gradient, Hessian), and
// Dual1, its first-order sibling (value, gradient) for code paths that need no Hessian (an order of
// magnitude cheaper per operation).
//
// Used for the small geometric terms (manipulability, ellipsoid separation) whose hand-written second
// derivatives would be long and fragile. Storage is on the stack (at most kMaxInputs inputs), so evaluating
// a term allocates nothing. Every term that uses it is also checked against central differences in
// tests/unit/test_terms.cpp.
#include <Eigen/Core>
#include <cmath>

namespace coop::model {

/// Inputs: N at compile time, or Eigen::Dynamic for a run-time count of at most kMaxDynamicInputs.
template <int N>
class Dual2T {
 public:
  static constexpr int kMaxInputs = N == Eigen::Dynamic ? 12 : N;
  using Vector = Eigen::Matrix<double, N, 1, 0, kMaxInputs, 1>;
  using Matrix = Eigen::Matrix<double, N, N, 0, kMaxInputs, kMaxInputs>;
  using Dual2 = Dual2T<N>;

  Dual2T() : Dual2T(0.0, N == Eigen::Dynamic ? 0 : N) {}
  /// A constant with `inputs` zero derivatives.
  Dual2T(double value, int inputs) : v_(value), g_(Vector::Zero(inputs)), h_(Matrix::Zero(inputs, inputs)) {}
  /// The independent variable number `index` of `inputs`, at `value`.
  static Dual2 variable(double value, int index, int inputs) {
    Dual2 d(value, inputs);
    d.g_(index) = 1.0;
    return d;
  }

  double value() const { return v_; }
  const Vector& gradient() const { return g_; }
  const Matrix& hessian() const { return h_; }
  int inputs() const { return static_cast<int>(g_.size()); }

  Dual2 constant(double c) const { return Dual2(c, inputs()); }

  friend Dual2 operator+(const Dual2& a, const Dual2& b) { return Dual2(a.v_ + b.v_, a.g_ + b.g_, a.h_ + b.h_); }
  friend Dual2 operator-(const Dual2& a, const Dual2& b) { return Dual2(a.v_ - b.v_, a.g_ - b.g_, a.h_ - b.h_); }
  friend Dual2 operator-(const Dual2& a) { return Dual2(-a.v_, -a.g_, -a.h_); }
  friend Dual2 operator*(const Dual2& a, const Dual2& b) {
    Matrix h = a.h_ * b.v_ + b.h_ * a.v_;
    h.noalias() += a.g_ * b.g_.transpose();
    h.noalias() += b.g_ * a.g_.transpose();
    return Dual2(a.v_ * b.v_, a.g_ * b.v_ + b.g_ * a.v_, std::move(h));
  }
  friend Dual2 operator/(const Dual2& a, const Dual2& b) { return a * reciprocal(b); }

  friend Dual2 operator+(const Dual2& a, double c) { return Dual2(a.v_ + c, a.g_, a.h_); }
  friend Dual2 operator+(double c, const Dual2& a) { return a + c; }
  friend Dual2 operator-(const Dual2& a, double c) { return Dual2(a.v_ - c, a.g_, a.h_); }
  friend Dual2 operator-(double c, const Dual2& a) { return Dual2(c - a.v_, -a.g_, -a.h_); }
  friend Dual2 operator*(const Dual2& a, double c) { return Dual2(a.v_ * c, a.g_ * c, a.h_ * c); }
  friend Dual2 operator*(double c, const Dual2& a) { return a * c; }
  friend Dual2 operator/(const Dual2& a, double c) { return a * (1.0 / c); }

  Dual2& operator+=(const Dual2& b) { return *this = *this + b; }
  Dual2& operator-=(const Dual2& b) { return *this = *this - b; }
  Dual2& operator*=(const Dual2& b) { return *this = *this * b; }

  /// f(a) by the chain rule, given f(a), f'(a) and f''(a).
  static Dual2 chain(const Dual2& a, double f, double df, double d2f) {
    return Dual2(f, a.g_ * df, a.h_ * df + (a.g_ * a.g_.transpose()) * d2f);
  }
  friend Dual2 sin(const Dual2& a) { return chain(a, std::sin(a.v_), std::cos(a.v_), -std::sin(a.v_)); }
  friend Dual2 cos(const Dual2& a) { return chain(a, std::cos(a.v_), -std::sin(a.v_), -std::cos(a.v_)); }
  friend Dual2 sqrt(const Dual2& a) {
    const double r = std::sqrt(a.v_);
    return chain(a, r, 0.5 / r, -0.25 / (r * a.v_));
  }
  friend Dual2 reciprocal(const Dual2& a) {
    const double r = 1.0 / a.v_;
    return chain(a, r, -r * r, 2.0 * r * r * r);
  }

 private:
  Dual2T(double v, Vector g, Matrix h) : v_(v), g_(std::move(g)), h_(std::move(h)) {}
  double v_;
  Vector g_;
  Matrix h_;
};

using Dual2 = Dual2T<Eigen::Dynamic>;

/// First-order forward AD with N inputs (compile-time), the same interface as Dual2T without the Hessian.
template <int N>
class Dual1T {
 public:
  static constexpr int kMaxInputs = N;
  using Vector = Eigen::Matrix<double, N, 1>;
  using Dual1 = Dual1T<N>;

  Dual1T() : v_(0.0), g_(Vector::Zero()) {}
  Dual1T(double value, int) : v_(value), g_(Vector::Zero()) {}
  static Dual1 variable(double value, int index, int inputs) {
    Dual1 d(value, inputs);
    d.g_(index) = 1.0;
    return d;
  }
  double value() const { return v_; }
  const Vector& gradient() const { return g_; }
  int inputs() const { return N; }
  Dual1 constant(double c) const { return Dual1(c, N); }

  friend Dual1 operator+(const Dual1& a, const Dual1& b) { return Dual1(a.v_ + b.v_, a.g_ + b.g_); }
  friend Dual1 operator-(const Dual1& a, const Dual1& b) { return Dual1(a.v_ - b.v_, a.g_ - b.g_); }
  friend Dual1 operator-(const Dual1& a) { return Dual1(-a.v_, -a.g_); }
  friend Dual1 operator*(const Dual1& a, const Dual1& b) { return Dual1(a.v_ * b.v_, a.g_ * b.v_ + b.g_ * a.v_); }
  friend Dual1 operator/(const Dual1& a, const Dual1& b) { return a * reciprocal(b); }
  friend Dual1 operator+(const Dual1& a, double c) { return Dual1(a.v_ + c, a.g_); }
  friend Dual1 operator+(double c, const Dual1& a) { return a + c; }
  friend Dual1 operator-(const Dual1& a, double c) { return Dual1(a.v_ - c, a.g_); }
  friend Dual1 operator-(double c, const Dual1& a) { return Dual1(c - a.v_, -a.g_); }
  friend Dual1 operator*(const Dual1& a, double c) { return Dual1(a.v_ * c, a.g_ * c); }
  friend Dual1 operator*(double c, const Dual1& a) { return a * c; }
  friend Dual1 operator/(const Dual1& a, double c) { return a * (1.0 / c); }
  // in place, without a temporary (the same arithmetic as a + b, a - b)
  Dual1& operator+=(const Dual1& b) {
    v_ += b.v_;
    g_ += b.g_;
    return *this;
  }
  Dual1& operator-=(const Dual1& b) {
    v_ -= b.v_;
    g_ -= b.g_;
    return *this;
  }
  Dual1& operator*=(const Dual1& b) { return *this = *this * b; }
  /// *this += a b and *this -= a b, in place (the same arithmetic as *this + a * b)
  void add_product(const Dual1& a, const Dual1& b) {
    v_ += a.v_ * b.v_;
    g_ += a.g_ * b.v_ + b.g_ * a.v_;
  }
  void subtract_product(const Dual1& a, const Dual1& b) {
    v_ -= a.v_ * b.v_;
    g_ -= a.g_ * b.v_ + b.g_ * a.v_;
  }

  static Dual1 chain(const Dual1& a, double f, double df) { return Dual1(f, a.g_ * df); }
  friend Dual1 sin(const Dual1& a) { return chain(a, std::sin(a.v_), std::cos(a.v_)); }
  friend Dual1 cos(const Dual1& a) { return chain(a, std::cos(a.v_), -std::sin(a.v_)); }
  friend Dual1 sqrt(const Dual1& a) {
    const double r = std::sqrt(a.v_);
    return chain(a, r, 0.5 / r);
  }
  friend Dual1 reciprocal(const Dual1& a) {
    const double r = 1.0 / a.v_;
    return chain(a, r, -r * r);
  }

 private:
  Dual1T(double v, const Vector& g) : v_(v), g_(g) {}
  double v_;
  Vector g_;
};

// Plain doubles take the same templated code paths.
inline double reciprocal(double a) { return 1.0 / a; }
// acc += a b and acc -= a b for each scalar type: in place for first-order duals (no temporary)
inline void add_product(double& acc, double a, double b) { acc += a * b; }
inline void subtract_product(double& acc, double a, double b) { acc -= a * b; }
template <int N>
void add_product(Dual1T<N>& acc, const Dual1T<N>& a, const Dual1T<N>& b) {
  acc.add_product(a, b);
}
template <int N>
void subtract_product(Dual1T<N>& acc, const Dual1T<N>& a, const Dual1T<N>& b) {
  acc.subtract_product(a, b);
}
template <int N>
void add_product(Dual2T<N>& acc, const Dual2T<N>& a, const Dual2T<N>& b) {
  acc += a * b;
}
template <int N>
void subtract_product(Dual2T<N>& acc, const Dual2T<N>& a, const Dual2T<N>& b) {
  acc -= a * b;
}
inline double zero_like(double) { return 0.0; }
template <int N>
Dual2T<N> zero_like(const Dual2T<N>& like) {
  return like.constant(0.0);
}
template <int N>
Dual1T<N> zero_like(const Dual1T<N>& like) {
  return like.constant(0.0);
}

}  // namespace coop::model
