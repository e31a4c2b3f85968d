// `nullspace inspect`: the JSON contract of docs/commands.md, checked against the library by a
// second route, and bad input.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "nullspace/models/dynamics.hpp"
#include "nullspace/models/kinematics.hpp"
#include "run_command.hpp"
#include "temp_dir.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

TEST(InspectCommand, JsonHasEveryContractKey) {
  const std::string urdf = test::source_path("models/urdf/panda.urdf");
  const auto r = test::run_nullspace("inspect '" + urdf + "' --q 0.1,-0.3,0.2,-2.0,0.1,1.8,0.5 --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"dof", "joints", "tip", "q", "tip_position", "tip_rotation", "jacobian", "mass_matrix",
                          "gravity_torque", "manipulability", "condition_number"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["dof"], 7);
  ASSERT_EQ(j["joints"].size(), 7u);
  for (const auto& joint : j["joints"]) {
    for (const char* key : {"name", "type", "lower", "upper", "velocity", "effort"}) EXPECT_TRUE(joint.contains(key));
  }
  EXPECT_EQ(j["jacobian"].size(), 6u);
  EXPECT_EQ(j["jacobian"][0].size(), 7u);
  EXPECT_EQ(j["mass_matrix"].size(), 7u);
  EXPECT_EQ(j["tip_rotation"].size(), 3u);

  // Second route: the library at the same q.
  const RobotModel model = RobotModel::from_urdf_file(urdf);
  RobotData data(model);
  Eigen::VectorXd q(7);
  q << 0.1, -0.3, 0.2, -2.0, 0.1, 1.8, 0.5;
  forward_kinematics(model, data, q);
  const int tip = model.frame_index(j["tip"].get<std::string>());
  ASSERT_GE(tip, 0);
  const Transform X = frame_pose(model, data, tip);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(j["tip_position"][k].get<double>(), X.p[k], 1e-12);
  Matrix6Xd J(6, 7);
  frame_jacobian(model, data, tip, J);
  const Eigen::MatrixXd H = mass_matrix(model, data, q);
  const Eigen::VectorXd g = gravity_torque(model, data, q);
  for (int r6 = 0; r6 < 6; ++r6) {
    for (int c = 0; c < 7; ++c) EXPECT_NEAR(j["jacobian"][r6][c].get<double>(), J(r6, c), 1e-12);
  }
  for (int a = 0; a < 7; ++a) {
    EXPECT_NEAR(j["gravity_torque"][a].get<double>(), g[a], 1e-9);
    for (int b = 0; b < 7; ++b) EXPECT_NEAR(j["mass_matrix"][a][b].get<double>(), H(a, b), 1e-12);
  }
  const double w = std::sqrt((J * J.transpose()).determinant());
  EXPECT_NEAR(j["manipulability"].get<double>(), w, 1e-9 * std::max(1.0, w));
  EXPECT_GT(j["condition_number"].get<double>(), 1.0);
}

TEST(InspectCommand, TextFormForPeople) {
  const auto r = test::run_nullspace("inspect '" + test::source_path("models/urdf/lwr4.urdf") + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("7 DOF"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("lwr4_joint_7"), std::string::npos);
  EXPECT_NE(r.out.find("manipulability"), std::string::npos);
}

TEST(InspectCommand, PlanarRobotWithAxes) {
  const auto r = test::run_nullspace("inspect '" + test::source_path("models/urdf/planar4r.urdf") +
                                     "' --q 0.3,0.4,0.5,0.2 --axes x,z --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_GT(j["manipulability"].get<double>(), 0.0);
  EXPECT_TRUE(j["condition_number"].is_number());
}

TEST(InspectCommand, RealRobotLoadsWithWarnings) {
  const auto r = test::run_nullspace("inspect '" + test::real_robot_path("panda_arm.urdf") + "'");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("warning: "), std::string::npos);
  EXPECT_EQ(r.err.find("error"), std::string::npos) << r.err;
}

void expect_bad_input(const std::string& args, const std::string& fragment) {
  const auto r = test::run_nullspace(args);
  EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line expected:\n" << r.err;
  EXPECT_NE(r.err.find(fragment), std::string::npos) << "'" << fragment << "' not in: " << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(InspectCommand, BadInput) {
  const std::string panda = std::string("'") + test::source_path("models/urdf/panda.urdf") + "'";
  expect_bad_input("inspect /nonexistent.urdf", "/nonexistent.urdf");
  expect_bad_input("inspect " + panda + " --tip nolink", "no link named 'nolink'");
  expect_bad_input("inspect " + panda + " --q 0,0,0", "expected 7");
  // The scene's convention for a joint: [i] from 0, and the joint's name (tests/apps/check_errors_test.cpp).
  expect_bad_input("inspect " + panda + " --q 0,0,0,x,0,0,0",
                   "--q[3] (joint 'panda_joint4'): 'x' is not a finite number");
  expect_bad_input("inspect " + panda + " --q 0,0,0,5,0,0,0",
                   "--q[3] (joint 'panda_joint4') = 5 is outside the limits [");
  expect_bad_input("inspect " + panda + " --axes x,q", "unknown axis 'q'");
  expect_bad_input("inspect", "urdf");
  const std::string bad = "/tmp/nullspace_inspect_bad.urdf";
  {
    std::ofstream f(bad);
    f << "<robot name=\"r\">\n  <link name=\"a\">\n</robot>\n";
  }
  expect_bad_input("inspect " + bad, bad + ":");
}

// Input that is not a URDF at all is named for what it is, not as malformed XML.
TEST(InspectCommand, NotAUrdfSaysWhatItIs) {
  test::TempDir dir;
  const std::string empty = dir.write("empty.urdf", "");
  expect_bad_input("inspect '" + empty + "'",
                   empty + ": the file is empty (expected a URDF: an XML <robot> document)");
  const std::string blank = dir.write("blank.urdf", "  \n\n");
  expect_bad_input("inspect '" + blank + "'", blank + ": the file holds only white space");
  const std::string binary = dir.write("binary.urdf", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16));
  expect_bad_input("inspect '" + binary + "'", binary + ": binary data (byte 0x1a), not a URDF");
  const std::string yaml = dir.write("scene.yaml", "robot:\n  urdf: panda.urdf\n");
  expect_bad_input("inspect '" + yaml + "'",
                   yaml + ": not a URDF: the text begins with 'robot:' (expected an XML <robot> document)");
  const std::string declaration = dir.write("decl.urdf", "<?xml version=\"1.0\"?>\n");
  expect_bad_input("inspect '" + declaration + "'", declaration + ": no XML element in the file");
  expect_bad_input("inspect '" + dir.path() + "'", dir.path() + ": is a directory, not a URDF file");
}

}  // namespace
}  // namespace nullspace
