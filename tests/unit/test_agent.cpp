// AgentModel: the thesis' start poses, the Jacobian against central differences, the pseudo-inverse,
// singularities, and refusals of bad parameters.
#include <gtest/gtest.h>

#include <random>

#include "coop/core/error.hpp"
#include "coop/model/agent.hpp"
#include "coop/model/rotation.hpp"

using coop::model::AgentModel;
using coop::model::Grasp;
using coop::model::Pose5;
using Eigen::VectorXd;

namespace {

constexpr double kQuarter = M_PI / 4.0;

AgentModel agent(std::vector<double> links, double d, double roll_offset, Eigen::Vector3d t = Eigen::Vector3d::Zero()) {
  Grasp g;
  g.translation_m = t.isZero() ? Eigen::Vector3d(0, 0, d) : t;
  g.rotation = coop::model::rot_x(roll_offset);
  return AgentModel(std::move(links), g);
}

VectorXd q6(double xb, double yb, double psi, double a1, double a2, double a3) {
  return (VectorXd(6) << xb, yb, psi, a1, a2, a3).finished();
}

void expect_pose(const Pose5& pose, double x, double y, double z, double roll, double yaw, double tol = 1e-4) {
  EXPECT_NEAR(pose(0), x, tol);
  EXPECT_NEAR(pose(1), y, tol);
  EXPECT_NEAR(pose(2), z, tol);
  EXPECT_NEAR(coop::model::wrap_angle(pose(3) - roll), 0.0, tol);
  EXPECT_NEAR(coop::model::wrap_angle(pose(4) - yaw), 0.0, tol);
}

const std::vector<double> kThesisLinksDm = {1.513, 1.432, 1.15};

}  // namespace

TEST(AgentModel, ThesisSection52StartPosesImplyTheSameObjectPose) {
  // model.md, thesis 5.2 in dm: both agents hold the object at [0, -2.8126, 2.5256], roll pi/2.
  const AgentModel a1 = agent(kThesisLinksDm, 0.65, 0.0);
  const AgentModel a2 = agent(kThesisLinksDm, 0.65, M_PI);
  expect_pose(a1.object_pose(q6(0, 0, 0, 0, kQuarter, kQuarter)), 0, -2.8126, 2.5256, M_PI / 2, 0);
  expect_pose(a2.object_pose(q6(0, -5.6252, 0, 0, -kQuarter, -kQuarter)), 0, -2.8126, 2.5256, M_PI / 2, 0);
}

TEST(AgentModel, ThirdAgentWithLateralGraspOffsetHoldsTheSamePose) {
  const AgentModel a3 = agent(kThesisLinksDm, 0.0, 0.0, Eigen::Vector3d(-0.5, 0, 0.65));
  expect_pose(a3.object_pose(q6(0.5, 0, 0, 0, kQuarter, kQuarter)), 0, -2.8126, 2.5256, M_PI / 2, 0);
}

TEST(AgentModel, ThesisSection51StartPosesImplyTheSameObjectPose) {
  const std::vector<double> links = {0.2, 1.0, 1.0};
  const AgentModel a1 = agent(links, 0.5, 0.0);
  const AgentModel a2 = agent(links, 0.5, M_PI);
  expect_pose(a1.object_pose(q6(0, 0, 0, 0, kQuarter, kQuarter)), 0, -2.2071, 0.9071, M_PI / 2, 0);
  expect_pose(a2.object_pose(q6(0, -4.4142, 0, 0, -kQuarter, -kQuarter)), 0, -2.2071, 0.9071, M_PI / 2, 0);
}

TEST(AgentModel, FivePosePartsAgreeWithTheFullTransform) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  Grasp g;
  g.translation_m = Eigen::Vector3d(0.03, -0.02, 0.065);
  g.rotation = coop::model::rot_z(M_PI) * coop::model::rot_x(0.4);
  const AgentModel a({0.15, 0.14, 0.11}, g);
  for (int trial = 0; trial < 200; ++trial) {
    const VectorXd q = q6(u(rng), u(rng), 2 * u(rng), u(rng), u(rng), u(rng));
    const Pose5 pose = a.object_pose(q);
    const Eigen::Vector3d p = a.end_effector_position(q) + a.end_effector_rotation(q) * g.translation_m;
    EXPECT_LT((pose.head<3>() - p).norm(), 1e-12);
    const Eigen::Matrix3d r = coop::model::rpy_to_matrix(Eigen::Vector3d(pose(3), 0.0, pose(4)));
    EXPECT_LT((r - a.object_rotation(q)).norm(), 1e-12);
  }
}

TEST(AgentModel, JacobianMatchesCentralDifferencesAt1000Configurations) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  const AgentModel a = agent({0.1513, 0.1432, 0.115}, 0.065, M_PI);
  Eigen::MatrixXd j(5, 6);
  for (int trial = 0; trial < 1000; ++trial) {
    const VectorXd q = q6(u(rng), u(rng), u(rng), u(rng), u(rng), u(rng));
    a.object_pose_jacobian(q, j);
    for (int k = 0; k < 6; ++k) {
      const double h = 1e-6;
      VectorXd qp = q, qm = q;
      qp(k) += h;
      qm(k) -= h;
      const Pose5 fd = (a.object_pose(qp) - a.object_pose(qm)) / (2 * h);
      EXPECT_LT((fd - j.col(k)).cwiseAbs().maxCoeff(), 1e-8) << "column " << k;
    }
  }
}

TEST(AgentModel, PseudoInverseIsARightInverse) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.2, 1.2);
  const AgentModel a = agent(kThesisLinksDm, 0.65, 0.0);
  Eigen::MatrixXd j(5, 6);
  for (int trial = 0; trial < 100; ++trial) {
    a.object_pose_jacobian(q6(u(rng), u(rng), u(rng), u(rng), u(rng), u(rng)), j);
    const Eigen::MatrixXd plain = coop::model::weighted_pseudo_inverse(j, Eigen::MatrixXd::Identity(6, 6));
    EXPECT_LT((j * plain - Eigen::MatrixXd::Identity(5, 5)).norm(), 1e-10);
    const Eigen::MatrixXd m = Eigen::MatrixXd::Random(6, 6);
    const Eigen::MatrixXd w = m * m.transpose() + Eigen::MatrixXd::Identity(6, 6);
    const Eigen::MatrixXd weighted = coop::model::weighted_pseudo_inverse(j, w);
    EXPECT_LT((j * weighted - Eigen::MatrixXd::Identity(5, 5)).norm(), 1e-10);
    // minimum W-norm: J^+ y is W-orthogonal to the null space of J
    const Eigen::MatrixXd null_proj = Eigen::MatrixXd::Identity(6, 6) - weighted * j;
    EXPECT_LT((weighted.transpose() * w * null_proj).norm(), 1e-9);
  }
}

TEST(AgentModel, PseudoInverseAtTheStartPoseAsksBothBasesForNoYaw) {
  // model.md: with the 5-D pose an object x velocity needs no base yaw (the 4-D pose asked +-0.32 rad/s).
  const AgentModel a1 = agent(kThesisLinksDm, 0.65, 0.0);
  const AgentModel a2 = agent(kThesisLinksDm, 0.65, M_PI);
  Eigen::MatrixXd j1(5, 6), j2(5, 6);
  a1.object_pose_jacobian(q6(0, 0, 0, 0, kQuarter, kQuarter), j1);
  a2.object_pose_jacobian(q6(0, -5.6252, 0, 0, -kQuarter, -kQuarter), j2);
  const Pose5 twist = (Pose5() << 1, 0, 0, 0, 0).finished();
  const VectorXd rate1 = coop::model::weighted_pseudo_inverse(j1, Eigen::MatrixXd::Identity(6, 6)) * twist;
  const VectorXd rate2 = coop::model::weighted_pseudo_inverse(j2, Eigen::MatrixXd::Identity(6, 6)) * twist;
  EXPECT_NEAR(rate1(2), 0.0, 1e-12);
  EXPECT_NEAR(rate2(2), 0.0, 1e-12);
  EXPECT_NEAR(rate1(0), 1.0, 1e-12);
  EXPECT_NEAR(rate2(0), 1.0, 1e-12);
}

TEST(AgentModel, ArmManipulabilityIsZeroExactlyAtTheElbowSingularity) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  const AgentModel a = agent(kThesisLinksDm, 0.65, 0.0);
  for (int trial = 0; trial < 200; ++trial) {
    const double a2 = u(rng);
    const VectorXd q = q6(u(rng), u(rng), u(rng), u(rng), a2, u(rng));
    const double expected = std::pow(1.513 * 1.432 * std::sin(a2), 2);
    EXPECT_NEAR(a.arm_manipulability(q), expected, 1e-10 * std::max(1.0, expected));
  }
  EXPECT_NEAR(a.arm_manipulability(q6(0.3, 0.2, 0.1, 0.4, 0.0, -0.7)), 0.0, 1e-12);
  EXPECT_NEAR(a.arm_manipulability(q6(0.3, 0.2, 0.1, 0.4, M_PI, -0.7)), 0.0, 1e-12);
}

TEST(AgentModel, WholeAgentMeasureMissesTheArmSingularity) {
  // det(J J^T) of the 5 x 6 pose Jacobian stays away from 0 at a2 = 0: the base's y motion replaces the
  // lost arm direction. This is why singularity avoidance uses the arm's own measure.
  const AgentModel a = agent(kThesisLinksDm, 0.65, 0.0);
  const VectorXd singular = q6(0, 0, 0, 0.3, 0.0, 0.6);
  EXPECT_NEAR(a.arm_manipulability(singular), 0.0, 1e-12);
  EXPECT_GT(a.agent_manipulability(singular), 1.0);
}

TEST(AgentModel, PseudoInverseRefusesARankDeficientJacobian) {
  // one link: z and roll move together, the 5 x 4 Jacobian has rank 4 and J J^T is singular
  const AgentModel one = agent({0.3}, 0.05, 0.0);
  Eigen::MatrixXd j(5, 4);
  one.object_pose_jacobian((VectorXd(4) << 0, 0, 0.2, 0.5).finished(), j);
  EXPECT_THROW(coop::model::weighted_pseudo_inverse(j, Eigen::MatrixXd::Identity(4, 4)), coop::Error);
}

TEST(AgentModel, RefusesBadParametersWithTheValueNamed) {
  auto message_of = [](auto&& make) {
    try {
      make();
    } catch (const coop::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message_of([] { AgentModel({}, Grasp{}); }).find("at least one link"), std::string::npos);
  EXPECT_NE(message_of([] { AgentModel({0.1, -0.2}, Grasp{}); }).find("link 2 length -0.2"), std::string::npos);
  Grasp pitched;
  pitched.rotation = coop::model::rot_y(0.3);
  EXPECT_NE(message_of([&] { AgentModel({0.1}, pitched); }).find("grasp rotation"), std::string::npos);
  const AgentModel a({0.1, 0.1}, Grasp{});
  EXPECT_NE(message_of([&] { a.object_pose(VectorXd::Zero(4)); }).find("expected n = 5"), std::string::npos);
}

TEST(AgentModel, FlippedGraspAboutZKeepsPitchZero) {
  Grasp g;
  g.rotation = coop::model::rot_z(M_PI) * coop::model::rot_x(0.25);
  const AgentModel a({0.2, 0.2, 0.1}, g);
  const VectorXd q = q6(0.1, 0.2, 0.3, 0.1, 0.5, 0.2);
  const Eigen::Vector3d rpy = coop::model::matrix_to_rpy(a.object_rotation(q));
  EXPECT_NEAR(rpy.y(), 0.0, 1e-12);
  const Pose5 pose = a.object_pose(q);
  EXPECT_NEAR(coop::model::wrap_angle(pose(3) - rpy.x()), 0.0, 1e-12);
  EXPECT_NEAR(coop::model::wrap_angle(pose(4) - rpy.z()), 0.0, 1e-12);
}
