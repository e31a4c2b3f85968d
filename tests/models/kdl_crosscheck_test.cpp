// Cross-check of models/ against Orocos KDL on every shipped and real-world robot. The KDL
// tree is built independently of our loader, straight from the urdfdom model
// (kdl_from_urdf.hpp). Compared at random configurations: the pose and
// the Jacobian of every link (KDL chain from the root to the link), the mass matrix, gravity
// and inverse dynamics of the whole tree (KDL::TreeIdSolver_RNE), and the chain solvers
// ChainDynParam / ChainIdSolver_RNE where the chain carries all the moving mass.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>

#include <urdf_parser/urdf_parser.h>

#include <fstream>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/tree.hpp>
#include <kdl/treeidsolver_recursive_newton_euler.hpp>

#include "kdl_from_urdf.hpp"
#include "nullspace/models/dynamics.hpp"
#include "nullspace/models/kinematics.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

using namespace test::kdl;

constexpr double kTolerance = 1e-9;
constexpr int kTrials = 20;

struct Fixture {
  explicit Fixture(const std::string& path)
      : model(test::load_robot(path)),
        urdf_model(urdf::parseURDFFile(path)),
        tree(make_tree(*urdf_model)) {}
  RobotModel model;
  urdf::ModelInterfaceSharedPtr urdf_model;
  KDL::Tree tree;
};

class KdlCrossCheck : public ::testing::TestWithParam<std::string> {};

TEST_P(KdlCrossCheck, TreeMatchesTheModel) {
  const Fixture fx(GetParam());
  EXPECT_EQ(static_cast<int>(fx.tree.getNrOfJoints()), fx.model.dof());
  EXPECT_EQ(fx.tree.getNrOfSegments() + 1, fx.model.frames().size());
}

// Pose and tip Jacobian of every link, each through its own KDL chain from the root.
TEST_P(KdlCrossCheck, PoseAndJacobianOfEveryLink) {
  const Fixture fx(GetParam());
  const RobotModel& model = fx.model;
  RobotData data(model);
  const std::string root = fx.urdf_model->getRoot()->name;
  std::mt19937 rng(101);
  std::vector<Eigen::VectorXd> qs;
  for (int t = 0; t < kTrials; ++t) qs.push_back(test::random_configuration(model, rng));
  Matrix6Xd J(6, model.dof());
  int checked = 0;
  for (int frame = 0; frame < static_cast<int>(model.frames().size()); ++frame) {
    const std::string& link = model.frames()[frame].name;
    KDL::Chain chain;
    ASSERT_TRUE(fx.tree.getChain(root, link, chain)) << link;
    const std::vector<int> map = chain_joint_map(model, chain);
    for (int m : map) ASSERT_GE(m, 0) << "a joint of the chain to " << link << " is not in the model";
    KDL::ChainFkSolverPos_recursive fk(chain);
    KDL::ChainJntToJacSolver jac_solver(chain);
    KDL::Jacobian J_kdl(chain.getNrOfJoints());
    for (const Eigen::VectorXd& q : qs) {
      const KDL::JntArray qk = to_kdl(q, map);
      KDL::Frame X_kdl;
      ASSERT_GE(fk.JntToCart(qk, X_kdl), 0);
      forward_kinematics(model, data, q);
      const Transform X = frame_pose(model, data, frame);
      EXPECT_LT(test::rel_error(X.R, to_eigen(X_kdl.M)), kTolerance) << link;
      EXPECT_LT(test::rel_error(X.p, to_eigen(X_kdl.p)), kTolerance) << link;

      ASSERT_GE(jac_solver.JntToJac(qk, J_kdl), 0);
      frame_jacobian(model, data, frame, J);
      // KDL: reference point at the chain tip, base frame, rows [v; ω]; our columns by name.
      Matrix6Xd J_expected = Matrix6Xd::Zero(6, model.dof());
      for (std::size_t k = 0; k < map.size(); ++k)
        J_expected.col(map[k]) = J_kdl.data.col(static_cast<int>(k));
      EXPECT_LT(test::rel_error(J, J_expected), kTolerance) << link << "\nours\n"
                                                            << J << "\nKDL\n"
                                                            << J_expected;
      ++checked;
    }
  }
  EXPECT_GT(checked, 0);
}

// Mass matrix, gravity and inverse dynamics of the whole tree (TreeIdSolver_RNE; H column by
// column as τ(q, 0, e_i) without gravity).
TEST_P(KdlCrossCheck, TreeDynamics) {
  const Fixture fx(GetParam());
  const RobotModel& model = fx.model;
  RobotData data(model);
  const int n = model.dof();
  const std::vector<int> map = tree_joint_map(model, fx.tree);
  for (int m : map) ASSERT_GE(m, 0) << "a joint of the KDL tree is not in the model";
  KDL::TreeIdSolver_RNE with_gravity(fx.tree, KDL::Vector(0.0, 0.0, -9.81));
  KDL::TreeIdSolver_RNE without_gravity(fx.tree, KDL::Vector::Zero());
  const KDL::WrenchMap no_wrenches;
  std::mt19937 rng(103);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  const KDL::JntArray zk(n);
  for (int t = 0; t < kTrials; ++t) {
    const Eigen::VectorXd q = test::random_configuration(model, rng);
    const Eigen::VectorXd qd = test::random_vector(n, rng, 2.0);
    const Eigen::VectorXd qdd = test::random_vector(n, rng, 3.0);
    const KDL::JntArray qk = to_kdl(q, map);
    KDL::JntArray tau_k(n);
    auto ours = [&](const KDL::JntArray& a) {
      Eigen::VectorXd x(n);
      for (int k = 0; k < n; ++k) x[map[k]] = a(k);
      return x;
    };

    ASSERT_GE(with_gravity.CartToJnt(qk, zk, zk, no_wrenches, tau_k), 0);
    const Eigen::VectorXd g_kdl = ours(tau_k);
    EXPECT_LT(test::rel_error(gravity_torque(model, data, q), g_kdl), kTolerance) << "g trial " << t;

    Eigen::MatrixXd H_kdl(n, n);
    for (int k = 0; k < n; ++k) {
      KDL::JntArray ek(n);
      ek(k) = 1.0;
      ASSERT_GE(without_gravity.CartToJnt(qk, zk, ek, no_wrenches, tau_k), 0);
      H_kdl.col(map[k]) = ours(tau_k);
    }
    EXPECT_LT(test::rel_error(mass_matrix(model, data, q), H_kdl), kTolerance)
        << "H trial " << t << "\nours\n"
        << data.H << "\nKDL\n"
        << H_kdl;

    ASSERT_GE(with_gravity.CartToJnt(qk, to_kdl(qd, map), to_kdl(qdd, map), no_wrenches, tau_k), 0);
    EXPECT_LT(test::rel_error(rnea(model, data, q, qd, qdd), ours(tau_k)), kTolerance) << "rnea trial " << t;
  }
}

// The chain solvers (ChainDynParam::JntToMass / JntToGravity, ChainIdSolver_RNE) on the chain
// to the tip, for robots where that chain carries all the moving mass (branches that hang
// rigidly off the chain lumped in). Trees with moving branches (dual_arm) are covered by
// TreeDynamics only; JntToGravity's sign convention (torques that hold the robot) is checked
// here against ours and against RNE.
TEST_P(KdlCrossCheck, ChainDynamics) {
  const Fixture fx(GetParam());
  const RobotModel& model = fx.model;
  const int tip = model.default_tip_frame();
  if (tip < 0) GTEST_SKIP() << "no single tip: a tree, covered by TreeDynamics";
  KDL::Chain chain;
  ASSERT_TRUE(lumped_chain(fx.tree, model.frames()[tip].name, chain));
  const std::vector<int> map = chain_joint_map(model, chain);
  ASSERT_EQ(static_cast<int>(map.size()), model.dof());
  for (int m : map) ASSERT_GE(m, 0) << "a joint of the tip chain is not in the model";
  RobotData data(model);
  const int n = model.dof();
  const KDL::Vector gravity(0.0, 0.0, -9.81);
  KDL::ChainDynParam dyn(chain, gravity);
  KDL::ChainIdSolver_RNE id(chain, gravity);
  std::mt19937 rng(107);
  for (int t = 0; t < kTrials; ++t) {
    const Eigen::VectorXd q = test::random_configuration(model, rng);
    const Eigen::VectorXd qd = test::random_vector(n, rng, 2.0);
    const Eigen::VectorXd qdd = test::random_vector(n, rng, 3.0);
    const KDL::JntArray qk = to_kdl(q, map);
    KDL::JntSpaceInertiaMatrix H_k(n);
    ASSERT_GE(dyn.JntToMass(qk, H_k), 0);
    KDL::JntArray g_k(n);
    ASSERT_GE(dyn.JntToGravity(qk, g_k), 0);
    KDL::JntArray tau_k(n);
    ASSERT_GE(
        id.CartToJnt(qk, to_kdl(qd, map), to_kdl(qdd, map), KDL::Wrenches(chain.getNrOfSegments()), tau_k),
        0);
    Eigen::MatrixXd H_kdl(n, n);
    Eigen::VectorXd g_kdl(n), tau_kdl(n);
    for (int a = 0; a < n; ++a) {
      g_kdl[map[a]] = g_k(a);
      tau_kdl[map[a]] = tau_k(a);
      for (int b = 0; b < n; ++b) H_kdl(map[a], map[b]) = H_k(a, b);
    }
    EXPECT_LT(test::rel_error(mass_matrix(model, data, q), H_kdl), kTolerance) << "trial " << t;
    EXPECT_LT(test::rel_error(gravity_torque(model, data, q), g_kdl), kTolerance) << "trial " << t;
    EXPECT_LT(test::rel_error(rnea(model, data, q, qd, qdd), tau_kdl), kTolerance) << "trial " << t;
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, KdlCrossCheck, ::testing::ValuesIn(test::all_robots()),
                         test::robot_test_name<::testing::TestParamInfo<std::string>>);

// A synthetic tree with every joint kind the algorithms special-case: revolute about general
// and negative principal axes, prismatic along principal and general axes, continuous, joint
// frames turned generally, by exact quarter turns, by π/2 written to 11 digits and by a
// quarter turn plus a large single-axis angle, rotated inertial frames, a fixed tool and a side
// branch.
constexpr const char* kMixedJoints = R"(<?xml version="1.0"?>
<robot name="mixed_joints">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0.1 0 0.3" rpy="0.3 -0.2 0.5"/><axis xyz="0.2 -0.4 0.9"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/></joint>
  <link name="l1"><inertial><origin xyz="0.05 0.02 0.1" rpy="0.4 0.1 -0.3"/><mass value="2.0"/>
    <inertia ixx="0.03" ixy="0.002" ixz="-0.001" iyy="0.025" iyz="0.003" izz="0.02"/></inertial></link>
  <joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.1 0.2" rpy="1.5707963267948966 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.2" upper="0.3" effort="100" velocity="1"/></joint>
  <link name="l2"><inertial><origin xyz="0 0.1 0" rpy="0 0 0.7"/><mass value="1.5"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.02"/></inertial></link>
  <joint name="j3" type="continuous"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.2 0 0" rpy="0 0 3.141592653589793"/><axis xyz="-1 0 0"/></joint>
  <link name="l3"><inertial><origin xyz="0.1 0 0.02" rpy="0 0.5 0"/><mass value="1.0"/>
    <inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.012" iyz="0" izz="0.008"/></inertial></link>
  <joint name="j4" type="prismatic"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.1 0.05 0" rpy="-0.2 0.3 0.1"/><axis xyz="0.6 0 -0.8"/>
    <limit lower="-0.1" upper="0.2" effort="100" velocity="1"/></joint>
  <link name="l4"><inertial><origin xyz="0 0 0.05"/><mass value="0.8"/>
    <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.002"/></inertial></link>
  <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/>
    <origin xyz="0 0 0.1" rpy="-1.57079632679 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/></joint>
  <link name="l5"><inertial><origin xyz="0.02 0 0.03"/><mass value="0.5"/>
    <inertia ixx="0.002" ixy="0" ixz="0.0002" iyy="0.002" iyz="0" izz="0.001"/></inertial></link>
  <joint name="tool_joint" type="fixed"><parent link="l5"/><child link="tool"/>
    <origin xyz="0 0 0.08" rpy="0 1.5707963267948966 0"/></joint>
  <link name="tool"><inertial><origin xyz="0 0 0.02"/><mass value="0.2"/>
    <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/></inertial></link>
  <joint name="j6" type="revolute"><parent link="l2"/><child link="l6"/>
    <origin xyz="-0.1 0 0.05" rpy="0 0 2.0"/><axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/></joint>
  <link name="l6"><inertial><origin xyz="0 0.1 0"/><mass value="0.7"/>
    <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.003"/></inertial></link>
</robot>
)";

std::string mixed_joints_path() {
  // Every test process writes the file at start-up while others may be reading it (ctest -j):
  // write a private copy and rename it into place, so a reader never sees a partial file.
  const std::string path = ::testing::TempDir() + "nullspace_mixed_joints.urdf";
  const std::string tmp = path + "." + std::to_string(::getpid());
  std::ofstream(tmp) << kMixedJoints;
  std::rename(tmp.c_str(), path.c_str());
  return path;
}

INSTANTIATE_TEST_SUITE_P(Synthetic, KdlCrossCheck, ::testing::Values(mixed_joints_path()),
                         test::robot_test_name<::testing::TestParamInfo<std::string>>);

}  // namespace
}  // namespace nullspace
