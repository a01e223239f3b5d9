// The mission loader: the shipped example loads with the schedule of Fig. 9; every kind of bad
// input gives one message that names the file, the line of the offending value, its JSON
// pointer and what was expected.

#include <gtest/gtest.h>

#include <functional>
#include <regex>

#include "mission_test_support.hpp"

using namespace rhid;
using namespace rhid::mission;
using rhid::test::ordered_json;

namespace {

constexpr MissionTime s(double seconds) { return static_cast<MissionTime>(seconds * 1000.0 + 0.5) * kTickNs; }

TEST(MissionLoader, TheExampleLoadsWithTheScheduleOfFig9) {
  const Mission m = loadMission(test::exampleMissionPath());
  EXPECT_EQ(m.name, "example_pick_and_place");
  ASSERT_EQ(m.robots.size(), 2u);
  EXPECT_EQ(m.duration(), s(74.0));
  const RobotSpec& r1 = m.robots[0];
  const RobotSpec& r2 = m.robots[1];
  EXPECT_EQ(r1.id, "robot1");
  EXPECT_EQ(r2.robot_id, 2);
  ASSERT_EQ(r1.states.size(), 5u);
  ASSERT_EQ(r2.states.size(), 7u);
  // t_0 = previous t_0 + t_d + t_w, or absolute (E).
  const double r1_t0[] = {0, 13, 19, 23, 51};
  for (int k = 0; k < 5; ++k) EXPECT_EQ(r1.states[k].t0, s(r1_t0[k])) << r1.states[k].id;
  const double r2_t0[] = {0, 26, 38, 44, 48, 53, 68};
  for (int k = 0; k < 7; ++k) EXPECT_EQ(r2.states[k].t0, s(r2_t0[k])) << r2.states[k].id;
  EXPECT_TRUE(r1.states[4].absolute_start);
  EXPECT_EQ(r1.states[3].window_end, s(51.0));  // D's idle lasts until E's absolute start
  // Gripper states have no target; motion states have their stack and target.
  EXPECT_FALSE(r1.states[4].has_target);
  EXPECT_TRUE(r1.states[0].has_target);
  EXPECT_EQ(r1.states[0].num_tasks, 4);
  EXPECT_EQ(r1.states[0].tasks[0], TaskKind::kJointLimits);
  EXPECT_EQ(r1.states[0].tasks[3], TaskKind::kPosition);
  EXPECT_TRUE(r1.states[0].regulates_orientation);
  EXPECT_EQ(m.frames[r1.states[2].target.frame].name, "robot1/gripper");
  EXPECT_EQ(m.frames[r1.states[2].target.frame].kind, FrameKind::kGripper);
  EXPECT_EQ(r1.states[2].target.offset.axes, OffsetAxes::kWorld);
  // Guards resolved to indices.
  const Guard& h = r2.states[2].guards.at(0);
  EXPECT_EQ(h.robot, 0);
  EXPECT_EQ(h.state, 3);
  EXPECT_EQ(h.condition, StateCondition::kReached);
  EXPECT_EQ(r2.states[3].guards.at(0).on_timeout, TimeoutAction::kAbort);
  const Guard& e = r1.states[4].guards.at(0);
  EXPECT_EQ(e.kind, GuardKind::kGripper);
  EXPECT_TRUE(e.gripper_closed);
  EXPECT_EQ(r1.states[1].gripper.at(0).at, s(4.5));
  EXPECT_EQ(m.frames[r1.states[1].gripper.at(0).object].name, "object");
  EXPECT_TRUE(r1.urdf.is_absolute() || std::filesystem::exists(r1.urdf));
}

TEST(MissionLoader, TimesAddUpInIntegerTicksWithoutDrift) {
  // 300 states of t_d = 0.1 s and t_w = 0.2 s: in floating point 0.1 + 0.2 != 0.3.
  ordered_json m = test::exampleMission();
  ordered_json& states = m["robots"]["robot1"]["states"];
  ordered_json a = states[0];
  states = ordered_json::array();
  for (int k = 0; k < 300; ++k) {
    std::string id = "S";
    id += std::to_string(k);
    a["id"] = id;
    a["t_d"] = 0.1;
    a["t_w"] = 0.2;
    states.push_back(a);
  }
  m["robots"]["robot2"]["states"][2].erase("guards");
  m["robots"]["robot2"]["states"][3].erase("guards");
  m["robots"]["robot2"]["states"][5].erase("guards");
  const Mission mission = loadMission(test::writeMission("drift.json", m));
  for (int k = 0; k < 300; ++k) EXPECT_EQ(mission.robots[0].states[k].t0, k * 300 * kTickNs) << k;
}

struct BadCase {
  std::string name;
  std::function<void(ordered_json&)> mutate;
  std::string pointer;      // the JSON pointer the message must name
  std::string expectation;  // a part of what the message says was expected
  std::string line_has;     // the line the message names must contain this
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

ordered_json& r1(ordered_json& m, int state) { return m["robots"]["robot1"]["states"][state]; }
ordered_json& r2(ordered_json& m, int state) { return m["robots"]["robot2"]["states"][state]; }

std::vector<BadCase> badCases() {
  return {
      {"missing_urdf", [](ordered_json& m) { m["robots"]["robot1"]["urdf"] = "/nonexistent/youbot.urdf"; },
       "/robots/robot1/urdf", "an existing robot description file (/nonexistent/youbot.urdf: it does not exist)", "\"urdf\""},
      // A name longer than the file system takes (a filesystem_error once escaped the loader).
      {"urdf_name_too_long", [](ordered_json& m) { m["robots"]["robot1"]["urdf"] = std::string(300, 'y') + ".urdf"; },
       "/robots/robot1/urdf", "an existing robot description file (", "\"urdf\""},
      // Finite but absurd: a frame 1e308 m away, an angle of 1e20 rad (both once passed as
      // "feasible").
      {"frame_far_away", [](ordered_json& m) { m["frames"]["bin"]["nominal_pose"]["xyz"][0] = 1e308; },
       "/frames/bin/nominal_pose/xyz", "each within 1000 m of the origin", "\"xyz\""},
      {"angle_beyond_a_turn", [](ordered_json& m) { m["frames"]["bin"]["nominal_pose"]["rpy"][2] = 1e20; },
       "/frames/bin/nominal_pose/rpy", "each within [-2 pi, 2 pi]", "\"rpy\""},
      {"start_far_away", [](ordered_json& m) { m["robots"]["robot1"]["start"]["q"][1] = 1e308; },
       "/robots/robot1/start/q", "a base x and y within 1000 m of the origin", "\"q\""},
      {"urdf_is_a_directory", [](ordered_json& m) { m["robots"]["robot2"]["urdf"] = "."; }, "/robots/robot2/urdf",
       "an existing robot description file (", "\"urdf\""},
      {"robot_id_zero", [](ordered_json& m) { m["robots"]["robot1"]["robot_id"] = 0; }, "/robots/robot1/robot_id",
       "an integer from 1 to 999", "\"robot_id\""},
      {"robot_id_that_wraps_around", [](ordered_json& m) { m["robots"]["robot2"]["robot_id"] = 4294967298LL; },
       "/robots/robot2/robot_id", "an integer from 1 to 999, got the number 4294967298", "\"robot_id\""},
      {"missing_field", [](ordered_json& m) { r1(m, 0).erase("t_d"); }, "/robots/robot1/states/0/t_d",
       "this required field (it is missing)", "{"},
      {"unknown_field", [](ordered_json& m) { r1(m, 1)["t_D"] = 4.0; }, "/robots/robot1/states/1/t_D",
       "unknown field \"t_D\" (expected one of: id, description, t_0, tasks, target, t_d, t_w, gripper, guards)", "\"t_D\""},
      {"unknown_top_level_field", [](ordered_json& m) { m["robot"] = ordered_json::object(); }, "/robot",
       "unknown field \"robot\"", "\"robot\""},
      {"wrong_type", [](ordered_json& m) { r1(m, 0)["t_d"] = "12"; }, "/robots/robot1/states/0/t_d", "expected a number, got the string \"12\"",
       "\"t_d\""},
      {"negative_time", [](ordered_json& m) { r1(m, 2)["t_w"] = -1.0; }, "/robots/robot1/states/2/t_w",
       "expected a time in seconds >= 0, got the number -1", "\"t_w\""},
      // Positive, on the grid, but below one tick: it rounded to 0 and passed validation.
      {"t_d_below_a_tick", [](ordered_json& m) { r1(m, 0)["t_d"] = 1e-12; }, "/robots/robot1/states/0/t_d",
       "a time in seconds of at least 0.001 (one mission tick)", "1e-12"},
      {"zero_t_d", [](ordered_json& m) { r2(m, 0)["t_d"] = 0; }, "/robots/robot2/states/0/t_d", "expected a time in seconds > 0",
       "\"t_d\""},
      {"time_off_the_clock_grid", [](ordered_json& m) { r1(m, 0)["t_w"] = 0.0005; }, "/robots/robot1/states/0/t_w",
       "a multiple of 0.001 s (the 1 kHz mission clock)", "\"t_w\""},
      {"wrong_format", [](ordered_json& m) { m["format"] = "rhid-mission-2"; }, "/format", "expected \"rhid-mission-1\"",
       "\"format\""},
      {"unknown_task", [](ordered_json& m) { r1(m, 0)["tasks"][1] = "obstacle"; }, "/robots/robot1/states/0/tasks/1",
       "got the unknown task \"obstacle\"", "\"obstacle\""},
      {"duplicate_task", [](ordered_json& m) { r1(m, 0)["tasks"][1] = "joint_limits"; }, "/robots/robot1/states/0/tasks/1",
       "expected each task once", "\"joint_limits\""},
      {"target_without_position_task",
       [](ordered_json& m) { r1(m, 0)["tasks"] = ordered_json::array({"joint_limits", "orientation"}); },
       "/robots/robot1/states/0/tasks", "\"position\" in the task stack", "\"tasks\""},
      {"unknown_frame", [](ordered_json& m) { r1(m, 3)["target"]["frame"] = "meeting"; },
       "/robots/robot1/states/3/target/frame", "a frame of the mission (", "\"meeting\""},
      {"unknown_robot_gripper_frame", [](ordered_json& m) { r2(m, 2)["target"]["frame"] = "robot3/gripper"; },
       "/robots/robot2/states/2/target/frame", "robot1/gripper, robot2/gripper", "\"robot3/gripper\""},
      {"rpy_without_orientation_task",
       [](ordered_json& m) { r1(m, 0)["tasks"] = ordered_json::array({"joint_limits", "obstacles", "position"}); },
       "/robots/robot1/states/0/target/rpy", "the orientation is not regulated in this state", "\"rpy\""},
      {"tasks_in_a_state_without_target", [](ordered_json& m) { r1(m, 4)["tasks"] = ordered_json::array({"position"}); },
       "/robots/robot1/states/4/tasks", "no task stack in a state without a target", "\"tasks\""},
      {"target_without_tasks", [](ordered_json& m) { r1(m, 0).erase("tasks"); }, "/robots/robot1/states/0/tasks",
       "the task stack of this motion state", "{"},
      {"duplicate_state_id", [](ordered_json& m) { r2(m, 3)["id"] = "G"; }, "/robots/robot2/states/3/id",
       "a state id not used before in robot2's states (\"G\" is also /robots/robot2/states/1)", "\"G\""},
      {"guard_on_unknown_robot", [](ordered_json& m) { r2(m, 2)["guards"][0]["robot"] = "robot3"; },
       "/robots/robot2/states/2/guards/0/robot", "a robot of the mission (robot1, robot2)", "\"robot3\""},
      {"guard_on_itself", [](ordered_json& m) { r2(m, 2)["guards"][0]["robot"] = "robot2"; },
       "/robots/robot2/states/2/guards/0/robot", "another robot: a guard on robot2's own status can never change", "\"robot2\""},
      {"guard_on_unknown_state", [](ordered_json& m) { r2(m, 2)["guards"][0]["state"] = "Z"; },
       "/robots/robot2/states/2/guards/0/state", "expected a state of robot1 (A, B, C, D, E), got \"Z\"", "\"Z\""},
      {"guard_that_can_never_fire",
       [](ordered_json& m) {
         r2(m, 2)["guards"][0]["state"] = "E";  // E is reached at 52 s; H's guard expires at 39 s
       },
       "/robots/robot2/states/2/guards/0",
       "expected a guard that can fire: robot1 state \"E\" is reached at 52 s at the earliest, after this guard's timeout "
       "expires at 39 s",
       "{"},
      {"gripper_guard_that_can_never_fire",
       [](ordered_json& m) {
         r1(m, 0)["guards"] = ordered_json::array(
             {{{"robot", "robot2"}, {"gripper", "closed"}, {"timeout", 1.0}, {"on_timeout", "hold"}}});
       },
       "/robots/robot1/states/0/guards/0", "robot2's gripper is closed at 49 s at the earliest, after this guard's timeout expires at 1 s",
       "{"},
      // E waits for K to start, K waits for E to reach its target: each guard could fire by the
      // schedule alone, but neither state can start before the other (accepted before).
      {"guards_waiting_on_each_other",
       [](ordered_json& m) {
         r1(m, 4)["guards"].push_back(
             {{"robot", "robot2"}, {"state", "K"}, {"condition", "started"}, {"timeout", 2.0}, {"on_timeout", "hold"}});
         r1(m, 4)["gripper"][0]["at"] = 0.5;  // still inside the window when the start is 2 s late
       },
       "/robots/robot1/states/4/guards/1",
       "expected guards that do not wait on each other in a circle: robot1 state \"E\" waits for robot2 state \"K\", "
       "robot2 state \"K\" waits for robot1 state \"E\"; none of them can start before a guard times out",
       "{"},
      {"guard_timeout_longer_than_the_idle_time", [](ordered_json& m) { r2(m, 3)["guards"][0]["timeout"] = 1.5; },
       "/robots/robot2/states/3/guards/0/timeout", "expected a timeout <= 1 s (the state's idle time after t_d), got 1.5 s",
       "\"timeout\""},
      {"overlapping_windows", [](ordered_json& m) { r1(m, 4)["t_0"] = 30.0; }, "/robots/robot1/states/4/t_0",
       "expected t_0 >= 40 s (the end of state \"D\": t_0 23 s + t_d 15 s + t_w 2 s), got 30 s: the windows would overlap",
       "\"t_0\""},
      {"negative_t0", [](ordered_json& m) { r1(m, 4)["t_0"] = -3.0; }, "/robots/robot1/states/4/t_0",
       "expected a time in seconds >= 0", "\"t_0\""},
      {"huge_time", [](ordered_json& m) { r2(m, 1)["t_d"] = 1e7; }, "/robots/robot2/states/1/t_d",
       "a time in seconds of at most 1e6", "\"t_d\""},
      {"gripper_action_after_the_state", [](ordered_json& m) { r1(m, 1)["gripper"][0]["at"] = 6.0; },
       "/robots/robot1/states/1/gripper/0/at", "a time within the state: 0 <= at < t_d + t_w = 6 s", "\"at\""},
      {"gripper_actions_out_of_order",
       [](ordered_json& m) { r1(m, 1)["gripper"].push_back({{"at", 1.0}, {"action", "open"}}); },
       "/robots/robot1/states/1/gripper/1/at", "gripper actions in strictly increasing time (the previous one is at 4.5 s)",
       "\"at\": 1.0"},
      {"gripper_action_pushed_out_by_a_guard_delay", [](ordered_json& m) { r1(m, 4)["gripper"][0]["at"] = 2.5; },
       "/robots/robot1/states/4/gripper/0/at",
       "expected at + the longest guard timeout (1 s) < the state's window (3 s), got at 2.5 s", "\"at\""},
      {"open_with_an_object", [](ordered_json& m) { r1(m, 4)["gripper"][0]["object"] = "object"; },
       "/robots/robot1/states/4/gripper/0/object", "no object on an open action", "\"object\""},
      {"grasp_of_a_fixed_frame", [](ordered_json& m) { r1(m, 1)["gripper"][0]["object"] = "meeting_point"; },
       "/robots/robot1/states/1/gripper/0/object", "a tracked frame of the mission (bin, object)", "\"meeting_point\""},
      {"start_q_of_seven_values", [](ordered_json& m) { m["robots"]["robot1"]["start"]["q"].erase(7); },
       "/robots/robot1/start/q", "8 numbers [x, y, yaw, q1, q2, q3, q4, q5]", "\"q\""},
      {"duplicate_robot_id", [](ordered_json& m) { m["robots"]["robot2"]["robot_id"] = 1; }, "/robots/robot2/robot_id",
       "a robot_id not used by another robot (\"robot1\" has 1)", "\"robot_id\""},
      {"tracked_frame_with_a_fixed_pose",
       [](ordered_json& m) {
         m["frames"]["bin"]["pose"] = m["frames"]["bin"]["nominal_pose"];
         m["frames"]["bin"].erase("nominal_pose");
       },
       "/frames/bin/pose", "unknown field \"pose\" (expected one of: kind, description, nominal_pose)", "\"pose\""},
      {"unknown_frame_kind", [](ordered_json& m) { m["frames"]["bin"]["kind"] = "mocap"; }, "/frames/bin/kind",
       "expected one of \"tracked\", \"fixed\", got the string \"mocap\"", "\"mocap\""},
      {"bad_robot_name",
       [](ordered_json& m) {
         ordered_json robots = ordered_json::object();
         for (auto& [k, v] : m["robots"].items()) robots[k == "robot2" ? "robot 2" : k] = v;
         m["robots"] = robots;
       },
       "/robots/robot 2", "a robot id must be a name of letters, digits", "\"robot 2\""},
      {"no_states", [](ordered_json& m) { m["robots"]["robot2"]["states"] = ordered_json::array(); },
       "/robots/robot2/states", "at least one state", "\"states\""},
      {"guard_on_both_a_state_and_a_gripper", [](ordered_json& m) { r2(m, 2)["guards"][0]["gripper"] = "closed"; },
       "/robots/robot2/states/2/guards/0", "expected a guard on another robot's state {robot, state, condition, timeout, on_timeout}",
       "{"},
      {"unknown_guard_condition", [](ordered_json& m) { r2(m, 2)["guards"][0]["condition"] = "done"; },
       "/robots/robot2/states/2/guards/0/condition", "one of \"started\", \"reached\", \"settled\"", "\"done\""},
      {"unknown_timeout_action", [](ordered_json& m) { r2(m, 2)["guards"][0]["on_timeout"] = "continue"; },
       "/robots/robot2/states/2/guards/0/on_timeout", "one of \"hold\", \"abort\"", "\"continue\""},
  };
}

class BadMission : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadMission, GivesOneMessageWithFileLinePointerAndExpectation) {
  const BadCase& c = GetParam();
  ordered_json m = test::exampleMission();
  c.mutate(m);
  const std::filesystem::path file = test::writeMission(c.name + ".json", m);
  const std::string message = test::loadError(file);
  ASSERT_FALSE(message.empty()) << c.name << ": the file loaded";
  std::smatch match;
  const std::regex form("^(.+?):([0-9]+): (/[^:]*): (.*)$");
  ASSERT_TRUE(std::regex_match(message, match, form)) << message;
  EXPECT_EQ(match[1].str(), file.string()) << message;
  EXPECT_EQ(match[3].str(), c.pointer) << message;
  EXPECT_NE(match[4].str().find(c.expectation), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << "one line: " << message;
  const std::string line = test::lineOf(file, std::stoi(match[2].str()));
  EXPECT_NE(line.find(c.line_has), std::string::npos) << message << "\nline " << match[2] << ": " << line;
}

INSTANTIATE_TEST_SUITE_P(Kinds, BadMission, ::testing::ValuesIn(badCases()),
                         [](const ::testing::TestParamInfo<BadCase>& info) { return info.param.name; });

TEST(MissionLoader, AtLeastTwentyKindsOfBadInputAreCovered) { EXPECT_GE(badCases().size(), 20u); }

TEST(MissionLoader, MalformedJsonNamesFileLineAndColumn) {
  std::string text = test::exampleMission().dump(2);
  const std::size_t pos = text.find("\"t_w\"");
  text.insert(pos, "\"oops\" ");  // a missing comma
  const std::filesystem::path file = test::writeText("malformed.json", text);
  const std::string message = test::loadError(file);
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n'));
  EXPECT_EQ(message.rfind(file.string() + ":" + std::to_string(line) + ":", 0), 0u) << message;
  EXPECT_NE(message.find("malformed JSON: syntax error"), std::string::npos) << message;
}

TEST(MissionLoader, ARepeatedKeyIsAnErrorNotASilentChoice) {
  std::string text = test::exampleMission().dump(2);
  const std::size_t pos = text.find("\"t_w\": 1.0");
  text.insert(pos, "\"t_w\": 3.0,\n");
  const std::filesystem::path file = test::writeText("repeated.json", text);
  const std::string message = test::loadError(file);
  const int line = 2 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n'));
  EXPECT_EQ(message, file.string() + ":" + std::to_string(line) +
                         ": /robots/robot1/states/0/t_w: the key \"t_w\" appears twice in this object (expected unique keys)");
}

TEST(MissionLoader, AMissingFileIsNamed) {
  const std::string message = test::loadError("/nonexistent/mission.json");
  EXPECT_EQ(message, "/nonexistent/mission.json: cannot open file (it does not exist)");
  // A device opens, but is not a file (it read as "does it exist?").
  EXPECT_EQ(test::loadError("/dev/null"), "/dev/null: cannot open file (it is not a regular file)");
}

TEST(MissionLoader, ADirectoryIsNamedNotParsed) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  EXPECT_EQ(test::loadError(dir), dir.string() + ": expected a file, found a directory");
}

TEST(MissionLoader, ANumberTooLargeForADoubleIsAnErrorAtItsPlace) {
  std::string text = test::exampleMission().dump(2);
  const std::size_t pos = text.find("\"t_d\": 12.0");
  text.replace(pos, 11, "\"t_d\": 1e999");
  const std::filesystem::path file = test::writeText("infinite.json", text);
  const std::string message = test::loadError(file);
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n'));
  EXPECT_EQ(message.rfind(file.string() + ":" + std::to_string(line) + ":", 0), 0u) << message;
  EXPECT_NE(message.find("malformed JSON: number overflow parsing '1e999'"), std::string::npos) << message;
}

}  // namespace
