#pragma once
// A quadratic program with the stage structure of an optimal control problem (HPIPM's "OCP QP"), and a
// primal-dual interior-point solver for it whose cost grows linearly with the horizon: each Newton step is
// one Riccati recursion over the stages (docs/ocp.md, "The real-time solver").
//
//   minimize    sum_{k=0}^{N} ( 1/2 z_k' H_k z_k + h_k' z_k ) + rho * sum(slacks)   z_k = [x_k; u_k], z_N = x_N
//   subject to  x_{k+1} = A_k x_k + B_k u_k + b_k          k = 0 .. N-1
//               x_0 = x_init                                (fixed)
//               z_lo_k <= z_k <= z_hi_k                     (+-inf: no bound; ignored on x_0)
//               g_lo_k <= G_k z_k <= g_hi_k                 a soft row: each side relaxed by its own slack >= 0
//
// Each one-sided row i is written c_i = sigma_i (a_i' z_k - beta_i) + s_i >= 0 (s_i only on soft rows), with
// multiplier lambda_i >= 0; the Lagrangian is  f - sum lambda_i c_i + sum pi_{k+1}' (A x + B u + b - x_{k+1}).
// Mehrotra predictor-corrector; the rows are eliminated per stage (H + sum w_i a_i a_i'), leaving an
// equality-constrained QP solved by the Riccati recursion. Needs every H_k positive semi-definite and the
// Riccati blocks R + B' P B positive definite (the SQP regularizes its Hessian blocks so).
//
// Memory is allocated once, by the constructor; solve() allocates nothing.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <limits>
#include <string>
#include <vector>

namespace coop::ocp {

using Eigen::MatrixXd;
using Eigen::VectorXd;

struct OcpQpDims {
  int nx = 0, nu = 0, horizon = 0;
  std::vector<int> ng;  ///< general rows per stage, k = 0 .. N
  /// Optional: the state's blocks (sizes summing to nx; a team's object and agents). When every A_k and the
  /// state part of every H_k are block diagonal in them and every general row's state part lies in one block,
  /// the Riccati recursion keeps P = D + U M U' (D block diagonal, U of rank nu per stage to go) while the
  /// rank is small: the cost of a stage grows linearly with nx instead of with nx^2 (docs/ocp.md).
  std::vector<int> state_blocks;
};

/// The QP's data, sized by the dimensions; the caller fills it in place.
struct OcpQp {
  explicit OcpQp(const OcpQpDims& dims);
  OcpQpDims dims;
  std::vector<MatrixXd> H;      ///< nz_k square (nz_k = nx + nu, terminal nx); both triangles
  std::vector<VectorXd> h;      ///< nz_k
  std::vector<MatrixXd> A, B;   ///< k < N: nx x nx, nx x nu
  std::vector<VectorXd> b;      ///< k < N: nx
  std::vector<VectorXd> z_lo, z_hi;  ///< nz_k, +-inf where unbounded
  std::vector<MatrixXd> G;      ///< ng_k x nz_k
  std::vector<VectorXd> g_lo, g_hi;  ///< ng_k
  std::vector<std::vector<char>> soft;  ///< ng_k flags
  double soft_penalty = 1e3;    ///< rho, per unit of slack
  VectorXd x_init;              ///< nx
  int nz(int k) const { return k < dims.horizon ? dims.nx + dims.nu : dims.nx; }
};

enum class QpStepRule { fraction_to_boundary, mehrotra };

struct OcpQpSettings {
  int max_iterations = 60;
  double tolerance = 1e-10;  ///< on the mean complementarity and on the dual residuals relative to
                             ///< max(1, |h|_inf, rho)
  double primal_tolerance = 1e-10;  ///< on the primal residuals (inf-norm): the dynamics and the rows
  /// When rounding stalls the iterations short of `tolerance` (degenerate active rows: the eliminated weights
  /// reach 1e16), the best iterate is returned as solved if its error is below this.
  double acceptable_tolerance = 1e-8;
  int stall_iterations = 5;  ///< iterations without a better error that count as a stall
  double fraction_to_boundary = 0.995;
  /// How far each iteration steps (RiccatiIpm::step_length): `fraction_to_boundary` times the step to the
  /// boundary, or by Mehrotra's heuristic, superlinear at the end (the real-time iteration's QPs, 5.2.1's
  /// 5.3 -> 3.5 iterations; ocp::real_time_qp_settings(), docs/ocp.md), where a solve that fails is made once
  /// more with the fixed fraction.
  QpStepRule step_rule = QpStepRule::fraction_to_boundary;
  /// > 0: every hard row starts at t lambda = this (lambda = this / t, t the row's slack), on the central
  /// path; 0: lambda = 1 (docs/ocp.md: the iterations each takes)
  double start_complementarity = 0.0;
  /// A cold start's least slack of a bound (the general rows': 0.1), where the start is closer to it. 0.01 in
  /// the real-time iteration: its CNMPC QPs 15-30 % fewer iterations (docs/ocp.md).
  double start_bound_slack = 0.1;
  /// Use the general rows by their nonzeros when G is at most half full (a team's rows each touch one agent's
  /// joints and the input) or has a few rows: the weighted G' W G of every Newton step then costs sum of
  /// nnz_i^2 instead of ng nz^2. Off: always dense (the tests compare the two).
  bool sparse_rows = true;
  /// Run the stage kernels compiled for the problem's sizes where there is one (the kinematic and the dynamic
  /// agent, the two-agent teams: RiccatiIpm's constructor lists them). Off: the kernels sized at run time
  /// (the tests compare the two).
  bool fixed_size_kernels = true;
  /// A warm start's (QpStart::previous_moved_on) hard rows take the last solve's multipliers within this
  /// factor of the cold start's central path (t lambda in [c / band, c band], c = start_complementarity or 1):
  /// 100: the DNMPC agents' real-time QPs a third fewer iterations (5.2.2 5.3 -> 3.5; docs/ocp.md).
  double warm_start_band = 100.0;
};

enum class QpStatus { solved, iteration_limit, numerical_failure };
std::string to_string(QpStatus s);

/// Where a solve starts. `cold`: an interior point of its own (OcpQpSettings::start_complementarity);
/// `previous_moved_on`: the cold start's slacks with the last solved QP's row multipliers moved one stage
/// earlier (the real-time iteration's shift), each hard row's within OcpQpSettings::warm_start_band of the
/// central path, and the dynamics' multipliers that then leave no stationarity residual in the states; soft
/// rows and a row the last QP lacked cold (and all cold after a solve that was not solved).
enum class QpStart { cold, previous_moved_on };

/// The solution: primal z_k, dynamics multipliers pi_k (k = 1 .. N; pi_0 unused), and per stage the
/// multipliers of the general rows in the NLP's sign (upper side minus lower side: d(f)/d(g_hi)) and the
/// largest slack.
/// The KKT residuals of a QP iterate, each on its own (inf-norms): which one stalled when a solve fails.
struct QpResiduals {
  double stationarity = 0.0;     ///< of the Lagrangian, scaled by max(1, |h|, rho)
  double equality = 0.0;         ///< the dynamics x_{k+1} = A x_k + B u_k + b
  double inequality = 0.0;       ///< bounds and general rows (with their slacks)
  double complementarity = 0.0;  ///< the mean t lambda (+ s nu) of the rows: the barrier parameter
  std::string to_string() const;
};

struct OcpQpSolution {
  explicit OcpQpSolution(const OcpQpDims& dims);
  std::vector<VectorXd> z, pi, g_mult;
  QpResiduals residuals;  ///< at the returned iterate
  double max_slack = 0.0;
  QpStatus status = QpStatus::numerical_failure;
  int iterations = 0;
  /// Newton systems solved on the iterations' factorizations: two an iteration (the affine predictor, the
  /// corrector), one in an iteration whose affine step alone ends the solve
  int newton_solves = 0;
};

class RiccatiIpm {
 public:
  explicit RiccatiIpm(const OcpQpDims& dims, OcpQpSettings settings = {});
  /// Solves `qp` from `start`'s interior point; `sol.z` on entry is the primal start (x_0 is taken from
  /// x_init).
  QpStatus solve(const OcpQp& qp, OcpQpSolution& sol, QpStart start = QpStart::cold);

  // A dynamics block by its nonzeros when it is sparse (at most half full: the double integrators of the
  // dynamic DNMPC, the identities of the kinematic one), else used dense. Capacity reserved: no allocation.
  struct Entry {
    int row, col;
    double value;
  };
  struct Pattern {
    std::vector<Entry> entries;
    bool sparse = false;
    void build(const MatrixXd& m);
  };
  // The general rows G by row: row r's nonzeros are col/val[start[r] .. start[r+1]) (when by_rows: G at most
  // half full, or at most kFewRows rows, whose dense products cost more in their set-up than in their
  // arithmetic; capacity reserved: no allocation).
  static constexpr int kFewRows = 4;
  struct RowPattern {
    std::vector<int> start, col;
    std::vector<double> val;
    bool by_rows = false;
    void build(const MatrixXd& g, int width, bool allowed);
  };

 private:
  struct Row {
    int idx;        // variable index (bound) or G row (general)
    bool general;
    bool soft;
    double sign;    // +1: lower side, -1: upper side
    double beta;    // the bound
  };
  struct Stage {
    std::vector<Row> rows;  // the bounds, the hard general rows, the soft ones (capacity reserved: no allocation)
    int n_bounds = 0, n_hard = 0;  // rows [0, n_bounds) are bounds, [n_bounds, n_hard) hard general rows
    Pattern a_pattern, b_pattern;
    RowPattern g_pattern;
    int g_width = 0;  // G's columns after these are zero (the rows of the state only): the products skip them
    VectorXd gv;      // G z at the iterate
    // Per row: this stage's part of the solver's arrays over every stage's rows (RowArrays; re-seated by
    // build_rows), so that the passes over all rows are single loops, not one short loop a stage
    using RowVector = Eigen::Map<VectorXd>;
    RowVector t{nullptr, 0}, lam{nullptr, 0}, dt{nullptr, 0}, dlam{nullptr, 0}, w{nullptr, 0}, rhs{nullptr, 0}, r_t{nullptr, 0},
        r_lt{nullptr, 0}, c{nullptr, 0}, lam_inv{nullptr, 0}, sign{nullptr, 0}, sw{nullptr, 0};
    int offset = 0;  // of the first row in the arrays
    // the soft rows' slacks and multipliers, by the stage's row index (rows [n_hard, rows.size()))
    VectorXd s, nu, ds, dnu, r_s, r_ns;
    VectorXd nu_inv;  // 1 / nu at the factorization (the Newton directions multiply; 1 / lambda: lam_inv above)
    VectorXd r_z, q, dz, gz, wg;  // gz: G dz scratch; wg: per G row summed weight
    VectorXd r_dyn, dpi, p, v, kff;
    // Sbar and the feedback gain K = -Rbar^-1 Sbar kept transposed (St = Sbar', Kt = K': nx x nu), so that
    // the solve for K and the products with it run down contiguous columns
    MatrixXd Ht, WG, P, PA, PB, Rbar, St, Kt;
    // block form of P (blocks_): P = D + U M U' with D in P (its diagonal blocks; zero elsewhere), `rank`
    // columns of U; rank 0 and !low_rank: P is dense
    MatrixXd U, M, V, BU, BUM, Rinv;
    int rank = 0;
    bool low_rank = false;
    MatrixXd L;           // Rbar = L D L': L below the diagonal (unit), D on it; the upper triangle is work space
    VectorXd L_inv_diag;  // 1 / D
    VectorXd best_s, best_nu;
  };
  // every stage's rows in one array per quantity, stage after stage (Stage::offset); capacity for every row
  // a stage can have: no allocation per solve
  struct RowArrays {
    // sign: each row's Row::sign (+1 lower, -1 upper), for the passes over the arrays; sw = sign w (the
    // factorization's): what a Newton direction's elimination scatters
    VectorXd t, lam, dt, dlam, w, rhs, r_t, r_lt, c, lam_inv, sign, sw, best_t, best_lam;
    int size = 0;  // rows in this solve
  };
  RowArrays rows_;
  void seat_rows();  // the stages' views at their offsets
  // f(stage, n_hard, soft rows) for each stage with soft rows
  template <class F>
  void for_soft_rows(F&& f) {
    for (Stage& s : st_)
      if (const int ns = static_cast<int>(s.rows.size()) - s.n_hard; ns > 0) f(s, s.n_hard, ns);
  }
  void build_rows(const OcpQp& qp);
  void residuals(const OcpQp& qp, const OcpQpSolution& sol);
  void scale_residuals(double factor);  // after a step along an exact Newton direction (below)
  bool exact_newton_ = false;           // the last factorization is of the true system (no inertia correction)
  bool factorize(const OcpQp& qp);
  // The recursion on Ht + delta I, and the Newton direction's passes over the stages, compiled for the
  // stage sizes NX, NU (Eigen::Dynamic: any). The constructor picks the instance for its dimensions.
  template <int NX, int NU>
  bool riccati(const OcpQp& qp, double delta);
  template <int NX, int NU>
  void stage_passes(const OcpQp& qp);
  template <int NX, int NU>
  void stage_residuals(const OcpQp& qp, const OcpQpSolution& sol, int k);
  bool (RiccatiIpm::*riccati_)(const OcpQp&, double) = nullptr;
  void (RiccatiIpm::*stage_passes_)(const OcpQp&) = nullptr;
  void (RiccatiIpm::*stage_residuals_)(const OcpQp&, const OcpQpSolution&, int) = nullptr;
  template <int NX, int NU>
  void stage_hessian(const OcpQp& qp, int k);
  void (RiccatiIpm::*stage_hessian_)(const OcpQp&, int) = nullptr;
  bool riccati_stage_blocks(const OcpQp& qp, int k, double delta);  // stage k from P_{k+1} = D + U M U'
  void apply_p(const Stage& s, const Eigen::Ref<const VectorXd>& v, Eigen::Ref<VectorXd> out) const;  // out += P v
  bool block_structured(const OcpQp& qp) const;  // the stages the block recursion runs over have the blocks' structure
  void newton_direction(const OcpQp& qp);  // uses r_lt, r_ns of each stage
  struct Blocking {
    double value = 0, step = 0, partner = 0, partner_step = 0;  ///< the blocking variable, its pair's other
  };
  // One pass over the rows along the direction: the step to the boundary, the pair that blocks it, and the
  // mean complementarity at any step alpha, mean0 + alpha mean1 + alpha^2 mean2 (each pair's product is
  // quadratic in alpha; mean0 and mean1 known before the pass, scan_step)
  struct StepScan {
    double to_boundary = std::numeric_limits<double>::infinity();  ///< > 1 allowed: the caller clips
    Blocking blocking;
    double mean0 = 0, mean1 = 0, mean2 = 0;
    double mean_at(double alpha) const { return mean0 + alpha * (mean1 + alpha * mean2); }
  };
  StepScan scan_step(double mean0, double mean1) const;
  double least_complementarity_at(double alpha) const;
  double step_length(QpStepRule rule, const StepScan& scan) const;
  void take_step(OcpQpSolution& sol, double alpha);
  QpStatus solve_from(const OcpQp& qp, OcpQpSolution& sol, QpStart start, QpStepRule steps);
  bool bounds_are_numbers_ = true;     // none of the QP's bounds is NaN (build_rows)
  std::vector<VectorXd> entry_z_;      // the primal start, for a second solve
  double kkt_error() const { return std::max({residual_, dual_residual_ / dual_scale_, mu_}); }
  bool converged() const {
    return residual_ <= settings_.primal_tolerance && dual_residual_ / dual_scale_ <= settings_.tolerance && mu_ <= settings_.tolerance;
  }
  void save_best(const OcpQpSolution& sol);
  void restore_best(OcpQpSolution& sol);
  void general_rows(const OcpQp& qp, int k, const VectorXd& z);  // stage k's gv = G z
  // out = G v, out -= G' v, Ht += G' diag(w) G over stage k's general rows (by their pattern)
  void g_times(const OcpQp& qp, int k, const VectorXd& v, VectorXd& out) const;
  void g_transpose_subtract(const OcpQp& qp, int k, const VectorXd& v, VectorXd& out) const;
  void add_g_gram(const OcpQp& qp, int k, const VectorXd& w, MatrixXd& out);

 public:  // (named by the kernels' definitions in ocp_qp.cpp)
  // The three products for a dense G on a stage's first `width` variables, compiled for that width
  // (width = nx: rows on the states alone, as the coupling rows; nx + nu: on the inputs too). Empty (width
  // 0) where the stage sizes are known at run time only.
  struct DenseRowKernels {
    int width = 0;
    void (*times)(const MatrixXd& g, const VectorXd& v, VectorXd& out) = nullptr;
    void (*transpose_subtract)(const MatrixXd& g, const VectorXd& v, VectorXd& out) = nullptr;
    void (*add_gram)(const MatrixXd& g, const VectorXd& w, MatrixXd& out) = nullptr;
  };

 private:
  std::array<DenseRowKernels, 2> dense_rows_{};
  const DenseRowKernels* dense_row_kernels_for(int width) const;
  double row_value(int k, const Row& r, const VectorXd& z) const;  // c of a row at z (general rows: from gv)

  OcpQpDims dims_;
  OcpQpSettings settings_;
  std::vector<Stage> st_;
  double mu_ = 0.0, residual_ = 0.0, dual_residual_ = 0.0, dual_scale_ = 1.0;  // primal, dual (scaled by
                                                                              // max(1, |h|, rho)) residuals
  double equality_residual_ = 0.0, inequality_residual_ = 0.0;  // residual_ = the larger
  int num_comp_ = 0;
  std::vector<int> block_start_;  // dims_.state_blocks as offsets, nx at the end (empty: none)
  std::vector<int> block_of_;     // each state's block
  mutable VectorXd rank_scratch_a_, rank_scratch_b_;  // apply_p's U' v and M U' v
  bool blocks_ = false;           // this solve keeps P in block form
  int max_rank_ = 0;              // beyond this rank P is made dense
  std::vector<VectorXd> best_z_, best_pi_;
  // the last solve's rows and their multipliers (a warm start's source; swapped in, no copies)
  std::vector<std::vector<Row>> previous_rows_;
  VectorXd previous_lam_;            // by the previous solve's offsets
  std::vector<int> previous_offset_;
  bool has_previous_ = false;  // the last solve was solved
  void cold_start(const OcpQp& qp, OcpQpSolution& sol);
  void cold_start_row(Stage& s, std::size_t i, double c, double rho) const;  // row i at c = its value at z
  void warm_start(const OcpQp& qp, OcpQpSolution& sol);
  void fit_dynamics_multipliers(const OcpQp& qp, OcpQpSolution& sol);
};

}  // namespace coop::ocp
