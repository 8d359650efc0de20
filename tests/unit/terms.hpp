#pragma once
// The registry of differentiable terms: every function whose derivatives the OCP uses registers here, with
// the region where it is smooth, and tests/unit/test_terms.cpp checks every registered term's Jacobian and
// Hessian against central differences. A term registers itself in the file that defines it
// (COOP_REGISTER_TERM), so adding a term without a derivative check takes deliberate effort.
#include <Eigen/Core>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace coop::model {

class DifferentiableTerm {
 public:
  virtual ~DifferentiableTerm() = default;
  virtual std::string name() const = 0;
  virtual int input_dim() const = 0;
  virtual int output_dim() const = 0;
  /// f(x), output_dim entries; every entry must be written.
  virtual void value(const Eigen::VectorXd& x, Eigen::VectorXd& f) const = 0;
  /// df/dx, output_dim x input_dim; every entry must be written.
  virtual void jacobian(const Eigen::VectorXd& x, Eigen::MatrixXd& jac) const = 0;
  /// sum_c weights(c) d^2 f_c / dx^2, input_dim x input_dim; every entry must be written.
  virtual void hessian(const Eigen::VectorXd& x, const Eigen::VectorXd& weights, Eigen::MatrixXd& hess) const = 0;
  /// A random point of the region where the term is twice differentiable.
  virtual Eigen::VectorXd sample_input(std::mt19937& rng) const = 0;
};

using TermFactory = std::function<std::unique_ptr<DifferentiableTerm>()>;

class TermRegistry {
 public:
  /// Registers a term under a unique name; returns true (for static registration). Throws on a duplicate.
  static bool add(const std::string& name, TermFactory factory);
  static std::vector<std::string> names();
  static std::unique_ptr<DifferentiableTerm> make(const std::string& name);
};

}  // namespace coop::model

#define COOP_TERM_CONCAT_INNER(a, b) a##b
#define COOP_TERM_CONCAT(a, b) COOP_TERM_CONCAT_INNER(a, b)
/// Registers `factory` (a callable returning std::unique_ptr<DifferentiableTerm>) under `name`.
#define COOP_REGISTER_TERM(name, factory) \
  static const bool COOP_TERM_CONCAT(coop_term_registered_, __LINE__) = ::coop::model::TermRegistry::add(name, factory)
