// One derivative check over every registered term (terms.hpp): outputs fully written, Jacobian and
// Hessian against central differences at many random points.
#include <gtest/gtest.h>

#include <cctype>
#include <random>

#include "terms.hpp"

using coop::model::TermRegistry;

namespace {
constexpr int kSamples = 1000;
}

TEST(Terms, RegistryHoldsTheModelTerms) {
  const auto names = TermRegistry::names();
  for (const char* expected : {"agent.object_pose/3-link", "agent.arm_manipulability/3-link",
                               "geometry.object_obstacle_function/ellipsoid", "geometry.agent_agent_separation",
                               "geometry.agent_obstacle_separation", "control.object-obstacle", "control.arm-singularity",
                               "control.coupling", "control.agent-agent", "control.agent-obstacle"})
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  EXPECT_GE(names.size(), 18u);
}

class TermDerivatives : public ::testing::TestWithParam<std::string> {};

// one ctest per registered term (its name with every character gtest refuses as '_')
INSTANTIATE_TEST_SUITE_P(EveryTerm, TermDerivatives, ::testing::ValuesIn(TermRegistry::names()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string name = info.param;
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

TEST_P(TermDerivatives, MatchCentralDifferences) {
  {
    const std::string& name = GetParam();
    const auto term = TermRegistry::make(name);
    EXPECT_EQ(term->name(), name);
    const int n = term->input_dim(), m = term->output_dim();
    std::mt19937 rng(42);
    std::normal_distribution<double> normal;
    double worst_jac = 0.0, worst_hess = 0.0;
    for (int s = 0; s < kSamples; ++s) {
      const Eigen::VectorXd x = term->sample_input(rng);
      ASSERT_EQ(x.size(), n);
      Eigen::VectorXd f = Eigen::VectorXd::Constant(m, NAN);
      Eigen::MatrixXd jac = Eigen::MatrixXd::Constant(m, n, NAN);
      Eigen::VectorXd w(m);
      for (int i = 0; i < m; ++i) w(i) = normal(rng);
      Eigen::MatrixXd hess = Eigen::MatrixXd::Constant(n, n, NAN);
      term->value(x, f);
      term->jacobian(x, jac);
      term->hessian(x, w, hess);
      ASSERT_EQ(f.size(), m);
      ASSERT_EQ(jac.rows(), m);
      ASSERT_EQ(jac.cols(), n);
      ASSERT_EQ(hess.rows(), n);
      ASSERT_EQ(hess.cols(), n);
      ASSERT_TRUE(f.allFinite() && jac.allFinite() && hess.allFinite()) << "an output was left unset at sample " << s;
      EXPECT_LT((hess - hess.transpose()).cwiseAbs().maxCoeff(), 1e-10);
      for (int k = 0; k < n; ++k) {
        const double h = 1e-6 * std::max(1.0, std::abs(x(k)));
        Eigen::VectorXd xp = x, xm = x, fp(m), fm(m);
        xp(k) += h;
        xm(k) -= h;
        term->value(xp, fp);
        term->value(xm, fm);
        const Eigen::VectorXd jac_fd = (fp - fm) / (2 * h);
        const double scale_j = std::max(1.0, jac.col(k).cwiseAbs().maxCoeff());
        worst_jac = std::max(worst_jac, (jac_fd - jac.col(k)).cwiseAbs().maxCoeff() / scale_j);
        Eigen::MatrixXd jp(m, n), jm(m, n);
        term->jacobian(xp, jp);
        term->jacobian(xm, jm);
        const Eigen::VectorXd hess_fd = (jp - jm).transpose() * w / (2 * h);
        const double scale_h = std::max(1.0, hess.col(k).cwiseAbs().maxCoeff());
        worst_hess = std::max(worst_hess, (hess_fd - hess.col(k)).cwiseAbs().maxCoeff() / scale_h);
      }
    }
    EXPECT_LT(worst_jac, 1e-6);
    EXPECT_LT(worst_hess, 1e-6);
  }
}
