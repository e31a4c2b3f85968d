// `nullspace inspect`: the JSON contract of docs/commands.md, checked against the library by a
// second route, and bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "nullspace/models/dynamics.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/models/srdf.hpp"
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
  for (const char* key : {"dof", "joints", "tip", "q", "tip_position", "tip_rotation", "jacobian",
                          "mass_matrix", "gravity_torque", "manipulability", "condition_number"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["dof"], 7);
  ASSERT_EQ(j["joints"].size(), 7u);
  for (const auto& joint : j["joints"]) {
    for (const char* key : {"name", "type", "lower", "upper", "velocity", "effort"})
      EXPECT_TRUE(joint.contains(key));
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

TEST(InspectCommand, TheRealPandaListsItsMeshHullsAndTheirCovers) {
  const auto r = test::run_nullspace("inspect '" + test::real_robot_path("panda_arm.urdf") + "' --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["collision"].size(), 9u);  // eight meshes, the concave base in two parts
  EXPECT_EQ(j["collision"][0]["link"], "panda_link0");
  EXPECT_EQ(j["collision"][0]["parts"], 2);
  EXPECT_EQ(j["collision"][1]["part"], 1);
  for (const auto& g : j["collision"]) {
    EXPECT_EQ(g["kind"], "hull") << g.dump();
    EXPECT_FALSE(g["generated"].get<bool>());
    EXPECT_GT(g["triangles"].get<int>(), 100);
    EXPECT_GE(g["hull_vertices"].get<int>(), 4);
    EXPECT_LE(g["spheres"].get<int>(), 8);
    EXPECT_GT(g["volume"].get<double>(), 0.0);
    // The cover reaches beyond the hull, by less than the hull's own size.
    EXPECT_GT(g["cover_excess"].get<double>(), 0.0);
    EXPECT_LT(g["cover_excess"].get<double>(), g["bounding_radius"].get<double>());
  }
  // A larger sphere budget makes a tighter cover.
  const auto fine = test::run_nullspace("inspect '" + test::real_robot_path("panda_arm.urdf") +
                                        "' --json --sphere-budget 32");
  ASSERT_EQ(fine.status, 0) << fine.err;
  const auto jf = nlohmann::json::parse(fine.out);
  double coarse_sum = 0.0, fine_sum = 0.0;
  for (std::size_t k = 0; k < 9; ++k) {
    coarse_sum += j["collision"][k]["cover_excess"].get<double>();
    fine_sum += jf["collision"][k]["cover_excess"].get<double>();
  }
  EXPECT_LT(fine_sum, coarse_sum);
  // The text form names each link's geometry.
  const auto text = test::run_nullspace("inspect '" + test::real_robot_path("panda_arm.urdf") + "'");
  ASSERT_EQ(text.status, 0) << text.err;
  EXPECT_NE(text.out.find("panda_link4"), std::string::npos);
  EXPECT_NE(text.out.find("spheres reaching"), std::string::npos);
  EXPECT_NE(text.out.find("part 2 of 2 (concave mesh)"), std::string::npos);
}

TEST(InspectCommand, ARobotWithVisualMeshesOnlyGetsItsSkeletonWithWarnings) {
  // The iiwa 14 gives meshes only as <visual> (package:// files that are not here): collision
  // geometry is what is checked, so its links get skeleton capsules and a warning each.
  const auto r = test::run_nullspace("inspect '" + test::real_robot_path("iiwa14.urdf") + "'");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("warning: "), std::string::npos);
  EXPECT_EQ(r.err.find("error"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("(skeleton)"), std::string::npos);
}

TEST(InspectCommand, ThePackagePathFlagResolvesPackageUris) {
  // A package folder made here with one box mesh, named by a package:// URI.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "nullspace_inspect_package";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "boxes" / "meshes");
  std::ofstream(dir / "boxes" / "meshes" / "b.stl")
      << "solid b\n"
         "facet normal 0 0 -1\n outer loop\n vertex 0 0 0\n vertex 0.1 0.1 0\n vertex 0.1 0 0\n "
         "endloop\nendfacet\n"
         "facet normal 0 0 -1\n outer loop\n vertex 0 0 0\n vertex 0 0.1 0\n vertex 0.1 0.1 0\n "
         "endloop\nendfacet\n"
         "facet normal 0 0 1\n outer loop\n vertex 0 0 0.1\n vertex 0.1 0 0.1\n vertex 0.1 0.1 0.1\n "
         "endloop\nendfacet\n"
         "facet normal 0 0 1\n outer loop\n vertex 0 0 0.1\n vertex 0.1 0.1 0.1\n vertex 0 0.1 0.1\n "
         "endloop\nendfacet\n"
         "endsolid b\n";
  std::ofstream(dir / "r.urdf")
      << "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"><collision><geometry>"
         "<mesh filename=\"package://boxes/meshes/b.stl\"/></geometry></collision></link>"
         "<joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/>"
         "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint></robot>\n";
  const std::string urdf = "'" + (dir / "r.urdf").string() + "'";
  // Without it: one error line naming the link and the URI; with --missing-meshes skeleton, the
  // skeleton and a warning.
  const auto bad = test::run_nullspace("inspect " + urdf);
  EXPECT_EQ(bad.status, 2) << bad.err;
  EXPECT_EQ(bad.err.rfind("error: ", 0), 0u) << bad.err;
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  EXPECT_NE(bad.err.find("link 'b'"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("package://boxes/meshes/b.stl"), std::string::npos) << bad.err;
  EXPECT_TRUE(bad.out.empty());
  const auto fallback = test::run_nullspace("inspect " + urdf + " --missing-meshes skeleton");
  EXPECT_EQ(fallback.status, 0) << fallback.err;
  EXPECT_NE(fallback.err.find("b.stl"), std::string::npos) << fallback.err;
  const auto r = test::run_nullspace("inspect " + urdf + " --package-path '" + dir.string() + "' --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["collision"].size(), 1u);
  EXPECT_EQ(j["collision"][0]["kind"], "hull");
  EXPECT_NEAR(j["collision"][0]["volume"].get<double>(), 1e-3, 1e-9);
  std::filesystem::remove_all(dir);
}

// The sampled self-collision matrix: printed, in the JSON, written as an SRDF that a scene then
// reads, so that `check` checks exactly the pairs the matrix kept.
TEST(InspectCommand, TheSelfCollisionMatrixBecomesTheScenesSrdf) {
  test::TempDir dir;
  const std::string urdf = test::source_path("models/urdf/panda.urdf");
  const std::string srdf = dir.file("panda.srdf");
  const auto r = test::run_nullspace("inspect '" + urdf + "' --self-collisions 3000 --seed 4 --write-srdf '" +
                                     srdf + "' --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto& m = j["self_collisions"];
  EXPECT_EQ(m["samples"], 3000);
  EXPECT_EQ(m["seed"], 4);
  ASSERT_EQ(m["pairs"].size(), 28u);  // 8 bodies with geometry
  int checked = 0, disabled = 0, adjacent = 0;
  for (const auto& p : m["pairs"]) {
    const std::string v = p["verdict"];
    (v == "checked" ? checked : disabled) += 1;
    adjacent += v == "adjacent";
    if (v == "never") {
      EXPECT_GT(p["min_distance"].get<double>(), 0.01) << p.dump();
    }
    if (v == "adjacent") {
      EXPECT_TRUE(p["min_distance"].is_null());
    }
  }
  EXPECT_EQ(adjacent, 7);  // a chain of 8 bodies
  EXPECT_GT(checked, 0);
  std::ifstream in(srdf);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  int elements = 0;
  for (std::size_t at = text.find("<disable_collisions"); at != std::string::npos;
       at = text.find("<disable_collisions", at + 1))
    ++elements;
  EXPECT_EQ(elements, disabled);
  EXPECT_FALSE(std::filesystem::exists(srdf + ".partial"));

  // A scene naming it checks the checked pairs only.
  const std::string scene =
      dir.write("s.yaml", "robot:\n  urdf: '" + urdf +
                              "'\n  srdf: panda.srdf\n  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]\n"
                              "goal:\n  joints: [0.5, -0.3, 0, -2.2, 0, 2.0, 0.8]\n"
                              "world:\n  bounds: {min: [-1, -1, -0.1], max: [1, 1, 1.5]}\n  obstacles: []\n");
  const auto c = test::run_nullspace("check '" + scene + "'");
  ASSERT_EQ(c.status, 0) << c.err;
  EXPECT_NE(c.out.find(std::to_string(checked) + " self-collision pairs checked"), std::string::npos)
      << c.out;

  // The text form lists every pair that is not adjacent; a folder that does not exist is refused
  // before any work, and nothing is written.
  const auto t = test::run_nullspace("inspect '" + urdf + "' --self-collisions 500");
  ASSERT_EQ(t.status, 0) << t.err;
  EXPECT_NE(t.out.find("self-collision pairs (500 random configurations, seed 1)"), std::string::npos)
      << t.out;
  EXPECT_NE(t.out.find("panda_link0              panda_link2              never"), std::string::npos)
      << t.out;
  const auto bad =
      test::run_nullspace("inspect '" + urdf + "' --write-srdf '" + dir.file("no/such/p.srdf") + "'");
  EXPECT_EQ(bad.status, 2);
  EXPECT_EQ(bad.err.rfind("error: --write-srdf ", 0), 0u) << bad.err;
  EXPECT_TRUE(bad.out.empty());
  EXPECT_FALSE(std::filesystem::exists(dir.file("no")));
}

// The SRDF shipped beside the real Panda is the one the command writes (the same pairs).
TEST(InspectCommand, TheShippedPandaSrdfIsTheSampledOne) {
  test::TempDir dir;
  const std::string srdf = dir.file("p.srdf");
  const auto r = test::run_nullspace("inspect '" + test::source_path("robots/real/panda_arm.urdf") +
                                     "' --write-srdf '" + srdf + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(read_srdf_disabled_collisions(srdf),
            read_srdf_disabled_collisions(test::source_path("robots/real/panda_arm.srdf")));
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
