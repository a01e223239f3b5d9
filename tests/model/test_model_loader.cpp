// The loader builds the project's youBot as documented (docs/robot-model.md) and rejects
// descriptions and parameter files it cannot honour, with a message naming what is wrong.

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "random_state.hpp"
#include "rhid/common/error.hpp"
#include "rhid/model/algorithms.hpp"

using namespace rhid;

namespace {

const std::string kUrdf = test::sourcePath("configs/robots/youbot.urdf");

std::string writeTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ModelLoader, BuildsTheEightDofYoubot) {
  const Model m = loadModel(kUrdf, "nominal");
  EXPECT_EQ(m.name, "youbot");
  const char* joints[kNv] = {"base_x", "base_y", "base_yaw", "arm_joint_1", "arm_joint_2",
                             "arm_joint_3", "arm_joint_4", "arm_joint_5"};
  for (int i = 0; i < kNv; ++i) EXPECT_EQ(m.bodies[i].joint_name, joints[i]);
  // Nominal total: base 22 + 4 wheels 0.4 + plate 1 + arm 6.474 + palm 0.1 + fingers 0.02.
  EXPECT_NEAR(m.totalMass(), 22 + 1.6 + 1.0 + 6.474 + 0.1 + 0.02, 1e-12);
  EXPECT_NEAR(m.base.wheel_radius, 0.0475, 1e-12);
  EXPECT_NEAR(m.base.half_length, 0.235, 1e-12);
  EXPECT_NEAR(m.base.half_width, 0.15, 1e-12);
  EXPECT_NEAR(m.limits[4].upper, 2.70526, 1e-12);
  EXPECT_NEAR(m.limits[7].effort, 1.0, 1e-12);
  EXPECT_TRUE(m.hasFrame("end_effector"));
  EXPECT_EQ(m.armature, VecN::Zero());
}

TEST(ModelLoader, CandlePoseEndEffectorHeight) {
  // Arm straight up: EE = base height 0.0815 + mount 0.046 + 0.096 + 0.019 + 0.155 + 0.135 + 0.13 + 0.064.
  const Model m = loadModel(kUrdf, "nominal");
  Data d(m);
  VecN q;
  q << 0, 0, 0, 2.96706, 1.134464, -2.548181, 1.788962, 2.923426;
  forwardKinematics(m, d, q);
  const Pose ee = framePose(m, d, m.frameIndex("end_effector"));
  EXPECT_NEAR(ee.p.z(), 0.0815 + 0.046 + 0.096 + 0.019 + 0.155 + 0.135 + 0.13 + 0.064, 1e-9);
  EXPECT_NEAR(ee.p.y(), 0.0, 1e-9);
  EXPECT_NEAR(ee.p.x(), 0.143 + 0.024 + 0.033 + 0.002, 1e-9);  // joint-5 offset -0.002 flips with the arm
}

TEST(ModelLoader, TrueSetDiffersFromNominalAsDocumented) {
  const Model nominal = loadModel(kUrdf, "nominal");
  const Model truth = loadModel(kUrdf, "true");
  // Per-body mass changes of the arm are real but capped at 20 %.
  double max_ratio = 0;
  for (int i = 3; i < kNv; ++i)
    max_ratio = std::max(max_ratio, std::abs(truth.bodies[i].inertial.mass / nominal.bodies[i].inertial.mass - 1));
  EXPECT_GT(max_ratio, 0.1);
  EXPECT_LE(max_ratio, 0.2 + 1e-9);
  EXPECT_GT(truth.armature[3], 0.02);  // 1e-6 kg m^2 x 156^2
  EXPECT_GT(truth.actuation[3].coulomb_friction, 0.0);
}

TEST(ModelLoader, PayloadAddsItsMassToTheEndEffectorBody) {
  RobotParameters p = loadParameters(resolveParameterFile(kUrdf, "nominal"));
  p.payload = Payload{"end_effector", {0.2, Vec3::Zero(), Mat3::Identity() * 1e-5}};
  const Model m = loadModel(kUrdf, p);
  const Model n = loadModel(kUrdf, "nominal");
  EXPECT_NEAR(m.bodies[7].inertial.mass - n.bodies[7].inertial.mass, 0.2, 1e-12);
  EXPECT_NEAR(m.totalMass() - n.totalMass(), 0.2, 1e-12);
}

TEST(ModelLoader, MissingFileIsNamed) {
  const std::string e = errorOf([] { loadModel("/nonexistent/robot.urdf", RobotParameters{}); });
  EXPECT_NE(e.find("/nonexistent/robot.urdf"), std::string::npos) << e;
}

TEST(ModelLoader, UnknownFrameListsTheKnownOnes) {
  const Model m = loadModel(kUrdf, "nominal");
  const std::string e = errorOf([&] { m.frameIndex("wrist"); });
  EXPECT_NE(e.find("\"wrist\""), std::string::npos) << e;
  EXPECT_NE(e.find("end_effector"), std::string::npos) << e;
}

TEST(ModelLoader, WrongNumberOfArmJointsIsReported) {
  const std::string e = errorOf([] { loadModel(kUrdf, RobotParameters{}, "arm_link_3"); });
  EXPECT_NE(e.find("expected 5 movable joints"), std::string::npos) << e;
  EXPECT_NE(e.find("found 3"), std::string::npos) << e;
}

TEST(ModelLoader, ParameterFileErrorsNameFileAndField) {
  const std::string base = R"("links": {}, "joints": {}, "payload": null)";
  struct Case {
    std::string text, expect;
  } cases[] = {
      {"{" + base + "}", "/name: expected this required field"},
      {R"({"name": "x", "links": {"arm_link_9": {"mass": 1, "com": [0,0,0], "inertia": [1,1,1,0,0,0]}}, "joints": {}, "payload": null})",
       "/links/arm_link_9: no link named"},
      {R"({"name": "x", "links": {"arm_link_2": {"mass": -1, "com": [0,0,0], "inertia": [1,1,1,0,0,0]}}, "joints": {}, "payload": null})",
       "/links/arm_link_2/mass: expected a mass of at least 1e-4 and at most 1000 kg"},
      {R"({"name": "x", "links": {"arm_link_2": {"mass": 1, "com": [0,0], "inertia": [1,1,1,0,0,0]}}, "joints": {}, "payload": null})",
       "/links/arm_link_2/com: expected an array of 3 numbers"},
      {R"({"name": "x", "links": {"arm_link_2": {"mass": 1, "com": [0,0,0], "inertia": [1,1,5,0,0,0]}}, "joints": {}, "payload": null})",
       "triangle inequality"},
      {R"({"name": "x", "links": {}, "joints": {"arm_joint_7": {"viscous_friction": 0, "coulomb_friction": 0, "rotor_inertia": 0, "gear_ratio": 1}}, "payload": null})",
       "/joints/arm_joint_7: no coordinate named"},
      {R"({"name": "x", "links": {}, "joints": {"arm_joint_1": {"viscous_friction": 0, "coulomb_friction": 0, "rotor_inertia": 0}}, "payload": null})",
       "/joints/arm_joint_1/gear_ratio: expected this required field"},
      {R"({"name": "x", "links": {}, "joints": {}, "payload": null, "colour": "red"})", "/colour: unknown field"},
      {R"({"name": "x", "links": {}, "joints": {"base_y": {"viscous_friction": 0, "coulomb_friction": 0, "rotor_inertia": 100, "gear_ratio": 100}}, "payload": null})",
       "/joints/base_y/rotor_inertia: expected 0 for a base coordinate"},
      {R"({"name": "x", "links": {}, "joints": {}})", "/payload: expected a payload object or null"},
      {R"({"name": "x", "links": {}, "joints": {}, "payload": {"link": "hand", "mass": 1, "com": [0,0,0], "inertia": [1,1,1,0,0,0]}})",
       "/payload/link: no link named \"hand\""},
      {R"({"name": "x", "links": [}, "joints": {}})", "malformed JSON"},
  };
  int k = 0;
  for (const auto& c : cases) {
    const std::string file = writeTemp("params_" + std::to_string(k++) + ".json", c.text);
    const std::string e = errorOf([&] { loadModel(kUrdf, loadParameters(file)); });
    EXPECT_NE(e.find(c.expect), std::string::npos) << "for " << c.text << "\n got: " << e;
    EXPECT_NE(e.find(file), std::string::npos) << e;
  }
}

}  // namespace

// The wheels' speed and effort limits bound the base (the scenario runner's speed report
// divides by the speed): a zero is refused at load, naming the wheel.
TEST(ModelLoader, WheelWithoutASpeedLimitIsRefused) {
  std::ifstream in(kUrdf);
  std::string urdf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t at = urdf.find("<limit effort=\"30\" velocity=\"10\"/>");
  ASSERT_NE(at, std::string::npos);
  urdf.replace(at, std::string("<limit effort=\"30\" velocity=\"10\"/>").size(), "<limit effort=\"30\" velocity=\"0\"/>");
  const std::string path = writeTemp("youbot_wheel_speed_0.urdf", urdf);
  const std::string e = errorOf([&] { loadModel(path, RobotParameters{}); });
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find("wheel \""), std::string::npos) << e;
  EXPECT_NE(e.find("both > 0"), std::string::npos) << e;
}

// urdfdom logs a "nan" or "inf" it cannot read and, for an <inertial>, goes on without it (the
// base lost its 22 kg): its errors are the loader's, on one line. Finite numbers out of any
// physical range urdfdom takes; the loader refuses them, naming the file and the link or joint.
TEST(ModelLoader, NonFiniteAndOutOfRangeUrdfNumbersAreRefused) {
  std::ifstream in(kUrdf);
  const std::string urdf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  struct Case {
    std::string from, to, expect;
  };
  const std::vector<Case> cases = {
      {"<mass value=\"22.0\"/>", "<mass value=\"nan\"/>", "not a valid URDF: Inertial: mass [nan] is not a float"},
      {"<mass value=\"22.0\"/>", "<mass value=\"1e300\"/>",
       "link \"base_link\": expected an <inertial> with a finite mass of at least 0 and at most 1000 kg"},
      {"<mass value=\"22.0\"/>", "<mass value=\"-22.0\"/>", "link \"base_link\": expected an <inertial>"},
      {"ixx=\"0.166204\"", "ixx=\"1e300\"", "finite inertia entries of at most 1e4"},
      {"ixx=\"0.166204\"", "ixx=\"inf\"", "not a valid URDF: Inertial: inertia element ixx is not a valid double"},
      {"upper=\"2.70526\"", "upper=\"nan\"", "not a valid URDF: upper value (nan) is not a valid float"},
      {"upper=\"2.70526\"", "upper=\"-1\"", "joint \"arm_joint_2\": expected <limit> with finite lower < upper"},
      {"effort=\"9.5\" velocity=\"1.570796\"", "effort=\"inf\" velocity=\"1.570796\"",
       "not a valid URDF: effort value (inf) is not a valid float"},
      // A joint off the arm chain (a finger) is held at 0 clamped into its limits: they must be
      // an interval.
      {"lower=\"0\" upper=\"0.0115\"", "lower=\"0.02\" upper=\"0.0115\"",
       "joint \"gripper_finger_joint_l\": expected <limit> with finite lower <= upper"},
      // Numbers urdfdom parses but no robot has (each was accepted and ran: a zero axis gave NaN
      // torques, a 1e6 m box an exploding plant).
      {"<origin xyz=\"0.033 0 0.019\" rpy=\"0 -1.134464 0\"/>\n    <axis xyz=\"0 1 0\"/>",
       "<origin xyz=\"0.033 0 0.019\" rpy=\"0 -1.134464 0\"/>\n    <axis xyz=\"0 0 0\"/>",
       "joint \"arm_joint_2\": expected an <axis> of non-zero length"},
      {"ixx=\"0.166204\"", "ixx=\"-0.166204\"", "link \"base_link\": expected an <inertial> whose inertia is positive semi-definite"},
      {"ixx=\"0.166204\" ixy=\"0\"", "ixx=\"0.166204\" ixy=\"0.3\"", "positive semi-definite and obeys the triangle"},
      {"<box size=\"0.249 0.322 0.048\"/>", "<box size=\"0 0.322 0.048\"/>",
       "expected a <box> size of at least 1e-6 and at most 100 m in its <collision>"},
      {"<box size=\"0.249 0.322 0.048\"/>", "<box size=\"1e6 1e6 1e6\"/>", "expected a <box> size of at least 1e-6"},
      {"xyz=\"0.033 0 0.019\"", "xyz=\"0.033 0 1e5\"", "joint \"arm_joint_2\": expected an <origin> within 100 m"},
      {"effort=\"9.5\" velocity=\"1.570796\"", "effort=\"1e300\" velocity=\"1.570796\"",
       "expected <limit> lower and upper within +-1000 and effort and velocity of at most 1e6"},
      {"lower=\"0.0\" upper=\"2.70526\"", "lower=\"-1e9\" upper=\"2.70526\"", "lower and upper within +-1000"},
  };
  int k = 0;
  for (const Case& c : cases) {
    std::string text = urdf;
    const std::size_t at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    text.replace(at, c.from.size(), c.to);
    const std::string path = writeTemp("youbot_non_finite_" + std::to_string(k++) + ".urdf", text);
    const std::string e = errorOf([&] { loadModel(path, RobotParameters{}); });
    EXPECT_NE(e.find(path), std::string::npos) << c.to << ": " << e;
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.to << ": " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
}
