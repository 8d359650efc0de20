#include "coop/ocp/ocp_qp.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <type_traits>

#include "coop/core/error.hpp"

namespace coop::ocp {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

void check_dims(const OcpQpDims& d, const char* who) {
  if (d.nx < 1 || d.nu < 1 || d.horizon < 1 || static_cast<int>(d.ng.size()) != d.horizon + 1)
    throw Error(std::string(who) + ": dimensions must be positive and ng must have N + 1 entries");
}
using Pattern = RiccatiIpm::Pattern;

// Views of the solver's and the QP's dynamic storage with the sizes known at compile time (Eigen::Dynamic:
// known at run time): the stage kernels below are compiled once per specialized stage size.
template <int R, int C>
using Mat = Eigen::Matrix<double, R, C>;
template <int R, int C>
Eigen::Map<Mat<R, C>> view(MatrixXd& m) {
  return {m.data(), m.rows(), m.cols()};
}
template <int R, int C>
Eigen::Map<const Mat<R, C>> view(const MatrixXd& m) {
  return {m.data(), m.rows(), m.cols()};
}
template <int R>
Eigen::Map<Mat<R, 1>> view(VectorXd& v) {
  return {v.data(), v.size()};
}
template <int R>
Eigen::Map<const Mat<R, 1>> view(const VectorXd& v) {
  return {v.data(), v.size()};
}
// the first / last n coefficients of v, n fixed at compile time when N is
template <int N, class V>
auto head(V&& v, Eigen::Index n) {
  return v.template segment<N>(0, n);
}
template <int N, class V>
auto tail(V&& v, Eigen::Index n) {
  return v.template segment<N>(v.size() - n, n);
}
constexpr int sum_of(int a, int b) { return a == Eigen::Dynamic || b == Eigen::Dynamic ? Eigen::Dynamic : a + b; }

// The general rows' products for a stage whose G is dense on its first W variables (W = g_width, fixed at
// compile time): out = G v, out -= G' v, out += G' diag(w) G. Eigen's products of run-time sizes cost a
// follower's 6 x 6 coupling rows more in their set-up than in their arithmetic.
template <int W>
Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, W>> dense_rows(const MatrixXd& g) {
  return {g.data(), g.rows(), W};
}
template <int W>
void dense_times(const MatrixXd& g, const VectorXd& v, VectorXd& out) {
  out.noalias() = dense_rows<W>(g).lazyProduct(v.template head<W>());
}
template <int W>
void dense_transpose_subtract(const MatrixXd& g, const VectorXd& v, VectorXd& out) {
  out.template head<W>().noalias() -= dense_rows<W>(g).transpose().lazyProduct(v);
}
template <int W>
void dense_add_gram(const MatrixXd& g, const VectorXd& w, MatrixXd& out) {
  const auto rows = dense_rows<W>(g);
  Eigen::Matrix<double, W, W> sum = Eigen::Matrix<double, W, W>::Zero();
  for (Eigen::Index r = 0; r < rows.rows(); ++r) {
    if (w(r) == 0.0) continue;
    const Eigen::Matrix<double, W, 1> row = rows.row(r).transpose();
    sum.noalias() += (w(r) * row) * row.transpose();
  }
  out.template topLeftCorner<W, W>() += sum;
}
template <int W>
constexpr RiccatiIpm::DenseRowKernels dense_row_kernels() {
  if constexpr (W == Eigen::Dynamic) return {};
  else return {W, &dense_times<W>, &dense_transpose_subtract<W>, &dense_add_gram<W>};
}

// a b: coefficient by coefficient when both sizes are fixed (the stages are small: Eigen's blocked product
// costs more in its set-up than in its arithmetic), else Eigen's choice
template <class A, class B>
auto product(const A& a, const B& b) {
  if constexpr (A::SizeAtCompileTime != Eigen::Dynamic && B::SizeAtCompileTime != Eigen::Dynamic) return a.lazyProduct(b);
  else return a * b;
}

// out = X M (assign) for a stage block M
template <class X, class M, class Out>
void times(const X& x, const M& m, const Pattern& p, Out&& out) {
  if (!p.sparse) {
    out.noalias() = product(x, m);
    return;
  }
  out.setZero();
  for (const auto& e : p.entries) out.col(e.col) += e.value * x.col(e.row);
}
// out += M' X
template <class M, class X, class Out>
void add_transpose_times(const M& m, const Pattern& p, const X& x, Out&& out) {
  if (!p.sparse) {
    out.noalias() += product(m.transpose(), x);
    return;
  }
  for (const auto& e : p.entries) out.row(e.col) += e.value * x.row(e.row);
}
// the lower triangle of out += M' X, for a product known to be symmetric (A' P A); a dense M adds it whole
template <class M, class X, class Out>
void add_lower_transpose_times(const M& m, const Pattern& p, const X& x, Out&& out) {
  if (!p.sparse) {
    out.noalias() += product(m.transpose(), x);
    return;
  }
  for (const auto& e : p.entries)
    for (Eigen::Index c = 0; c <= e.col; ++c) out(e.col, c) += e.value * x(e.row, c);
}
// out += X Y' by columns of X (contiguous: whole-column products), for a product known to be symmetric
// (Sbar' K = St Kt'): the caller mirrors its lower triangle
template <class X, class Y, class Out>
void add_product_transposed(const X& x, const Y& y, Out&& out) {
  for (Eigen::Index j = 0; j < x.cols(); ++j)
    for (Eigen::Index c = 0; c < out.cols(); ++c) out.col(c) += y(c, j) * x.col(j);
}
// the upper triangle from the lower
template <class M>
void mirror_lower(M&& p) {
  for (Eigen::Index c = 1; c < p.cols(); ++c)
    for (Eigen::Index r = 0; r < c; ++r) p(r, c) = p(c, r);
}
// out += M v
template <class M, class V, class O>
void add_times_vector(const M& m, const Pattern& p, const V& v, O&& out) {
  if (!p.sparse) {
    out.noalias() += m * v;
    return;
  }
  for (const auto& e : p.entries) out(e.row) += e.value * v(e.col);
}
// out += M' v
template <class M, class V, class O>
void add_transpose_times_vector(const M& m, const Pattern& p, const V& v, O&& out) {
  if (!p.sparse) {
    out.noalias() += m.transpose() * v;
    return;
  }
  for (const auto& e : p.entries) out(e.col) += e.value * v(e.row);
}

// P is symmetric up to rounding: make it exactly so
template <class M>
void make_symmetric(M&& p) {
  for (Eigen::Index i = 0; i < p.rows(); ++i)
    for (Eigen::Index j = 0; j < i; ++j) p(i, j) = p(j, i) = 0.5 * (p(i, j) + p(j, i));
}

// L D L' = A (L unit lower triangular): L below A's diagonal, D on it, 1 / D in inv_diag; A's upper triangle
// is the work space (L D by rows). No square roots: the Riccati recursion is one chain of dependent
// factorizations, stage after stage, and a square root's latency was a Cholesky column's; each column keeps
// one division (the solves multiply by its reciprocal). (L D)(i, j) is kept as the column's sum before its
// scaling, not as L(i, j) d_j after it: the next pivot then waits on one product after the division, not
// two. False when a pivot is not above zero (or not a number): A is not positive definite.
template <class M, class V>
bool ldlt_in_place(M&& a, V&& inv_diag) {
  const Eigen::Index n = a.rows();
  for (Eigen::Index j = 0; j < n; ++j) {
    double d = a(j, j);
    for (Eigen::Index c = 0; c < j; ++c) d -= a(j, c) * a(c, j);
    if (!(d > 0.0)) return false;
    a(j, j) = d;
    const double inv = 1.0 / d;
    inv_diag(j) = inv;
    for (Eigen::Index i = j + 1; i < n; ++i) {
      double x = a(i, j);
      for (Eigen::Index c = 0; c < j; ++c) x -= a(i, c) * a(c, j);
      a(j, i) = x;  // (L D)(i, j), above the diagonal
      a(i, j) = x * inv;
    }
  }
  return true;
}

// Xt = Xt (L D L')^-1, i.e. X = (L D L')^-1 X on X's transpose, a column of Xt (a row of X) at a time: X's
// columns are independent chains. K's rows are Kt's columns, contiguous.
template <class Lower, class V, class Xt>
void ldlt_solve_transposed_in_place(const Lower& l, const V& inv_diag, Xt&& xt) {
  const Eigen::Index n = l.rows();
  for (Eigen::Index i = 1; i < n; ++i)
    for (Eigen::Index j = 0; j < i; ++j) xt.col(i) -= l(i, j) * xt.col(j);
  for (Eigen::Index i = n - 1; i >= 0; --i) {
    xt.col(i) *= inv_diag(i);
    for (Eigen::Index j = i + 1; j < n; ++j) xt.col(i) -= l(j, i) * xt.col(j);
  }
}
// X = (L D L')^-1 X
template <class Lower, class V, class X>
void ldlt_solve_in_place(const Lower& l, const V& inv_diag, X&& x) {
  ldlt_solve_transposed_in_place(l, inv_diag, x.transpose());
}

// L D L' = Rbar; near convergence the active rows' weights reach 1e12 and rounding can cost R + B'PB its
// definiteness: one retry with a relative shift of the diagonal
template <int NU>
bool factor_rbar(MatrixXd& rbar, MatrixXd& lower, VectorXd& inv_diag) {
  auto r = view<NU, NU>(rbar);
  auto l = view<NU, NU>(lower);
  auto d = view<NU>(inv_diag);
  l = r;
  if (ldlt_in_place(l, d)) return true;
  r.diagonal().array() += 1e-10 * (1.0 + r.diagonal().cwiseAbs().maxCoeff());
  l = r;
  return ldlt_in_place(l, d);
}

}  // namespace

void RiccatiIpm::Pattern::build(const MatrixXd& m) {
  entries.clear();
  const auto full = m.size();
  sparse = true;
  for (Eigen::Index j = 0; j < m.cols() && sparse; ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      if (m(i, j) != 0.0) {
        if (static_cast<Eigen::Index>(entries.size()) * 2 >= full) {
          sparse = false;
          break;
        }
        entries.push_back({static_cast<int>(i), static_cast<int>(j), m(i, j)});
      }
}

void RiccatiIpm::RowPattern::build(const MatrixXd& g, int width, bool allowed) {
  start.clear();
  col.clear();
  val.clear();
  by_rows = false;
  if (!allowed || g.rows() == 0) return;
  Eigen::Index nnz = 0;
  for (Eigen::Index j = 0; j < width; ++j)
    for (Eigen::Index i = 0; i < g.rows(); ++i) nnz += g(i, j) != 0.0;
  if (nnz * 2 > g.rows() * static_cast<Eigen::Index>(width) && g.rows() > kFewRows) return;
  by_rows = true;
  start.push_back(0);
  for (Eigen::Index i = 0; i < g.rows(); ++i) {
    for (Eigen::Index j = 0; j < width; ++j)
      if (g(i, j) != 0.0) {
        col.push_back(static_cast<int>(j));
        val.push_back(g(i, j));
      }
    start.push_back(static_cast<int>(col.size()));
  }
}

std::string QpResiduals::to_string() const {
  char text[160];
  std::snprintf(text, sizeof text, "stationarity %.1e, equalities %.1e, inequalities %.1e, complementarity %.1e",
                stationarity, equality, inequality, complementarity);
  return text;
}

std::string to_string(QpStatus s) {
  switch (s) {
    case QpStatus::solved: return "solved";
    case QpStatus::iteration_limit: return "iteration_limit";
    case QpStatus::numerical_failure: return "numerical_failure";
  }
  return "numerical_failure";
}

OcpQp::OcpQp(const OcpQpDims& d) : dims(d) {
  check_dims(d, "OcpQp");
  const int n = d.horizon;
  H.resize(n + 1);
  h.resize(n + 1);
  A.resize(n);
  B.resize(n);
  b.resize(n);
  z_lo.resize(n + 1);
  z_hi.resize(n + 1);
  G.resize(n + 1);
  g_lo.resize(n + 1);
  g_hi.resize(n + 1);
  soft.resize(n + 1);
  for (int k = 0; k <= n; ++k) {
    const int m = nz(k);
    H[k].setZero(m, m);
    h[k].setZero(m);
    if (k < n) {
      A[k].setZero(d.nx, d.nx);
      B[k].setZero(d.nx, d.nu);
      b[k].setZero(d.nx);
    }
    z_lo[k].setConstant(m, -kInf);
    z_hi[k].setConstant(m, kInf);
    G[k].setZero(d.ng[k], m);
    g_lo[k].setConstant(d.ng[k], -kInf);
    g_hi[k].setConstant(d.ng[k], kInf);
    soft[k].assign(d.ng[k], 0);
  }
  x_init.setZero(d.nx);
}

OcpQpSolution::OcpQpSolution(const OcpQpDims& d) {
  const int n = d.horizon;
  z.resize(n + 1);
  pi.resize(n + 1);
  g_mult.resize(n + 1);
  for (int k = 0; k <= n; ++k) {
    z[k].setZero(k < n ? d.nx + d.nu : d.nx);
    pi[k].setZero(d.nx);
    g_mult[k].setZero(d.ng[k]);
  }
}

RiccatiIpm::RiccatiIpm(const OcpQpDims& dims, OcpQpSettings settings) : dims_(dims), settings_(settings) {
  check_dims(dims, "RiccatiIpm");
  if (!(settings.warm_start_band >= 1.0) || !std::isfinite(settings.warm_start_band))
    throw Error("RiccatiIpm: warm_start_band must be a finite factor of at least 1, got " + std::to_string(settings.warm_start_band));
  const int n = dims.horizon, nx = dims.nx, nu = dims.nu;
  if (dims.state_blocks.size() > 1) {
    block_start_.push_back(0);
    for (int b : dims.state_blocks) {
      if (b < 1) throw Error("RiccatiIpm: state blocks must be positive");
      block_start_.push_back(block_start_.back() + b);
    }
    if (block_start_.back() != nx) throw Error("RiccatiIpm: the state blocks must sum to nx");
    block_of_.resize(nx);
    for (std::size_t b = 0; b + 1 < block_start_.size(); ++b)
      for (int i = block_start_[b]; i < block_start_[b + 1]; ++i) block_of_[i] = static_cast<int>(b);
  }
  // the stage kernels compiled for this problem's sizes: the kinematic agent (6, 6), the dynamic agent
  // (12, 6), the two-agent kinematic and dynamic teams (17, 5), (22, 5); any other: sizes at run time
  auto use = [this](auto nx_c, auto nu_c) {
    constexpr int NX = decltype(nx_c)::value, NU = decltype(nu_c)::value;
    riccati_ = &RiccatiIpm::riccati<NX, NU>;
    stage_passes_ = &RiccatiIpm::stage_passes<NX, NU>;
    stage_residuals_ = &RiccatiIpm::stage_residuals<NX, NU>;
    stage_hessian_ = &RiccatiIpm::stage_hessian<NX, NU>;
    dense_rows_ = {dense_row_kernels<NX>(), dense_row_kernels<sum_of(NX, NU)>()};
  };
  using Fixed6 = std::integral_constant<int, 6>;
  using Fixed5 = std::integral_constant<int, 5>;
  const bool fixed = settings.fixed_size_kernels;
  if (fixed && nx == 6 && nu == 6) use(Fixed6{}, Fixed6{});
  else if (fixed && nx == 12 && nu == 6) use(std::integral_constant<int, 12>{}, Fixed6{});
  else if (fixed && nx == 17 && nu == 5) use(std::integral_constant<int, 17>{}, Fixed5{});
  else if (fixed && nx == 22 && nu == 5) use(std::integral_constant<int, 22>{}, Fixed5{});
  else use(std::integral_constant<int, Eigen::Dynamic>{}, std::integral_constant<int, Eigen::Dynamic>{});
  rank_scratch_a_.setZero(nx);
  rank_scratch_b_.setZero(nx);
  // U M U' pays while its rank is small against nx (measured: docs/ocp.md)
  max_rank_ = nx / 4;
  st_.resize(n + 1);
  int row_capacity = 0;
  for (int k = 0; k <= n; ++k) {
    Stage& s = st_[k];
    const int nz = k < n ? nx + nu : nx, ng = dims.ng[k];
    const int cap = 2 * (nz + ng);
    s.rows.reserve(cap);
    row_capacity += cap;
    for (VectorXd* v : {&s.s, &s.nu, &s.ds, &s.dnu, &s.r_s, &s.r_ns, &s.nu_inv, &s.best_s, &s.best_nu}) v->setZero(cap);
    for (VectorXd* v : {&s.r_z, &s.q, &s.dz}) v->setZero(nz);
    s.gz.setZero(ng);
    s.gv.setZero(ng);
    s.wg.setZero(ng);
    for (VectorXd* v : {&s.r_dyn, &s.dpi, &s.p, &s.v}) v->setZero(nx);
    s.kff.setZero(nu);
    s.Ht.setZero(nz, nz);
    s.WG.setZero(ng, nz);
    s.P.setZero(nx, nx);
    for (MatrixXd* m : {&s.U, &s.M, &s.V}) m->setZero(nx, nx);
    s.BU.setZero(nu, nx);
    s.BUM.setZero(nu, nx);
    s.Rinv.setZero(nu, nu);
    s.PA.setZero(nx, nx);
    s.PB.setZero(nx, nu);
    s.Rbar.setZero(nu, nu);
    s.St.setZero(nx, nu);
    s.Kt.setZero(nx, nu);
    s.g_pattern.start.reserve(ng + 1);
    s.g_pattern.col.reserve(static_cast<std::size_t>(ng) * nz);
    s.g_pattern.val.reserve(static_cast<std::size_t>(ng) * nz);
    s.a_pattern.entries.reserve(nx * nx);
    s.b_pattern.entries.reserve(nx * nu);
    s.L.setZero(nu, nu);
    s.L_inv_diag.setZero(nu);
    best_z_.push_back(VectorXd::Zero(nz));
    entry_z_.push_back(VectorXd::Zero(nz));
    best_pi_.push_back(VectorXd::Zero(nx));
    previous_rows_.emplace_back();
    previous_rows_.back().reserve(cap);
  }
  for (VectorXd* v : {&rows_.t, &rows_.lam, &rows_.dt, &rows_.dlam, &rows_.w, &rows_.rhs, &rows_.r_t, &rows_.r_lt, &rows_.c,
                      &rows_.lam_inv, &rows_.sign, &rows_.sw, &rows_.best_t, &rows_.best_lam, &previous_lam_})
    v->setZero(row_capacity);
  previous_offset_.assign(n + 1, 0);
  seat_rows();
}

void RiccatiIpm::save_best(const OcpQpSolution& sol) {
  rows_.best_t.head(rows_.size) = rows_.t.head(rows_.size);
  rows_.best_lam.head(rows_.size) = rows_.lam.head(rows_.size);
  for (int k = 0; k <= dims_.horizon; ++k) {
    Stage& s = st_[k];
    best_z_[k] = sol.z[k];
    best_pi_[k] = sol.pi[k];
    s.best_s = s.s;
    s.best_nu = s.nu;
  }
}

void RiccatiIpm::restore_best(OcpQpSolution& sol) {
  rows_.t.head(rows_.size) = rows_.best_t.head(rows_.size);
  rows_.lam.head(rows_.size) = rows_.best_lam.head(rows_.size);
  for (int k = 0; k <= dims_.horizon; ++k) {
    Stage& s = st_[k];
    sol.z[k] = best_z_[k];
    sol.pi[k] = best_pi_[k];
    s.s = s.best_s;
    s.nu = s.best_nu;
  }
}

double RiccatiIpm::row_value(int k, const Row& r, const VectorXd& z) const {
  return r.sign * ((r.general ? st_[k].gv(r.idx) : z(r.idx)) - r.beta);
}

void RiccatiIpm::general_rows(const OcpQp& qp, int k, const VectorXd& z) {
  if (dims_.ng[k] > 0) g_times(qp, k, z, st_[k].gv);
}

const RiccatiIpm::DenseRowKernels* RiccatiIpm::dense_row_kernels_for(int width) const {
  for (const DenseRowKernels& d : dense_rows_)
    if (d.times && d.width == width) return &d;
  return nullptr;
}

void RiccatiIpm::g_times(const OcpQp& qp, int k, const VectorXd& v, VectorXd& out) const {
  const Stage& s = st_[k];
  const RowPattern& p = s.g_pattern;
  if (!p.by_rows) {
    if (const DenseRowKernels* d = dense_row_kernels_for(s.g_width)) return d->times(qp.G[k], v, out);
    out.noalias() = qp.G[k].leftCols(s.g_width).lazyProduct(v.head(s.g_width));  // coefficient-based: as above
    return;
  }
  for (int r = 0; r < dims_.ng[k]; ++r) {
    double acc = 0.0;
    for (int a = p.start[r]; a < p.start[r + 1]; ++a) acc += p.val[a] * v(p.col[a]);
    out(r) = acc;
  }
}

void RiccatiIpm::g_transpose_subtract(const OcpQp& qp, int k, const VectorXd& v, VectorXd& out) const {
  const Stage& s = st_[k];
  const RowPattern& p = s.g_pattern;
  if (!p.by_rows) {
    if (const DenseRowKernels* d = dense_row_kernels_for(s.g_width)) return d->transpose_subtract(qp.G[k], v, out);
    out.head(s.g_width).noalias() -= qp.G[k].leftCols(s.g_width).transpose().lazyProduct(v);
    return;
  }
  for (int r = 0; r < dims_.ng[k]; ++r)
    for (int a = p.start[r]; a < p.start[r + 1]; ++a) out(p.col[a]) -= p.val[a] * v(r);
}

void RiccatiIpm::add_g_gram(const OcpQp& qp, int k, const VectorXd& w, MatrixXd& out) {
  Stage& s = st_[k];
  const RowPattern& p = s.g_pattern;
  const int width = s.g_width;
  if (!p.by_rows) {
    if (const DenseRowKernels* d = dense_row_kernels_for(width)) return d->add_gram(qp.G[k], w, out);
    s.WG.leftCols(width).noalias() = w.asDiagonal() * qp.G[k].leftCols(width);
    out.topLeftCorner(width, width).noalias() += qp.G[k].leftCols(width).transpose() * s.WG.leftCols(width);
    return;
  }
  for (int r = 0; r < dims_.ng[k]; ++r) {
    if (w(r) == 0.0) continue;
    for (int a = p.start[r]; a < p.start[r + 1]; ++a) {
      const double wa = w(r) * p.val[a];
      for (int b = p.start[r]; b < p.start[r + 1]; ++b) out(p.col[a], p.col[b]) += wa * p.val[b];
    }
  }
}

void RiccatiIpm::build_rows(const OcpQp& qp) {
  num_comp_ = 0;
  bounds_are_numbers_ = true;
  for (int k = 0; k <= dims_.horizon; ++k) {
    Stage& s = st_[k];
    s.rows.clear();
    // each row written in place: a Row built on the stack and copied in was read back before its narrow
    // fields' stores had landed (a store-forwarding stall on every row: 3 % of a follower's step)
    auto add = [&s](int idx, bool general, bool soft, double sign, double beta) {
      Row& r = s.rows.emplace_back();
      r.idx = idx;
      r.general = general;
      r.soft = soft;
      r.sign = sign;
      r.beta = beta;
    };
    const int first = k == 0 ? dims_.nx : 0;  // x_0 is fixed: its bounds do not apply
    for (int j = first; j < qp.nz(k); ++j) {
      const double lo = qp.z_lo[k](j), hi = qp.z_hi[k](j);
      if (std::isnan(lo) || std::isnan(hi)) bounds_are_numbers_ = false;
      if (std::isfinite(lo)) add(j, false, false, 1.0, lo);
      if (std::isfinite(hi)) add(j, false, false, -1.0, hi);
    }
    s.n_bounds = static_cast<int>(s.rows.size());
    for (const bool soft : {false, true}) {  // the hard rows, then the soft
      if (soft) s.n_hard = static_cast<int>(s.rows.size());
      for (int r = 0; r < dims_.ng[k]; ++r) {
        if ((qp.soft[k][r] != 0) != soft) continue;
        const double lo = qp.g_lo[k](r), hi = qp.g_hi[k](r);
        if (std::isnan(lo) || std::isnan(hi)) bounds_are_numbers_ = false;
        if (std::isfinite(lo)) add(r, true, soft, 1.0, lo);
        if (std::isfinite(hi)) add(r, true, soft, -1.0, hi);
      }
    }
    num_comp_ += 2 * static_cast<int>(s.rows.size()) - s.n_hard;
  }
  seat_rows();
  for (Stage& s : st_)
    for (std::size_t i = 0; i < s.rows.size(); ++i) s.sign(static_cast<Eigen::Index>(i)) = s.rows[i].sign;
}

void RiccatiIpm::seat_rows() {
  int offset = 0;
  for (Stage& s : st_) {
    const int m = static_cast<int>(s.rows.size());
    s.offset = offset;
    // Eigen's way to point a Map elsewhere: construct it again in place
    auto seat = [offset, m](Stage::RowVector& view, VectorXd& array) { new (&view) Stage::RowVector(array.data() + offset, m); };
    seat(s.t, rows_.t);
    seat(s.lam, rows_.lam);
    seat(s.dt, rows_.dt);
    seat(s.dlam, rows_.dlam);
    seat(s.w, rows_.w);
    seat(s.rhs, rows_.rhs);
    seat(s.r_t, rows_.r_t);
    seat(s.r_lt, rows_.r_lt);
    seat(s.c, rows_.c);
    seat(s.lam_inv, rows_.lam_inv);
    seat(s.sign, rows_.sign);
    seat(s.sw, rows_.sw);
    offset += m;
  }
  rows_.size = offset;
}

void RiccatiIpm::residuals(const OcpQp& qp, const OcpQpSolution& sol) {
  const int n = dims_.horizon, nx = dims_.nx;
  const double rho = qp.soft_penalty;
  residual_ = dual_residual_ = equality_residual_ = inequality_residual_ = 0.0;
  dual_scale_ = 1.0;
  double comp = 0.0;
  for (int k = 0; k <= n; ++k) {
    Stage& s = st_[k];
    const VectorXd& z = sol.z[k];
    (this->*stage_residuals_)(qp, sol, k);
    if (k < n) equality_residual_ = std::max(equality_residual_, s.r_dyn.lpNorm<Eigen::Infinity>());
    if (k > 0) s.r_z.head(nx) -= sol.pi[k];
    dual_scale_ = std::max(dual_scale_, qp.h[k].lpNorm<Eigen::Infinity>());
    s.wg.setZero();  // here: sum of sigma * lambda per G row
    general_rows(qp, k, z);
    const int m = static_cast<int>(s.rows.size()), nb = s.n_bounds, nh = s.n_hard, ns = m - nh;
    for (int i = 0; i < nb; ++i) {
      const Row& r = s.rows[i];
      s.r_z(r.idx) -= r.sign * s.lam(i);
      s.c(i) = r.sign * (z(r.idx) - r.beta);
    }
    for (int i = nb; i < m; ++i) {
      const Row& r = s.rows[i];
      s.wg(r.idx) += r.sign * s.lam(i);
      s.c(i) = r.sign * (s.gv(r.idx) - r.beta);
    }
    if (ns > 0) {
      s.r_s.segment(nh, ns) = rho - s.lam.segment(nh, ns).array() - s.nu.segment(nh, ns).array();
      dual_residual_ = std::max(dual_residual_, s.r_s.segment(nh, ns).lpNorm<Eigen::Infinity>());
      dual_scale_ = std::max(dual_scale_, rho);
      comp += s.s.segment(nh, ns).dot(s.nu.segment(nh, ns));
    }
    if (dims_.ng[k] > 0) g_transpose_subtract(qp, k, s.wg, s.r_z);
    const int first = k == 0 ? nx : 0;  // stationarity in x_0 is not asked for: x_0 is fixed
    dual_residual_ = std::max(dual_residual_, s.r_z.tail(s.r_z.size() - first).lpNorm<Eigen::Infinity>());
  }
  const int rows = rows_.size;
  rows_.r_t.head(rows) = rows_.c.head(rows) - rows_.t.head(rows);
  for_soft_rows([](Stage& s, int nh, int ns) { s.r_t.segment(nh, ns) += s.s.segment(nh, ns); });
  if (rows > 0) {
    inequality_residual_ = rows_.r_t.head(rows).lpNorm<Eigen::Infinity>();
    comp += rows_.t.head(rows).dot(rows_.lam.head(rows));
  }
  mu_ = num_comp_ > 0 ? comp / num_comp_ : 0.0;
  residual_ = std::max(equality_residual_, inequality_residual_);
}

// The residuals after a step alpha along a Newton direction of the true system: the stationarity, the
// dynamics, the rows' and the soft rows' residuals are linear in the iterate and the direction zeroes them,
// so each is (1 - alpha) times what it was; only the complementarity is computed again (one product a row).
// It saves residuals() in all but the first iteration; a solve that looks converged is checked by residuals()
// before it is taken as converged (rounding, which the prediction does not see, can leave it short).
void RiccatiIpm::scale_residuals(double factor) {
  const int n = dims_.horizon, rows = rows_.size;
  double comp = 0.0;
  for (int k = 0; k <= n; ++k) {
    Stage& s = st_[k];
    s.r_z *= factor;
    if (k < n) s.r_dyn *= factor;
    if (const int nh = s.n_hard, ns = static_cast<int>(s.rows.size()) - nh; ns > 0) {
      s.r_s.segment(nh, ns) *= factor;
      comp += s.s.segment(nh, ns).dot(s.nu.segment(nh, ns));
    }
  }
  if (rows > 0) {
    rows_.r_t.head(rows) *= factor;
    comp += rows_.t.head(rows).dot(rows_.lam.head(rows));
  }
  for (double* r : {&residual_, &dual_residual_, &equality_residual_, &inequality_residual_}) *r *= factor;
  mu_ = num_comp_ > 0 ? comp / num_comp_ : 0.0;
}

// r_z = H z + h + A' pi + B' pi (the rows' and pi_k's parts are the caller's) and r_dyn = A x + B u + b - x+
template <int NX, int NU>
void RiccatiIpm::stage_residuals(const OcpQp& qp, const OcpQpSolution& sol, int k) {
  constexpr int NZ = sum_of(NX, NU);
  const int nx = dims_.nx, nu = dims_.nu;
  Stage& s = st_[k];
  if (k == dims_.horizon) {
    view<NX>(s.r_z).noalias() = view<NX, NX>(qp.H[k]) * view<NX>(sol.z[k]);
    view<NX>(s.r_z) += view<NX>(qp.h[k]);
    return;
  }
  const auto z = view<NZ>(sol.z[k]);
  auto r_z = view<NZ>(s.r_z);
  r_z.noalias() = view<NZ, NZ>(qp.H[k]) * z;
  r_z += view<NZ>(qp.h[k]);
  const auto A = view<NX, NX>(qp.A[k]);
  const auto B = view<NX, NU>(qp.B[k]);
  const auto pi = view<NX>(sol.pi[k + 1]);
  add_transpose_times_vector(A, s.a_pattern, pi, head<NX>(r_z, nx));
  add_transpose_times_vector(B, s.b_pattern, pi, tail<NU>(r_z, nu));
  auto r_dyn = view<NX>(s.r_dyn);
  r_dyn = view<NX>(qp.b[k]) - head<NX>(sol.z[k + 1], nx);
  add_times_vector(A, s.a_pattern, head<NX>(z, nx), r_dyn);
  add_times_vector(B, s.b_pattern, tail<NU>(z, nu), r_dyn);
}

// Ht = H + the rows' weights: a bound's on its diagonal entry, the general rows' G' W G
template <int NX, int NU>
void RiccatiIpm::stage_hessian(const OcpQp& qp, int k) {
  Stage& s = st_[k];
  if (k == dims_.horizon) view<NX, NX>(s.Ht) = view<NX, NX>(qp.H[k]);
  else view<sum_of(NX, NU), sum_of(NX, NU)>(s.Ht) = view<sum_of(NX, NU), sum_of(NX, NU)>(qp.H[k]);
  s.wg.setZero();
  const int m = static_cast<int>(s.rows.size()), nb = s.n_bounds;
  for (int i = 0; i < nb; ++i) s.Ht(s.rows[i].idx, s.rows[i].idx) += s.w(i);
  for (int i = nb; i < m; ++i) s.wg(s.rows[i].idx) += s.w(i);
  if (dims_.ng[k] > 0) add_g_gram(qp, k, s.wg, s.Ht);
}

bool RiccatiIpm::factorize(const OcpQp& qp) {
  const int n = dims_.horizon, rows = rows_.size;
  double scale = 1.0;
  // 1 / lambda and w = lambda / t from one division a row, 1 / (t lambda) (a division costs as much as ten
  // products: the two this takes the place of were a third of the factorization's own time)
  {
    auto t = rows_.t.head(rows).array(), lam = rows_.lam.head(rows).array();
    auto lam_inv = rows_.lam_inv.head(rows).array(), w = rows_.w.head(rows).array();
    w = (t * lam).inverse();  // here: 1 / (t lambda)
    lam_inv = t * w;
    w *= lam * lam;
  }
  // a soft row: w = 1 / (t / lambda + s / nu)
  for_soft_rows([](Stage& s, int nh, int ns) {
    s.nu_inv.segment(nh, ns) = s.nu.segment(nh, ns).cwiseInverse();
    s.w.segment(nh, ns) = (s.t.segment(nh, ns).cwiseProduct(s.lam_inv.segment(nh, ns)) + s.s.segment(nh, ns).cwiseProduct(s.nu_inv.segment(nh, ns))).cwiseInverse();
  });
  rows_.sw.head(rows) = rows_.sign.head(rows).cwiseProduct(rows_.w.head(rows));
  for (int k = 0; k <= n; ++k) (this->*stage_hessian_)(qp, k);
  // An indefinite Hessian (the SQP's exact one) can leave R + B'PB indefinite: then the Newton system is
  // solved with H + delta I, delta grown tenfold until the recursion succeeds (Ipopt's inertia correction).
  // The residuals keep the true H, so the iterates still go to the true QP's solution where it is convex
  // on its free directions; where it is not, the iterations fail to converge and the caller convexifies.
  double delta = 0.0;
  for (int attempt = 0; attempt < 12; ++attempt) {
    if ((this->*riccati_)(qp, delta)) {
      exact_newton_ = delta == 0.0;
      return true;
    }
    if (delta == 0.0)
      for (int k = 0; k <= n; ++k) scale = std::max(scale, qp.H[k].diagonal().cwiseAbs().maxCoeff());
    delta = delta == 0.0 ? 1e-8 * scale : 10.0 * delta;
  }
  return false;
}

bool RiccatiIpm::block_structured(const OcpQp& qp) const {
  if (block_start_.empty() || !settings_.sparse_rows) return false;
  const int n = dims_.horizon, nx = dims_.nx;
  const std::vector<int>& block_of = block_of_;
  // the recursion keeps P in block form from the terminal stage back while its rank (nu a stage) is at most
  // max_rank_: only those stages' data need the structure (stage k's P from stage k + 1's)
  const int block_stages = max_rank_ / std::max(dims_.nu, 1) + 1;
  for (int k = std::max(0, n - block_stages); k <= n; ++k) {
    for (int j = 0; j < nx; ++j)
      for (int i = 0; i < nx; ++i)
        if (block_of[i] != block_of[j] && (qp.H[k](i, j) != 0.0 || (k < n && qp.A[k](i, j) != 0.0))) return false;
    const Stage& s = st_[k];
    if (dims_.ng[k] == 0) continue;
    if (!s.g_pattern.by_rows) return false;
    for (int r = 0; r < dims_.ng[k]; ++r) {
      int block = -1;
      for (int a = s.g_pattern.start[r]; a < s.g_pattern.start[r + 1]; ++a) {
        const int c = s.g_pattern.col[a];
        if (c >= nx) continue;
        if (block >= 0 && block_of[c] != block) return false;
        block = block_of[c];
      }
    }
  }
  return true;
}

void RiccatiIpm::apply_p(const Stage& s, const Eigen::Ref<const VectorXd>& v, Eigen::Ref<VectorXd> out) const {
  if (!s.low_rank) {
    out.noalias() += s.P * v;
    return;
  }
  for (std::size_t b = 0; b + 1 < block_start_.size(); ++b) {
    const int o = block_start_[b], w = block_start_[b + 1] - o;
    out.segment(o, w).noalias() += s.P.block(o, o, w, w) * v.segment(o, w);
  }
  if (s.rank == 0) return;
  const int r = s.rank;
  // U (M (U' v)), through scratch of the solver's (no allocation)
  rank_scratch_a_.head(r).noalias() = s.U.leftCols(r).transpose() * v;
  rank_scratch_b_.head(r).noalias() = s.M.topLeftCorner(r, r) * rank_scratch_a_.head(r);
  out.noalias() += s.U.leftCols(r) * rank_scratch_b_.head(r);
}

// P_{k+1} = D + U M U' (D block diagonal): Sbar = S + B'D A + (B'U) M (A'U)', Rbar = R + B'D B + (B'U) M (B'U)',
// and P_k = Q + A'D A + (A'U) M (A'U)' - Sbar' Rbar^-1 Sbar, i.e. D_k = Q + A'D A (block diagonal), U_k =
// [A'U, Sbar'], M_k = diag(M, -Rbar^-1): the rank grows by nu per stage. Past max_rank_, P_k is made dense.
bool RiccatiIpm::riccati_stage_blocks(const OcpQp& qp, int k, double delta) {
  const int nx = dims_.nx, nu = dims_.nu;
  Stage& s = st_[k];
  const Stage& next = st_[k + 1];
  const MatrixXd& D = next.P;
  const int r = next.rank;
  s.Rbar = s.Ht.bottomRightCorner(nu, nu);
  s.Rbar.diagonal().array() += delta;
  s.St = s.Ht.bottomLeftCorner(nu, nx).transpose();
  if (k > 0) s.P.setZero();
  for (std::size_t b = 0; b + 1 < block_start_.size(); ++b) {
    const int o = block_start_[b], w = block_start_[b + 1] - o;
    auto DA = s.PA.block(o, o, w, w);
    DA.noalias() = D.block(o, o, w, w) * qp.A[k].block(o, o, w, w);
    s.St.middleRows(o, w).noalias() += DA.transpose() * qp.B[k].middleRows(o, w);
    s.PB.middleRows(o, w).noalias() = D.block(o, o, w, w) * qp.B[k].middleRows(o, w);
    s.Rbar.noalias() += qp.B[k].middleRows(o, w).transpose() * s.PB.middleRows(o, w);
    if (k > 0) {
      s.P.block(o, o, w, w) = s.Ht.block(o, o, w, w);
      s.P.block(o, o, w, w).noalias() += qp.A[k].block(o, o, w, w).transpose() * DA;
    }
    if (r > 0) s.V.block(o, 0, w, r).noalias() = qp.A[k].block(o, o, w, w).transpose() * next.U.block(o, 0, w, r);
  }
  if (r > 0) {
    s.BU.leftCols(r).noalias() = qp.B[k].transpose() * next.U.leftCols(r);
    s.BUM.leftCols(r).noalias() = s.BU.leftCols(r) * next.M.topLeftCorner(r, r);
    s.St.noalias() += s.V.leftCols(r) * s.BUM.leftCols(r).transpose();
    s.Rbar.noalias() += s.BUM.leftCols(r) * s.BU.leftCols(r).transpose();
  }
  if (!factor_rbar<Eigen::Dynamic>(s.Rbar, s.L, s.L_inv_diag)) return false;
  s.Kt = -s.St;
  ldlt_solve_transposed_in_place(s.L, s.L_inv_diag, s.Kt);
  if (k == 0) return true;
  s.P.diagonal().array() += delta;
  const int rank = r + nu;
  if (rank <= max_rank_) {
    s.low_rank = true;
    s.rank = rank;
    s.U.leftCols(r) = s.V.leftCols(r);
    s.U.middleCols(r, nu) = s.St;
    s.M.topLeftCorner(rank, rank).setZero();
    s.M.topLeftCorner(r, r) = next.M.topLeftCorner(r, r);
    s.Rinv.setIdentity();
    ldlt_solve_in_place(s.L, s.L_inv_diag, s.Rinv);
    s.M.block(r, r, nu, nu) = -s.Rinv;
    return true;
  }
  // dense from here: P = D + (A'U) M (A'U)' + Sbar' K
  s.low_rank = false;
  s.rank = 0;
  if (r > 0) {
    s.U.leftCols(r).noalias() = s.V.leftCols(r) * next.M.topLeftCorner(r, r);
    s.P.noalias() += s.U.leftCols(r) * s.V.leftCols(r).transpose();
  }
  s.P.noalias() += s.St * s.Kt.transpose();
  make_symmetric(s.P);
  return true;
}

template <int NX, int NU>
bool RiccatiIpm::riccati(const OcpQp& qp, double delta) {
  const int n = dims_.horizon, nx = dims_.nx, nu = dims_.nu;
  st_[n].P = st_[n].Ht;
  st_[n].P.diagonal().array() += delta;
  st_[n].low_rank = blocks_;  // block diagonal (checked), rank 0
  st_[n].rank = 0;
  for (int k = n - 1; k >= 0; --k) {
    Stage& s = st_[k];
    if (st_[k + 1].low_rank) {
      if (!riccati_stage_blocks(qp, k, delta)) return false;
      continue;
    }
    s.low_rank = false;
    s.rank = 0;
    const auto P = view<NX, NX>(st_[k + 1].P);
    const auto A = view<NX, NX>(qp.A[k]);
    const auto B = view<NX, NU>(qp.B[k]);
    const auto PA = view<NX, NX>(s.PA);
    const auto PB = view<NX, NU>(s.PB);
    auto Rbar = view<NU, NU>(s.Rbar);
    auto St = view<NX, NU>(s.St);
    times(P, A, s.a_pattern, view<NX, NX>(s.PA));
    times(P, B, s.b_pattern, view<NX, NU>(s.PB));
    Rbar = s.Ht.template bottomRightCorner<NU, NU>(nu, nu);
    Rbar.diagonal().array() += delta;
    add_transpose_times(B, s.b_pattern, PB, Rbar);
    St = s.Ht.template bottomLeftCorner<NU, NX>(nu, nx).transpose();
    add_transpose_times(A, s.a_pattern, PB, St);  // A'P B
    if (!factor_rbar<NU>(s.Rbar, s.L, s.L_inv_diag)) return false;
    auto Kt = view<NX, NU>(s.Kt);
    Kt = -St;
    ldlt_solve_transposed_in_place(view<NU, NU>(s.L), view<NU>(s.L_inv_diag), Kt);
    if (k > 0) {
      auto Pk = view<NX, NX>(s.P);
      Pk = s.Ht.template topLeftCorner<NX, NX>(nx, nx);
      Pk.diagonal().array() += delta;
      // P = Q + A'P A + Sbar' K, symmetric: the lower triangle, mirrored
      add_lower_transpose_times(A, s.a_pattern, PA, Pk);
      add_product_transposed(St, Kt, Pk);
      mirror_lower(Pk);
    }
  }
  return true;
}

void RiccatiIpm::newton_direction(const OcpQp& qp) {
  const int n = dims_.horizon, rows = rows_.size;
  rows_.rhs.head(rows) = -rows_.r_t.head(rows) - rows_.r_lt.head(rows).cwiseProduct(rows_.lam_inv.head(rows));
  for_soft_rows([](Stage& s, int nh, int ns) {
    s.rhs.segment(nh, ns).array() += (s.r_ns.segment(nh, ns).array() + s.s.segment(nh, ns).array() * s.r_s.segment(nh, ns).array()) *
                                     s.nu_inv.segment(nh, ns).array();
  });
  for (int k = 0; k <= n; ++k) {
    Stage& s = st_[k];
    s.q = s.r_z;
    s.wg.setZero();  // here: sum of sigma * w * rhs per G row
    const int m = static_cast<int>(s.rows.size()), nb = s.n_bounds;
    for (int i = 0; i < nb; ++i) s.q(s.rows[i].idx) -= s.sw(i) * s.rhs(i);
    for (int i = nb; i < m; ++i) s.wg(s.rows[i].idx) += s.sw(i) * s.rhs(i);
    if (dims_.ng[k] > 0) g_transpose_subtract(qp, k, s.wg, s.q);
  }
  (this->*stage_passes_)(qp);
  // the eliminated rows
  for (int k = 0; k <= n; ++k) {
    Stage& s = st_[k];
    if (dims_.ng[k] > 0) g_times(qp, k, s.dz, s.gz);
    const int m = static_cast<int>(s.rows.size()), nb = s.n_bounds;
    for (int i = 0; i < nb; ++i) s.dlam(i) = s.dz(s.rows[i].idx);  // first the row's variable or G row along dz
    for (int i = nb; i < m; ++i) s.dlam(i) = s.gz(s.rows[i].idx);
  }
  rows_.dlam.head(rows) = rows_.w.head(rows).cwiseProduct(rows_.rhs.head(rows) - rows_.sign.head(rows).cwiseProduct(rows_.dlam.head(rows)));
  rows_.dt.head(rows) = (-rows_.r_lt.head(rows) - rows_.t.head(rows).cwiseProduct(rows_.dlam.head(rows))).cwiseProduct(rows_.lam_inv.head(rows));
  for_soft_rows([](Stage& s, int nh, int ns) {
    const auto seg = [nh, ns](auto& v) { return v.segment(nh, ns).array(); };
    seg(s.ds) = (-seg(s.r_ns) - seg(s.s) * seg(s.r_s) + seg(s.s) * seg(s.dlam)) * seg(s.nu_inv);
    seg(s.dnu) = seg(s.r_s) - seg(s.dlam);
  });
}

// The Newton direction's passes over the stages: backward on the vectors (the Riccati's feedforward), then
// forward from dx_0 = 0
template <int NX, int NU>
void RiccatiIpm::stage_passes(const OcpQp& qp) {
  const int n = dims_.horizon, nx = dims_.nx, nu = dims_.nu;
  st_[n].p = st_[n].q;
  for (int k = n - 1; k >= 0; --k) {
    Stage& s = st_[k];
    const Stage& next = st_[k + 1];
    const auto A = view<NX, NX>(qp.A[k]);
    const auto B = view<NX, NU>(qp.B[k]);
    auto v = view<NX>(s.v);
    v = view<NX>(next.p);
    if (next.low_rank) apply_p(next, s.r_dyn, s.v);
    else v.noalias() += view<NX, NX>(next.P) * view<NX>(s.r_dyn);
    // g = q_u + B'v, kff = -Rbar^-1 g, and p = q_x + A'v + Sbar' kff = q_x + A'v + K' g: p from g, not from
    // kff, so the solve for kff is off the chain from stage to stage (its latency was the backward pass's)
    auto kff = view<NU>(s.kff);
    kff = tail<NU>(s.q, nu);
    add_transpose_times_vector(B, s.b_pattern, v, kff);
    if (k > 0) {
      auto p = view<NX>(s.p);
      p = head<NX>(s.q, nx);
      add_transpose_times_vector(A, s.a_pattern, v, p);
      p.noalias() += view<NX, NU>(s.Kt) * kff;
    }
    ldlt_solve_in_place(view<NU, NU>(s.L), view<NU>(s.L_inv_diag), kff);
    kff = -kff;
  }
  st_[0].dz.head(nx).setZero();
  for (int k = 0; k < n; ++k) {
    Stage& s = st_[k];
    Stage& next = st_[k + 1];
    const auto A = view<NX, NX>(qp.A[k]);
    const auto B = view<NX, NU>(qp.B[k]);
    const auto dx = head<NX>(s.dz, nx);
    auto du = tail<NU>(s.dz, nu);
    du = view<NU>(s.kff);
    du.noalias() += view<NX, NU>(s.Kt).transpose() * dx;
    auto next_dx = head<NX>(next.dz, nx);
    next_dx = view<NX>(s.r_dyn);
    add_times_vector(A, s.a_pattern, dx, next_dx);
    add_times_vector(B, s.b_pattern, du, next_dx);
    next.dpi = next.p;
    if (next.low_rank) apply_p(next, next.dz.head(nx), next.dpi);
    else view<NX>(next.dpi).noalias() += view<NX, NX>(next.P) * next_dx;
  }
}

namespace {

// A register of doubles (GCC's vector extension), for the step scan's pass over every row: four with AVX (the
// x86-64-v3 build), else two (SSE2, NEON: a wider vector, which the compiler splits there, made the baseline
// build's 5.2.2 follower step 1.7x slower).
// Passed only by reference (a vector by value can have another ABI with AVX than without).
#if defined(__AVX__)
constexpr int kLanes = 4;
#else
constexpr int kLanes = 2;
#endif
using Lanes = double __attribute__((vector_size(kLanes * sizeof(double))));

// The pair that blocks a step: the least value / -step over the pairs whose step is below zero. Candidates
// are compared by cross products (value * den < num * -step, the dens at least 0) so that only the winner
// is divided; a pair whose step is not below zero is no candidate (its -step taken as 0, never less than a
// bound's num * 0).
struct Blocker {
  double num = 1.0, den = 0.0;  // the least ratio so far (den 0: none)
  long code = -1;               // whose (scan_step's numbering)
  bool consider(double value, double step, long who) {  // true: it is the least so far
    const double down = step < 0 ? -step : 0.0;
    if (!(value * den < num * down)) return false;
    num = value, den = down, code = who;
    return true;
  }
};

}  // namespace

// mean0 and mean1 are the caller's: the mean complementarity at the iterate, and its slope along a Newton
// direction, which the Newton equations fix (t dlambda + lambda dt = -r_lt each row); only the step's own
// products dt dlambda, and the step to the boundary, take a pass over the rows. The pass over the row arrays
// runs a register of rows at a time, without a branch, in independent chains of compares (the scalar scan,
// one pair after the other, ran at the latency of its one chain): each lane keeps its own least ratio, the
// lanes' then compared. A pair is numbered 2 row + (0: t, 1: lambda), a soft row's pair after them.
RiccatiIpm::StepScan RiccatiIpm::scan_step(double mean0, double mean1) const {
  StepScan scan;
  const RowArrays& r = rows_;
  constexpr int kGroup = 2 * kLanes;  // rows a pass of the loop takes
  const int rows = r.size, whole = rows - rows % kGroup;
  const double *t = r.t.data(), *dt = r.dt.data(), *lam = r.lam.data(), *dlam = r.dlam.data();
  const Lanes zero = {}, one = zero + 1.0;
  // four independent chains of least ratios (t's and lambda's pairs of the group's two halves): a chain's
  // compare and blend wait on its last one, so one chain alone ran at its latency
  struct Chain {
    Lanes num, den, code;
  };
  Chain chains[4];
  for (Chain& c : chains) c = {one, zero, zero - 1.0};
  Lanes c2_lanes = zero;
  Lanes first_code;  // the t pairs' numbers of the group's first half (lambda's: one more)
  for (int lane = 0; lane < kLanes; ++lane) first_code[lane] = 2.0 * lane;
  auto take = [&zero](Chain& c, const Lanes& value, const Lanes& step, const Lanes& code) {
    const Lanes down = step < zero ? -step : zero;
    const auto better = value * c.den < c.num * down;
    c.num = better ? value : c.num;
    c.den = better ? down : c.den;
    c.code = better ? code : c.code;
  };
  for (int i = 0; i < whole; i += kGroup, first_code += 2.0 * kGroup) {
    for (int half = 0; half < 2; ++half) {
      const int o = i + kLanes * half;
      Lanes tv, dtv, lv, dlv;
      std::memcpy(&tv, t + o, sizeof tv);
      std::memcpy(&dtv, dt + o, sizeof dtv);
      std::memcpy(&lv, lam + o, sizeof lv);
      std::memcpy(&dlv, dlam + o, sizeof dlv);
      const Lanes code = half == 0 ? first_code : first_code + 2.0 * kLanes;
      take(chains[2 * half], tv, dtv, code);
      take(chains[2 * half + 1], lv, dlv, code + one);
      c2_lanes += dtv * dlv;
    }
  }
  Blocker best;
  for (const Chain& c : chains)
    for (int lane = 0; lane < kLanes; ++lane) best.consider(c.num[lane], -c.den[lane], static_cast<long>(c.code[lane]));
  double c2 = 0.0;
  for (int lane = 0; lane < kLanes; ++lane) c2 += c2_lanes[lane];
  for (int i = whole; i < rows; ++i) {
    best.consider(t[i], dt[i], 2L * i);
    best.consider(lam[i], dlam[i], 2L * i + 1);
    c2 += dt[i] * dlam[i];
  }
  const Stage* soft_stage = nullptr;  // the soft row's stage where one blocks
  for (const Stage& s : st_)
    for (int i = s.n_hard, m = static_cast<int>(s.rows.size()); i < m; ++i) {
      if (best.consider(s.s(i), s.ds(i), 2L * rows + 2L * i)) soft_stage = &s;
      if (best.consider(s.nu(i), s.dnu(i), 2L * rows + 2L * i + 1)) soft_stage = &s;
      c2 += s.ds(i) * s.dnu(i);
    }
  if (best.den > 0.0) {
    scan.to_boundary = best.num / best.den;
    const long c = best.code;
    if (c < 2L * rows) {
      const int i = static_cast<int>(c / 2);
      scan.blocking = c % 2 == 0 ? Blocking{t[i], dt[i], lam[i], dlam[i]} : Blocking{lam[i], dlam[i], t[i], dt[i]};
    } else {
      const int i = static_cast<int>((c - 2L * rows) / 2);
      const Stage& s = *soft_stage;
      scan.blocking = c % 2 == 0 ? Blocking{s.s(i), s.ds(i), s.nu(i), s.dnu(i)} : Blocking{s.nu(i), s.dnu(i), s.s(i), s.ds(i)};
    }
  }
  const double n = num_comp_ > 0 ? static_cast<double>(num_comp_) : 1.0;
  scan.mean0 = mean0, scan.mean1 = mean1, scan.mean2 = c2 / n;
  return scan;
}

double RiccatiIpm::least_complementarity_at(double alpha) const {
  double least = kInf;
  const RowArrays& r = rows_;
  if (r.size > 0)  // Eigen's reduction: packets and partial minima, not one chain of dependent minima
    least = ((r.t.head(r.size) + alpha * r.dt.head(r.size)).array() * (r.lam.head(r.size) + alpha * r.dlam.head(r.size)).array()).minCoeff();
  for (const Stage& s : st_)
    for (int i = s.n_hard, m = static_cast<int>(s.rows.size()); i < m; ++i)
      least = std::min(least, (s.s(i) + alpha * s.ds(i)) * (s.nu(i) + alpha * s.dnu(i)));
  return least;
}

// The step along the corrected direction. The fixed fraction: tau times the step to the boundary, which
// cuts the residuals by 1 - tau an iteration at best (linear convergence; 200x at tau = 0.995). Mehrotra's
// heuristic (Mehrotra 1992, as in Gertz and Wright's OOQP), once the direction goes nearly all the way
// (kMehrotraFrom of it before the boundary): as far as leaves the pair that blocks the step at (1 - tau)
// times the complementarity the whole step would give on average (not below a tenth of the tolerance), so the
// last iterations converge superlinearly; but no pair left below kNeighbourhood times the mean (the step
// halved towards tau times the step to the boundary until none is: a pair pushed to the boundary alone
// makes the Newton systems ill-conditioned, and the dual residual then grows instead of shrinking). The
// neighbourhood is above the 1 - tau the heuristic leaves its blocking pair at, so it mostly takes a step
// between the two; below it (1e-3) the QPs take 3-10 % fewer iterations but ill-conditioned ones stall
// elsewhere (docs/ocp.md).
double RiccatiIpm::step_length(QpStepRule rule, const StepScan& scan) const {
  constexpr double kMehrotraFrom = 0.9, kNeighbourhood = 1e-2;
  constexpr int kHalvings = 4;
  const double tau = settings_.fraction_to_boundary;
  const double to_boundary = scan.to_boundary;
  if (rule == QpStepRule::fraction_to_boundary) return std::min(1.0, tau * to_boundary);
  if (!std::isfinite(to_boundary)) return 1.0;  // no row limits the step
  const Blocking& b = scan.blocking;
  const double a_max = std::min(1.0, to_boundary), fixed = tau * a_max;
  if (a_max < kMehrotraFrom) return fixed;
  const double mu_full = std::max((1.0 - tau) * scan.mean_at(a_max), 0.1 * settings_.tolerance);
  const double partner = b.partner + a_max * b.partner_step;
  double alpha = fixed;
  if (partner > 0) alpha = std::min(a_max, std::max(alpha, (mu_full / partner - b.value) / b.step));
  for (int i = 0; i < kHalvings && alpha > fixed; ++i, alpha = 0.5 * (alpha + fixed))
    if (least_complementarity_at(alpha) >= kNeighbourhood * scan.mean_at(alpha)) return alpha;
  return fixed;
}

// a cold interior start: slacks of the general rows at least 0.1 (soft rows take up what the start violates),
// of the bounds at least start_bound_slack; the hard rows on the central path (t lambda the same for each) or
// at lambda = 1
void RiccatiIpm::cold_start_row(Stage& s, std::size_t i, double c, double rho) const {
  if (s.rows[i].soft) {
    s.s(i) = std::max(0.1, 0.1 - c);
    s.t(i) = c + s.s(i);
    s.lam(i) = std::min(1.0, 0.5 * rho);
    s.nu(i) = std::max(rho - s.lam(i), 1e-3);
  } else {
    s.t(i) = std::max(c, s.rows[i].general ? 0.1 : settings_.start_bound_slack);
    s.lam(i) = settings_.start_complementarity > 0 ? settings_.start_complementarity / s.t(i) : 1.0;
  }
}

void RiccatiIpm::cold_start(const OcpQp& qp, OcpQpSolution& sol) {
  for (auto& p : sol.pi) p.setZero();
  for (int k = 0; k <= dims_.horizon; ++k) {
    Stage& s = st_[k];
    general_rows(qp, k, sol.z[k]);
    for (std::size_t i = 0; i < s.rows.size(); ++i) cold_start_row(s, i, row_value(k, s.rows[i], sol.z[k]), qp.soft_penalty);
  }
}

// The last solve's multipliers moved on a stage, each hard row's kept within warm_start_band of the cold
// start's central path (t lambda = start_complementarity, or 1): a row's slack is the cold start's, from the
// linearization, so a multiplier the last QP drove to 0 (an inactive row) or up (an active one) starts off the
// path by at most the band's factor. The soft rows start cold (their warm slacks and multipliers near rho
// stalled: docs/ocp.md). The dynamics' multipliers are the last ones moved on, refitted to the rows' after the
// first residuals (fit_dynamics_multipliers).
void RiccatiIpm::warm_start(const OcpQp& qp, OcpQpSolution& sol) {
  const int n = dims_.horizon;
  const double band = settings_.warm_start_band, centre = settings_.start_complementarity > 0 ? settings_.start_complementarity : 1.0;
  for (int k = 1; k < n; ++k) sol.pi[k] = sol.pi[k + 1];
  for (int k = 0; k <= n; ++k) {
    Stage& s = st_[k];
    const int from = std::min(k + 1, n);  // the stage this one was
    const std::vector<Row>& old = previous_rows_[from];
    general_rows(qp, k, sol.z[k]);
    std::size_t j = 0;  // both row lists are ordered alike (kind, then index, lower side first)
    for (std::size_t i = 0; i < s.rows.size(); ++i) {
      const Row& r = s.rows[i];
      const double c = row_value(k, r, sol.z[k]);
      cold_start_row(s, i, c, qp.soft_penalty);
      if (r.soft) continue;
      auto same = [&r](const Row& o) { return o.general == r.general && o.soft == r.soft && o.idx == r.idx && o.sign == r.sign; };
      std::size_t m = j;
      while (m < old.size() && !same(old[m])) ++m;
      if (m == old.size()) continue;  // a row the last QP lacked: cold
      j = m + 1;
      s.lam(i) = std::clamp(previous_lam_(previous_offset_[from] + static_cast<int>(m)), centre / (band * s.t(i)), band * centre / s.t(i));
    }
  }
}

// A warm start's dynamics multipliers, after its first residuals: pi + delta instead of the moved-on pi where
// that leaves the smaller stationarity residual, delta_k = r_x,k + A_k' delta_{k+1} from the terminal stage back
// (r the residuals of the moved-on pi): the pi that leaves none in the states at the start's z and row
// multipliers, its residual in the inputs r_u,k + B_k' delta_{k+1}. The rows' moved and clamped multipliers and
// the new linearization no longer fit the last pi; where A mixes the states strongly (a random QP) delta can
// grow stage to stage, hence the choice. The residuals are linear in pi: they are updated, not recomputed.
void RiccatiIpm::fit_dynamics_multipliers(const OcpQp& qp, OcpQpSolution& sol) {
  const int n = dims_.horizon, nx = dims_.nx, nu = dims_.nu;
  double moved = 0.0, fitted = 0.0, soft = 0.0;  // the stationarity residuals of the two, the soft rows' own
  for (int k = n; k >= 0; --k) {
    Stage& s = st_[k];
    const int first = k == 0 ? nx : 0;  // x_0 is fixed: no stationarity in it
    moved = std::max(moved, s.r_z.tail(s.r_z.size() - first).lpNorm<Eigen::Infinity>());
    if (const int nh = s.n_hard, ns = static_cast<int>(s.rows.size()) - nh; ns > 0)
      soft = std::max(soft, s.r_s.segment(nh, ns).lpNorm<Eigen::Infinity>());
    s.dz = s.r_z;  // here: the residual with pi + delta but for - delta_k
    if (k < n) {
      add_transpose_times_vector(qp.A[k], s.a_pattern, st_[k + 1].dpi, s.dz.head(nx));
      add_transpose_times_vector(qp.B[k], s.b_pattern, st_[k + 1].dpi, s.dz.tail(nu));
      fitted = std::max(fitted, s.dz.tail(nu).lpNorm<Eigen::Infinity>());
    }
    if (k > 0) s.dpi = s.dz.head(nx);  // delta_k
  }
  if (!(fitted < moved)) return;
  for (int k = 0; k <= n; ++k) {
    Stage& s = st_[k];
    s.r_z = s.dz;
    if (k > 0) {
      sol.pi[k] += s.dpi;
      s.r_z.head(nx).setZero();
    }
  }
  dual_residual_ = std::max(fitted, soft);
}

// Mehrotra's steps converge superlinearly but can drive a few pairs to the boundary faster than the
// linear algebra keeps up (a dual residual stalled at 1e-8); the fixed fraction to the boundary is slower and
// sturdier. A solve that fails with the first is made once more, from a cold start, with the second.
QpStatus RiccatiIpm::solve(const OcpQp& qp, OcpQpSolution& sol, QpStart start) {
  if (settings_.step_rule == QpStepRule::fraction_to_boundary) return solve_from(qp, sol, start, QpStepRule::fraction_to_boundary);
  for (int k = 0; k <= dims_.horizon; ++k) entry_z_[k] = sol.z[k];
  QpStatus status = solve_from(qp, sol, start, QpStepRule::mehrotra);
  if (status != QpStatus::solved) {
    const int first = sol.iterations, first_solves = sol.newton_solves;
    for (int k = 0; k <= dims_.horizon; ++k) sol.z[k] = entry_z_[k];
    status = solve_from(qp, sol, QpStart::cold, QpStepRule::fraction_to_boundary);
    sol.iterations += first;
    sol.newton_solves += first_solves;
  }
  return status;
}

// the iterate moved alpha along the last Newton direction (x_0 stays where it is: dx_0 = 0)
void RiccatiIpm::take_step(OcpQpSolution& sol, double alpha) {
  const int rows = rows_.size;
  for (int k = 0; k <= dims_.horizon; ++k) {
    Stage& s = st_[k];
    sol.z[k] += alpha * s.dz;
    if (k > 0) sol.pi[k] += alpha * s.dpi;
  }
  rows_.t.head(rows) += alpha * rows_.dt.head(rows);
  rows_.lam.head(rows) += alpha * rows_.dlam.head(rows);
  for_soft_rows([alpha](Stage& s, int nh, int ns) {
    s.s.segment(nh, ns) += alpha * s.ds.segment(nh, ns);
    s.nu.segment(nh, ns) += alpha * s.dnu.segment(nh, ns);
  });
}

QpStatus RiccatiIpm::solve_from(const OcpQp& qp, OcpQpSolution& sol, QpStart start, QpStepRule steps) {
  const int n = dims_.horizon, nx = dims_.nx;
  const bool warm = start == QpStart::previous_moved_on && has_previous_;
  if (warm) {
    for (int k = 0; k <= n; ++k) {
      Stage& s = st_[k];
      std::swap(previous_rows_[k], s.rows);
      previous_offset_[k] = s.offset;
    }
    previous_lam_.swap(rows_.lam);  // the views are seated on the new array by build_rows
  }
  has_previous_ = false;
  build_rows(qp);
  for (int k = 0; k <= n; ++k) {
    Stage& s = st_[k];
    if (k < n) {
      s.a_pattern.build(qp.A[k]);
      s.b_pattern.build(qp.B[k]);
    }
    s.g_width = static_cast<int>(qp.G[k].cols());
    while (s.g_width > 0 && qp.G[k].col(s.g_width - 1).isZero(0.0)) --s.g_width;
    s.g_pattern.build(qp.G[k], s.g_width, settings_.sparse_rows);
  }
  blocks_ = block_structured(qp);
  sol.z[0].head(nx) = qp.x_init;
  if (warm) warm_start(qp, sol);
  else cold_start(qp, sol);
  // a bound that is not a number (+-inf is no bound) fails the solve; so do other data that are not, through
  // the iterate they reach (below)
  const bool numbers = bounds_are_numbers_ && qp.x_init.allFinite();
  sol.status = numbers ? QpStatus::iteration_limit : QpStatus::numerical_failure;
  double best_error = kInf;
  int since_best = 0;
  bool residuals_fresh = false;  // the last residuals() was at the iterate returned
  double last_alpha = 0.0;          // the last step's length along an exact Newton direction (0: none)
  sol.newton_solves = 0;
  for (sol.iterations = 0; numbers && sol.iterations < settings_.max_iterations; ++sol.iterations) {
    const bool predicted = last_alpha > 0.0;
    if (predicted) scale_residuals(1.0 - last_alpha);
    else residuals(qp, sol);
    if (warm && sol.iterations == 0) fit_dynamics_multipliers(qp, sol);
    if (predicted && converged()) residuals(qp, sol);  // converged only as computed
    const double error = kkt_error();
    if (converged()) {
      sol.status = QpStatus::solved;
      residuals_fresh = true;
      break;
    }
    if (error < best_error) {
      best_error = error;
      since_best = 0;
      if (error <= settings_.acceptable_tolerance) save_best(sol);  // only such a best is ever restored
    } else if (++since_best >= settings_.stall_iterations) {
      break;  // rounding has the upper hand: take the best below
    }
    if (!factorize(qp) || !std::isfinite(residual_ + dual_residual_ + mu_)) {
      sol.status = QpStatus::numerical_failure;
      break;
    }
    // predictor (affine scaling)
    const int rows = rows_.size;
    rows_.r_lt.head(rows) = rows_.t.head(rows).cwiseProduct(rows_.lam.head(rows));
    for_soft_rows([](Stage& s, int nh, int ns) { s.r_ns.segment(nh, ns) = s.s.segment(nh, ns).cwiseProduct(s.nu.segment(nh, ns)); });
    newton_direction(qp);
    ++sol.newton_solves;
    const StepScan affine = scan_step(mu_, -mu_);  // the affine direction's r_lt is t lambda: slope -mu
    if (exact_newton_) {
      // the corrector saved where the affine direction's own step ends the solve: its residuals, (1 - alpha)
      // times these, and the mean complementarity it leaves within the tolerances (the last iteration of most
      // warm real-time QPs: a step of 0.9999 leaving a mean complementarity of 1e-12 to 1e-10). What ends the
      // solve is then checked on residuals computed, as after any predicted step.
      // (the whole step to the boundary first: the step rule's own search is only worth it where even that ends it)
      auto ends = [this, &affine](double a) {
        const double left = 1.0 - a;
        return residual_ * left <= settings_.primal_tolerance && dual_residual_ / dual_scale_ * left <= settings_.tolerance &&
               affine.mean_at(a) <= settings_.tolerance;
      };
      double a = std::min(1.0, affine.to_boundary);
      if (ends(a) && ends(a = step_length(steps, affine))) {
        take_step(sol, a);
        last_alpha = a;
        continue;
      }
    }
    const double mu_aff = affine.mean_at(std::min(1.0, affine.to_boundary));
    const double sigma = mu_ > 0 ? std::pow(std::clamp(mu_aff / mu_, 0.0, 1.0), 3) : 0.0;
    // corrector and centring on the same factorization
    const double target = sigma * mu_;
    rows_.r_lt.head(rows) = (rows_.t.head(rows).array() * rows_.lam.head(rows).array() + rows_.dt.head(rows).array() * rows_.dlam.head(rows).array()) - target;
    for_soft_rows([target](Stage& s, int nh, int ns) {
      s.r_ns.segment(nh, ns) = (s.s.segment(nh, ns).array() * s.nu.segment(nh, ns).array() + s.ds.segment(nh, ns).array() * s.dnu.segment(nh, ns).array()) - target;
    });
    newton_direction(qp);
    ++sol.newton_solves;
    // the corrected direction's r_lt is t lambda + dt dlambda (affine) - sigma mu
    const double alpha = step_length(steps, scan_step(mu_, -(mu_ + affine.mean2 - target)));
    last_alpha = exact_newton_ ? alpha : 0.0;
    take_step(sol, alpha);
  }
  if (sol.status != QpStatus::solved && best_error <= settings_.acceptable_tolerance) {
    restore_best(sol);
    sol.status = QpStatus::solved;
  }
  if (sol.status == QpStatus::solved)
    for (int k = 0; k <= n; ++k)
      if (!sol.z[k].allFinite() || (k > 0 && !sol.pi[k].allFinite())) sol.status = QpStatus::numerical_failure;
  has_previous_ = sol.status == QpStatus::solved;
  // the residuals of the returned iterate, each on its own
  if (!residuals_fresh) residuals(qp, sol);
  sol.residuals = {dual_residual_ / dual_scale_, equality_residual_, inequality_residual_, mu_};
  // multipliers of the general rows in the NLP's sign, and the slacks
  sol.max_slack = 0.0;
  for (int k = 0; k <= n; ++k) {
    const Stage& s = st_[k];
    sol.g_mult[k].setZero();
    for (std::size_t i = 0; i < s.rows.size(); ++i) {
      const Row& r = s.rows[i];
      if (r.general) sol.g_mult[k](r.idx) -= r.sign * s.lam(i);
      if (r.soft) sol.max_slack = std::max(sol.max_slack, s.s(i));
    }
  }
  return sol.status;
}

}  // namespace coop::ocp
