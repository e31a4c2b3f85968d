// URDF loading: the model's structure, the real-world quirks, and bad input.
#include <gtest/gtest.h>

#include <fstream>

#include "nullspace/models/error.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/models/robot_model.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

std::string wrap(const std::string& body) {
  return "<?xml version=\"1.0\"?>\n<robot name=\"t\">\n" + body + "</robot>\n";
}

const char* kTwoLinks = R"(  <link name="a"/>
  <link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
)";

// Expects loading to fail with a message that contains every fragment.
void expect_error(const std::string& xml, std::initializer_list<std::string> fragments) {
  try {
    RobotModel::from_urdf_string(xml, "bad.urdf");
    FAIL() << "no error for:\n" << xml;
  } catch (const ModelError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_EQ(what.rfind("bad.urdf", 0), 0u) << what;
    for (const auto& f : fragments)
      EXPECT_NE(what.find(f), std::string::npos) << "'" << f << "' not in: " << what;
  }
}

TEST(UrdfLoader, MinimalRobot) {
  const RobotModel m = RobotModel::from_urdf_string(wrap(kTwoLinks), "t.urdf");
  EXPECT_EQ(m.dof(), 1);
  EXPECT_EQ(m.num_bodies(), 2);
  EXPECT_EQ(m.joints()[0].name, "j");
  EXPECT_DOUBLE_EQ(m.joints()[0].upper, 1.0);
  EXPECT_EQ(m.frames()[m.default_tip_frame()].name, "b");
}

TEST(UrdfLoader, MissingFile) {
  EXPECT_THROW(RobotModel::from_urdf_file("/nonexistent/robot.urdf"), ModelError);
  try {
    RobotModel::from_urdf_file("/nonexistent/robot.urdf");
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.urdf"), std::string::npos);
  }
}

TEST(UrdfLoader, MalformedXmlNamesLine) {
  expect_error("<robot name=\"x\">\n<link name=\"a\">\n</robot>", {"bad.urdf:", "malformed XML"});
}

// Found by fuzzing (tests/fuzz/regressions/urdf/): an attribute value with a newline made a
// two-line message; a multi-byte character cut short by the end of the text made TinyXML read
// past its buffer.
TEST(UrdfLoader, MessagesStayOneLineWhateverTheyQuote) {
  expect_error(wrap(R"(  <link name="a"><inertial><mass value="1
2"/></inertial></link>
)"),
               {"\\n", "expected 1 number"});
}

TEST(UrdfLoader, TextThatIsNotUtf8IsRefusedBeforeParsing) {
  expect_error(wrap(kTwoLinks) + "<!-- \xCE", {"byte", "not UTF-8"});
  expect_error(wrap("  <link name=\"\xC0\xAF\"/>\n"), {"not UTF-8"});      // an overlong form
  expect_error(wrap("  <link name=\"\xED\xA0\x80\"/>\n"), {"not UTF-8"});  // a surrogate
  EXPECT_NO_THROW(RobotModel::from_urdf_string(
      wrap("  <link name=\"\xCE\xB1-\xE2\x82\xAC-\xF0\x9F\xA4\x96\"/>\n"), "ok.urdf"));
}

TEST(InputError, ControlCharactersAreEscapedAndLongMessagesKeepTheirEnd) {
  EXPECT_STREQ(InputError("a\nb\tc\x01"
                          "d\re")
                   .what(),
               "a\\nb\\tc\\x01d\\re");
  const std::string long_text = "file: " + std::string(5000, 'x') + "\xCE\xB1 (expected the end)";
  const std::string what = InputError(long_text).what();
  EXPECT_LE(what.size(), InputError::kMaxLength);
  EXPECT_EQ(what.rfind("file: xxx", 0), 0u);
  EXPECT_NE(what.find(" ... "), std::string::npos);
  EXPECT_EQ(what.substr(what.size() - 18), "(expected the end)");
}

TEST(UrdfLoader, NotARobot) {
  expect_error("<model/>", {"<robot>"});
}

TEST(UrdfLoader, MissingParentOrChild) {
  expect_error(wrap(R"(<link name="a"/><link name="b"/>
<joint name="j" type="fixed"><parent link="nope"/><child link="b"/></joint>)"),
               {"joint 'j'", "parent link 'nope' does not exist", "bad.urdf:4:"});
  expect_error(wrap(R"(<link name="a"/><link name="b"/>
<joint name="j" type="fixed"><parent link="a"/><child link="ghost"/></joint>)"),
               {"joint 'j'", "child link 'ghost'"});
}

TEST(UrdfLoader, KinematicLoop) {
  expect_error(wrap(R"(<link name="a"/><link name="b"/><link name="c"/>
<joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>
<joint name="j2" type="fixed"><parent link="b"/><child link="c"/></joint>
<joint name="j3" type="fixed"><parent link="c"/><child link="b"/></joint>)"),
               {"joint 'j3'", "loop"});
  expect_error(wrap(R"(<link name="a"/><link name="b"/>
<joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>
<joint name="j2" type="fixed"><parent link="b"/><child link="a"/></joint>)"),
               {"loop"});
}

TEST(UrdfLoader, RevoluteWithoutLimits) {
  expect_error(wrap(R"(<link name="a"/><link name="b"/>
<joint name="elbow" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint>)"),
               {"joint 'elbow'", "<limit"});
}

TEST(UrdfLoader, NonNumericAndNonFiniteValues) {
  expect_error(wrap(R"(<link name="a"/><link name="b"/>
<joint name="j" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 zero 0"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>)"),
               {"joint 'j'", "'zero' is not a number"});
  expect_error(wrap(R"(<link name="a"/><link name="b"/>
<joint name="j" type="revolute"><parent link="a"/><child link="b"/>
<limit lower="-1" upper="inf" effort="1" velocity="1"/></joint>)"),
               {"joint 'j'", "not finite"});
  expect_error(
      wrap(
          R"(<link name="a"><inertial><mass value="nan"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>)"),
      {"link 'a'", "not finite"});
  expect_error(
      wrap(
          R"(<link name="a"><collision><origin xyz="0 0"/><geometry><sphere radius="0.1"/></geometry></collision></link>)"),
      {"link 'a'", "expected 3 numbers, got 2"});
}

TEST(UrdfLoader, NegativeMass) {
  expect_error(
      wrap(
          R"(<link name="a"><inertial><mass value="-2"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>)"),
      {"link 'a'", "negative mass"});
}

TEST(UrdfLoader, OtherBadInput) {
  expect_error(wrap(R"(<link name="a"/><link name="a"/>)"), {"link 'a'", "defined twice"});
  expect_error(wrap(R"(<link name="a"/><link name="b"/>
<joint name="j" type="floating"><parent link="a"/><child link="b"/></joint>)"),
               {"floating", "not supported"});
  expect_error(wrap(R"(<link name="a"/><link name="b"/>
<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>)"),
               {"axis is zero"});
  expect_error(wrap(R"(<link name="a"/><link name="b"/>
<joint name="j" type="revolute"><parent link="a"/><child link="b"/>
<limit lower="1" upper="-1" effort="1" velocity="1"/></joint>)"),
               {"lower limit"});
  expect_error(
      wrap(R"(<link name="a"><collision><geometry><sphere radius="-1"/></geometry></collision></link>)"),
      {"must be positive"});
  expect_error(wrap(R"(<link name="a"/><link name="b"/>)"), {"root links"});
}

TEST(UrdfLoader, FixedJointsAreMergedAndOrderFollowsTheFile) {
  // A tree: base → (fixed) mount → j_left → left; mount → j_right → right, with a tool
  // fixed to left. Joint order must follow the file, fixed links become frames.
  const std::string xml = wrap(R"(
  <link name="base"><inertial><mass value="2"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="mount"><inertial><origin xyz="0 0 0.5"/><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="left"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="right"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="tool"/>
  <joint name="fix" type="fixed"><parent link="base"/><child link="mount"/><origin xyz="0 0 1"/></joint>
  <joint name="j_left" type="revolute"><parent link="mount"/><child link="left"/><origin xyz="0 0.2 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j_right" type="continuous"><parent link="mount"/><child link="right"/><origin xyz="0 -0.2 0"/><axis xyz="0 1 0"/></joint>
  <joint name="tool_fix" type="fixed"><parent link="left"/><child link="tool"/><origin xyz="0 0 0.3"/></joint>
)");
  const RobotModel m = RobotModel::from_urdf_string(xml, "tree.urdf");
  ASSERT_EQ(m.dof(), 2);
  EXPECT_EQ(m.joints()[0].name, "j_left");
  EXPECT_EQ(m.joints()[1].name, "j_right");
  EXPECT_EQ(m.joints()[1].type, JointType::Continuous);
  EXPECT_EQ(m.num_bodies(), 3);
  EXPECT_NEAR(m.bodies()[0].inertia.m, 3.0, 1e-15);      // base + mount merged
  EXPECT_NEAR(m.bodies()[0].inertia.h.z(), 1.5, 1e-15);  // mount COM at z = 1.5
  const int tool = m.frame_index("tool");
  ASSERT_GE(tool, 0);
  EXPECT_EQ(m.frames()[tool].body, 1);
  EXPECT_EQ(m.default_tip_frame(), -1);  // two actuated leaves
  RobotData d(m);
  forward_kinematics(m, d, Eigen::Vector2d(0.0, 0.0));
  EXPECT_LT((frame_pose(m, d, tool).p - Eigen::Vector3d(0, 0.2, 1.3)).norm(), 1e-15);
  // The tool link has no collision geometry and no children: nothing generated for it; the
  // links with a skeleton get capsules and a warning naming them.
  for (const auto& s : m.collision_shapes()) EXPECT_TRUE(s.generated);
  bool warned_left = false;
  for (const auto& w : m.warnings()) warned_left |= w.find("link 'left'") != std::string::npos;
  EXPECT_TRUE(warned_left);
}

TEST(UrdfLoader, CylindersBecomeCapsules) {
  const std::string xml = wrap(
      R"(<link name="a"><collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.05" length="0.4"/></geometry></collision>
<collision><geometry><box size="0.1 0.2 0.3"/></geometry></collision></link>)");
  const RobotModel m = RobotModel::from_urdf_string(xml, "t.urdf");
  ASSERT_EQ(m.collision_shapes().size(), 2u);
  EXPECT_EQ(m.collision_shapes()[0].type, CollisionShape::Type::Capsule);
  EXPECT_DOUBLE_EQ(m.collision_shapes()[0].length, 0.4);
  EXPECT_DOUBLE_EQ(m.collision_shapes()[0].X_BS.p.z(), 0.2);
  EXPECT_EQ(m.collision_shapes()[1].type, CollisionShape::Type::Box);
  EXPECT_DOUBLE_EQ(m.collision_shapes()[1].half_extents.y(), 0.1);
  EXPECT_TRUE(m.warnings().empty());
}

class RealRobotTest : public ::testing::TestWithParam<std::string> {};

TEST_P(RealRobotTest, LoadsWithWarningsNotErrors) {
  const RobotModel m = test::load_robot(GetParam());
  EXPECT_EQ(m.dof(), 7);
  EXPECT_FALSE(m.collision_shapes().empty());
  for (int b = 1; b < m.num_bodies(); ++b) {
    bool covered = false;
    for (const auto& s : m.collision_shapes()) covered |= s.body == b;
    EXPECT_TRUE(covered) << "body " << m.bodies()[b].name << " has no collision shape";
  }
}

INSTANTIATE_TEST_SUITE_P(Real, RealRobotTest, ::testing::ValuesIn(test::real_robots()),
                         test::robot_test_name<::testing::TestParamInfo<std::string>>);

TEST(UrdfLoader, LinksWithoutCollisionGeometryGetSkeletonCapsulesWithAWarning) {
  // The iiwa 14 gives meshes only as <visual>: its links get capsules along their skeleton, and
  // a warning names each.
  const RobotModel m = RobotModel::from_urdf_file(test::real_robot_path("iiwa14.urdf"));
  int generated = 0;
  for (const auto& s : m.collision_shapes()) generated += s.generated;
  EXPECT_GT(generated, 0);
  bool named = false;
  for (const auto& w : m.warnings()) named |= w.find("link 'link3'") != std::string::npos;
  EXPECT_TRUE(named);
}

TEST(UrdfLoader, SpherizedPandaKeepsEverySphere) {
  const RobotModel m = RobotModel::from_urdf_file(test::mbm_path("panda_spherized.urdf"));
  int spheres = 0;
  for (const auto& s : m.collision_shapes())
    spheres += s.type == CollisionShape::Type::Sphere && !s.generated;
  EXPECT_EQ(spheres, 59);
}

}  // namespace
}  // namespace nullspace
