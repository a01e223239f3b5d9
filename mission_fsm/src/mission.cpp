#include "rhid/mission/mission.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>

#include "rhid/common/error.hpp"
#include "rhid/common/json_reader.hpp"
#include "rhid/common/limits.hpp"

namespace rhid::mission {

namespace {

constexpr const char* kFormat = "rhid-mission-1";
constexpr double kMaxSeconds = 1e6;

// Error naming the file, the line of the value, its JSON pointer and what was expected.
[[noreturn]] void failAt(const JsonObject& context, const std::string& pointer, const std::string& message) {
  throw Error(jsonWhere(context.file(), context.locations(), pointer) + ": " + message);
}

std::string fmt(double seconds) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", seconds);
  std::string s = buf;
  while (s.size() > 1 && s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  return s + " s";
}
std::string fmt(MissionTime t) { return fmt(toSeconds(t)); }

// A time in seconds on the mission clock's 1 ms grid.
MissionTime readTime(JsonObject& o, const std::string& key, bool positive) {
  const double v = o.number(key);
  if (positive ? !(v > 0.0) : !(v >= 0.0)) o.fail(key, positive ? "a time in seconds > 0" : "a time in seconds >= 0", o.peek(key));
  if (v > kMaxSeconds) o.fail(key, "a time in seconds of at most 1e6", o.peek(key));
  const double ms = v * 1000.0;
  if (std::abs(ms - std::round(ms)) > 1e-6)
    o.fail(key, "a multiple of 0.001 s (the 1 kHz mission clock)", o.peek(key));
  if (positive && std::llround(ms) < 1) o.fail(key, "a time in seconds of at least 0.001 (one mission tick)", o.peek(key));
  return static_cast<MissionTime>(std::llround(ms)) * kTickNs;
}

bool validName(const std::string& s) {
  if (s.empty() || s.size() > 31) return false;
  if (!std::isalpha(static_cast<unsigned char>(s[0]))) return false;
  return std::all_of(s.begin(), s.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'; });
}
constexpr const char* kNameRule = "a name of letters, digits, '_' or '-' that starts with a letter (at most 31 characters)";

Pose readPose(JsonObject& parent, const std::string& key) {
  JsonObject p = parent.object(key);
  p.allowOnly({"xyz", "rpy"});
  Pose pose;
  pose.p = p.position("xyz");
  pose.R = rpyToMatrix(p.angles("rpy"));
  p.finish();
  return pose;
}

struct ParsedGuard {
  Guard guard;
  std::string pointer;
  std::string robot_name, state_name;
};

}  // namespace

Mat3 rpyToMatrix(const Vec3& rpy) {
  return (Eigen::AngleAxisd(rpy[2], Vec3::UnitZ()) * Eigen::AngleAxisd(rpy[1], Vec3::UnitY()) *
          Eigen::AngleAxisd(rpy[0], Vec3::UnitX()))
      .toRotationMatrix();
}

Pose applyOffset(const Pose& frame, const Offset& offset) {
  const Mat3 R_off = rpyToMatrix(offset.rpy);
  Pose out;
  if (offset.axes == OffsetAxes::kFrame) {
    out.p = frame.p + frame.R * offset.xyz;
    out.R = frame.R * R_off;
  } else {
    out.p = frame.p + offset.xyz;
    out.R = R_off * frame.R;
  }
  return out;
}

const char* gripperCommandName(GripperCommand c) {
  switch (c) {
    case GripperCommand::kNone: return "none";
    case GripperCommand::kOpen: return "open";
    case GripperCommand::kClose: return "close";
  }
  return "?";
}
const char* stateConditionName(StateCondition c) {
  switch (c) {
    case StateCondition::kStarted: return "started";
    case StateCondition::kReached: return "reached";
    case StateCondition::kSettled: return "settled";
  }
  return "?";
}
const char* timeoutActionName(TimeoutAction a) { return a == TimeoutAction::kHold ? "hold" : "abort"; }

MissionTime StateSpec::maxGuardTimeout() const {
  MissionTime m = 0;
  for (const Guard& g : guards) m = std::max(m, g.timeout);
  return m;
}

int RobotSpec::stateIndex(std::string_view id_) const {
  for (std::size_t i = 0; i < states.size(); ++i)
    if (states[i].id == id_) return static_cast<int>(i);
  return -1;
}

int Mission::robotIndex(std::string_view id) const {
  for (std::size_t i = 0; i < robots.size(); ++i)
    if (robots[i].id == id) return static_cast<int>(i);
  return -1;
}

int Mission::frameIndex(std::string_view n) const {
  for (std::size_t i = 0; i < frames.size(); ++i)
    if (frames[i].name == n) return static_cast<int>(i);
  return -1;
}

MissionTime Mission::duration() const {
  MissionTime end = 0;
  for (const RobotSpec& r : robots)
    if (!r.states.empty()) end = std::max(end, r.states.back().window_end);
  return end;
}

Mission loadMission(const std::filesystem::path& file) {
  const JsonDocument doc = readJsonDocument(file);
  JsonObject root(doc);
  root.allowOnly({"$schema", "format", "name", "description", "frames", "robots"});
  Mission m;
  m.file = file;
  if (root.has("$schema")) root.string("$schema");  // for editors; not interpreted
  if (root.string("format") != kFormat) root.fail("format", std::string("\"") + kFormat + "\"", root.peek("format"));
  m.name = root.string("name");
  if (!validName(m.name)) root.fail("name", kNameRule, root.peek("name"));
  m.description = root.string("description");

  // Frames the hub publishes.
  JsonObject frames = root.object("frames");
  for (const std::string& name : frames.keys()) {
    JsonObject f = frames.object(name);
    if (!validName(name)) failAt(f, f.pointer(), "a frame name must be " + std::string(kNameRule));
    FrameSpec spec;
    spec.name = name;
    const std::string kind = f.choice("kind", {"tracked", "fixed"});
    spec.kind = kind == "tracked" ? FrameKind::kTracked : FrameKind::kFixed;
    if (spec.kind == FrameKind::kTracked) {
      f.allowOnly({"kind", "description", "nominal_pose"});
      spec.pose = readPose(f, "nominal_pose");
    } else {
      f.allowOnly({"kind", "description", "pose"});
      spec.pose = readPose(f, "pose");
    }
    spec.description = f.string("description");
    f.finish();
    m.frames.push_back(spec);
  }
  frames.finish();

  // Robots: identity first, so that frames and guards can name any of them.
  JsonObject robots = root.object("robots");
  const std::vector<std::string> robot_names = robots.keys();
  if (robot_names.empty()) root.fail("robots", "at least one robot", root.peek("robots"));
  std::vector<JsonObject> robot_objects;
  for (const std::string& id : robot_names) {
    robot_objects.push_back(robots.object(id));
    JsonObject& r = robot_objects.back();
    if (!validName(id)) failAt(r, r.pointer(), "a robot id must be " + std::string(kNameRule));
    if (m.frameIndex(id) >= 0)
      failAt(r, r.pointer(), "a robot id that is not also a frame name (\"" + id + "\" is declared in /frames)");
    r.allowOnly({"robot_id", "description", "urdf", "start", "states"});
    RobotSpec spec;
    spec.id = id;
    spec.robot_id = r.integer("robot_id", kMinRobotId, kMaxRobotId);
    for (const RobotSpec& other : m.robots)
      if (other.robot_id == spec.robot_id)
        r.fail("robot_id", "a robot_id not used by another robot (\"" + other.id + "\" has " +
                               std::to_string(other.robot_id) + ")",
               r.peek("robot_id"));
    spec.description = r.string("description");
    if (const nlohmann::json* u = r.peek("urdf"); u && u->is_string() && u->get<std::string>().empty())
      r.fail("urdf", "the path of the robot description (URDF), relative to the mission file", u);
    spec.urdf = r.existingFile("urdf", file.parent_path(), "an existing robot description file");
    JsonObject start = r.object("start");
    start.allowOnly({"q", "gripper"});
    const std::vector<double> q = start.numbers("q");
    if (q.size() != static_cast<std::size_t>(kNv))
      start.fail("q", "8 numbers [x, y, yaw, q1, q2, q3, q4, q5] (m, m, rad, rad x5)", start.peek("q"));
    for (int i = 0; i < kNv; ++i) spec.start_q[i] = q[i];
    // The URDF's joint limits are checked where the model is loaded (feasibility, the runner);
    // here only what no robot could be at.
    for (int i = 0; i < 2; ++i)
      if (std::abs(q[i]) > kMaxDistance)
        start.fail("q", "a base x and y within 1000 m of the origin", start.peek("q"));
    for (int i = 2; i < kNv; ++i)
      if (std::abs(q[i]) > kMaxAngle) start.fail("q", "angles (yaw, q1..q5) within [-2 pi, 2 pi] rad", start.peek("q"));
    spec.start_gripper_closed = start.choice("gripper", {"open", "closed"}) == "closed";
    start.finish();
    m.robots.push_back(spec);
  }
  for (std::size_t i = 0; i < m.robots.size(); ++i) {
    FrameSpec g;
    g.name = m.robots[i].id + "/gripper";
    g.kind = FrameKind::kGripper;
    g.description = "the end effector of " + m.robots[i].id + " (published by the hub)";
    g.robot = static_cast<int>(i);
    m.robots[i].gripper_frame = static_cast<int>(m.frames.size());
    m.frames.push_back(g);
  }

  // States of each robot.
  std::vector<std::vector<std::vector<ParsedGuard>>> parsed_guards(m.robots.size());
  std::vector<std::vector<std::vector<std::string>>> action_pointers(m.robots.size());
  for (std::size_t ri = 0; ri < m.robots.size(); ++ri) {
    RobotSpec& robot = m.robots[ri];
    JsonObject& r = robot_objects[ri];
    std::vector<JsonObject> states = r.objects("states");
    if (states.empty()) r.fail("states", "at least one state", r.peek("states"));
    parsed_guards[ri].resize(states.size());
    action_pointers[ri].resize(states.size());
    for (std::size_t si = 0; si < states.size(); ++si) {
      JsonObject& s = states[si];
      s.allowOnly({"id", "description", "t_0", "tasks", "target", "t_d", "t_w", "gripper", "guards"});
      StateSpec st;
      st.pointer = s.pointer();
      st.line = s.locations() ? s.locations()->line(s.pointer()) : 0;
      st.id = s.string("id");
      if (!validName(st.id)) s.fail("id", kNameRule, s.peek("id"));
      for (const StateSpec& prev : robot.states)
        if (prev.id == st.id)
          s.fail("id", "a state id not used before in " + robot.id + "'s states (\"" + st.id + "\" is also " + prev.pointer + ")",
                 s.peek("id"));
      st.description = s.string("description");
      st.t_d = readTime(s, "t_d", true);
      st.t_w = readTime(s, "t_w", false);
      if (s.has("t_0")) {
        st.absolute_start = true;
        st.t0 = readTime(s, "t_0", false);
      }
      st.has_target = s.has("target");
      if (st.has_target) {
        if (!s.has("tasks"))
          s.fail("tasks", "the task stack of this motion state (a list of joint_limits, obstacles, orientation, position in priority order)");
        const nlohmann::json& tasks = s.raw("tasks");
        const std::string tp = s.pointer("tasks");
        if (!tasks.is_array() || tasks.empty() || tasks.size() > static_cast<std::size_t>(kMaxTasks))
          s.fail("tasks", "a list of 1 to 4 task names in priority order (joint_limits, obstacles, orientation, position)", &tasks);
        bool has_position = false;
        for (std::size_t k = 0; k < tasks.size(); ++k) {
          const std::string kp = tp + "/" + std::to_string(k);
          if (!tasks[k].is_string())
            failAt(s, kp, "expected a task name (joint_limits, obstacles, orientation or position), got " + describeJson(tasks[k]));
          const std::string name = tasks[k].get<std::string>();
          TaskKind kind;
          try {
            kind = taskKindFromName(name);
          } catch (const Error&) {
            failAt(s, kp, "expected joint_limits, obstacles, orientation or position, got the unknown task \"" + shortened(name) + "\"");
          }
          for (int j = 0; j < st.num_tasks; ++j)
            if (st.tasks[j] == kind) failAt(s, kp, "expected each task once, got \"" + name + "\" a second time");
          st.tasks[st.num_tasks++] = kind;
          if (kind == TaskKind::kPosition) has_position = true;
          if (kind == TaskKind::kOrientation) st.regulates_orientation = true;
        }
        if (!has_position)
          s.fail("tasks", "\"position\" in the task stack of a state with a target (the target's position is regulated)", &tasks);
        JsonObject t = s.object("target");
        t.allowOnly({"frame", "xyz", "rpy", "axes"});
        const std::string frame = t.string("frame");
        st.target.frame = m.frameIndex(frame);
        if (st.target.frame < 0) {
          std::string known;
          for (const FrameSpec& f : m.frames) known += (known.empty() ? "" : ", ") + f.name;
          t.fail("frame", "a frame of the mission (" + known + ")", t.peek("frame"));
        }
        st.target.offset.xyz = t.position("xyz");
        if (t.has("rpy")) {
          if (!st.regulates_orientation)
            t.fail("rpy", "no rpy: the orientation is not regulated in this state (\"orientation\" is not in its tasks); "
                          "add it to the tasks or remove rpy");
          st.target.offset.rpy = t.angles("rpy");
        }
        if (t.has("axes"))
          st.target.offset.axes = t.choice("axes", {"frame", "world"}) == "world" ? OffsetAxes::kWorld : OffsetAxes::kFrame;
        t.finish();
      } else if (s.has("tasks")) {
        s.fail("tasks", "no task stack in a state without a target (it keeps the previous state's tasks and goal "
                        "running); give a target or remove tasks");
      }
      if (s.has("gripper")) {
        std::vector<JsonObject> actions = s.objects("gripper");
        for (JsonObject& a : actions) {
          a.allowOnly({"at", "action", "object"});
          GripperAction act;
          act.at = readTime(a, "at", false);
          act.command = a.choice("action", {"open", "close"}) == "close" ? GripperCommand::kClose : GripperCommand::kOpen;
          if (a.has("object")) {
            if (act.command != GripperCommand::kClose)
              a.fail("object", "no object on an open action (an open releases what the gripper holds)");
            const std::string obj = a.string("object");
            act.object = m.frameIndex(obj);
            if (act.object < 0 || m.frames[act.object].kind != FrameKind::kTracked) {
              std::string known;
              for (const FrameSpec& f : m.frames)
                if (f.kind == FrameKind::kTracked) known += (known.empty() ? "" : ", ") + f.name;
              a.fail("object", "a tracked frame of the mission (" + known + ")", a.peek("object"));
            }
          }
          if (!st.gripper.empty() && act.at <= st.gripper.back().at)
            a.fail("at", "gripper actions in strictly increasing time (the previous one is at " + fmt(st.gripper.back().at) + ")",
                   a.peek("at"));
          if (act.at >= st.t_d + st.t_w)
            a.fail("at", "a time within the state: 0 <= at < t_d + t_w = " + fmt(st.t_d + st.t_w), a.peek("at"));
          a.finish();
          st.gripper.push_back(act);
          action_pointers[ri][si].push_back(a.pointer("at"));
        }
      }
      if (s.has("guards")) {
        std::vector<JsonObject> guards = s.objects("guards");
        for (JsonObject& g : guards) {
          ParsedGuard pg;
          pg.pointer = g.pointer();
          const bool on_state = g.has("state");
          const bool on_gripper = g.has("gripper");
          if (on_state == on_gripper)
            failAt(g, g.pointer(), "expected a guard on another robot's state {robot, state, condition, timeout, on_timeout} "
                                   "or on its gripper {robot, gripper, timeout, on_timeout}");
          if (on_state) {
            g.allowOnly({"robot", "state", "condition", "timeout", "on_timeout"});
            pg.guard.kind = GuardKind::kState;
            pg.state_name = g.string("state");
            const std::string c = g.choice("condition", {"started", "reached", "settled"});
            pg.guard.condition = c == "started" ? StateCondition::kStarted
                                 : c == "reached" ? StateCondition::kReached
                                                  : StateCondition::kSettled;
          } else {
            g.allowOnly({"robot", "gripper", "timeout", "on_timeout"});
            pg.guard.kind = GuardKind::kGripper;
            pg.guard.gripper_closed = g.choice("gripper", {"open", "closed"}) == "closed";
          }
          pg.robot_name = g.string("robot");
          pg.guard.robot = m.robotIndex(pg.robot_name);
          if (pg.guard.robot < 0) {
            std::string known;
            for (const RobotSpec& rs : m.robots) known += (known.empty() ? "" : ", ") + rs.id;
            g.fail("robot", "a robot of the mission (" + known + ")", g.peek("robot"));
          }
          if (pg.guard.robot == static_cast<int>(ri))
            g.fail("robot", "another robot: a guard on " + robot.id + "'s own status can never change while it waits", g.peek("robot"));
          pg.guard.timeout = readTime(g, "timeout", false);
          pg.guard.on_timeout = g.choice("on_timeout", {"hold", "abort"}) == "hold" ? TimeoutAction::kHold : TimeoutAction::kAbort;
          g.finish();
          parsed_guards[ri][si].push_back(pg);
        }
      }
      s.finish();
      robot.states.push_back(st);
    }
    r.finish();
  }
  robots.finish();
  root.finish();

  // Schedule: t_0 chains as the previous t_0 + t_d + t_w unless given; windows must not overlap.
  for (std::size_t ri = 0; ri < m.robots.size(); ++ri) {
    RobotSpec& robot = m.robots[ri];
    JsonObject& r = robot_objects[ri];
    for (std::size_t si = 0; si < robot.states.size(); ++si) {
      StateSpec& st = robot.states[si];
      if (si == 0) {
        if (!st.absolute_start) st.t0 = 0;
        continue;
      }
      const StateSpec& prev = robot.states[si - 1];
      const MissionTime chained = prev.t0 + prev.t_d + prev.t_w;
      if (!st.absolute_start) {
        st.t0 = chained;
      } else if (st.t0 < chained) {
        failAt(r, st.pointer + "/t_0",
               "expected t_0 >= " + fmt(chained) + " (the end of state \"" + prev.id + "\": t_0 " + fmt(prev.t0) + " + t_d " +
                   fmt(prev.t_d) + " + t_w " + fmt(prev.t_w) + "), got " + fmt(st.t0) + ": the windows would overlap");
      }
    }
    for (std::size_t si = 0; si < robot.states.size(); ++si) {
      StateSpec& st = robot.states[si];
      st.window_end = si + 1 < robot.states.size() ? robot.states[si + 1].t0 : st.t0 + st.t_d + st.t_w;
    }
  }

  // Guards: resolve states, check that each can fire within its timeout and that a late start
  // still ends before the state's window does.
  for (std::size_t ri = 0; ri < m.robots.size(); ++ri) {
    RobotSpec& robot = m.robots[ri];
    JsonObject& r = robot_objects[ri];
    for (std::size_t si = 0; si < robot.states.size(); ++si) {
      StateSpec& st = robot.states[si];
      for (ParsedGuard& pg : parsed_guards[ri][si]) {
        Guard& g = pg.guard;
        const RobotSpec& other = m.robots[g.robot];
        const MissionTime deadline = st.t0 + g.timeout;
        const MissionTime slack = st.window_end - st.t0 - st.t_d;  // t_w, plus any gap before an absolute next t_0
        if (g.timeout > slack)
          failAt(r, pg.pointer + "/timeout",
                 "expected a timeout <= " + fmt(slack) + " (the state's idle time after t_d), got " + fmt(g.timeout) +
                     ": a start delayed that long would still be moving when the next state starts");
        if (g.kind == GuardKind::kState) {
          g.state = other.stateIndex(pg.state_name);
          if (g.state < 0) {
            std::string known;
            for (const StateSpec& os : other.states) known += (known.empty() ? "" : ", ") + os.id;
            failAt(r, pg.pointer + "/state", "expected a state of " + other.id + " (" + known + "), got \"" + pg.state_name + "\"");
          }
          const StateSpec& os = other.states[g.state];
          const MissionTime earliest = os.t0 + (g.condition == StateCondition::kReached ? os.t_d : 0);
          if (earliest > deadline)
            failAt(r, pg.pointer,
                   "expected a guard that can fire: " + other.id + " state \"" + os.id + "\" is " + stateConditionName(g.condition) +
                       " at " + fmt(earliest) + " at the earliest, after this guard's timeout expires at " + fmt(deadline) +
                       " (t_0 " + fmt(st.t0) + " + timeout " + fmt(g.timeout) + ")");
        } else {
          bool possible = other.start_gripper_closed == g.gripper_closed;
          MissionTime first = -1;
          for (const StateSpec& os : other.states)
            for (const GripperAction& a : os.gripper)
              if ((a.command == GripperCommand::kClose) == g.gripper_closed && first < 0) first = os.t0 + a.at;
          if (first >= 0 && first <= deadline) possible = true;
          if (!possible)
            failAt(r, pg.pointer,
                   std::string("expected a guard that can fire: ") + other.id + "'s gripper is " +
                       (g.gripper_closed ? "closed" : "opened") + " " +
                       (first < 0 ? std::string("at no time of its plan") : "at " + fmt(first) + " at the earliest") +
                       ", after this guard's timeout expires at " + fmt(deadline));
        }
        st.guards.push_back(g);
      }
      // With a delayed start, the gripper actions move with it and must stay in the window.
      const MissionTime delay = st.maxGuardTimeout();
      for (std::size_t k = 0; k < st.gripper.size(); ++k)
        if (st.gripper[k].at + delay >= st.window_end - st.t0)
          failAt(r, action_pointers[ri][si][k],
                 "expected at + the longest guard timeout (" + fmt(delay) + ") < the state's window (" +
                     fmt(st.window_end - st.t0) + "), got at " + fmt(st.gripper[k].at) +
                     ": a delayed start would push the action into the next state");
    }
  }

  // Guards that wait on each other in a circle: a state starts only after the state before it
  // (its robot's plan is a sequence) and after each state its guards name has started (a
  // "reached" or "settled" guard needs the start too). A cycle of such waits can never be
  // broken but by the timeouts: refused like any other guard that cannot fire.
  {
    using Node = std::pair<std::size_t, std::size_t>;  // robot, state
    std::vector<std::vector<int>> colour(m.robots.size());
    for (std::size_t ri = 0; ri < m.robots.size(); ++ri) colour[ri].assign(m.robots[ri].states.size(), 0);
    std::vector<std::pair<Node, int>> path;  // node and the guard it waits through (-1: the state before)
    const auto name = [&](const Node& n) { return m.robots[n.first].id + " state \"" + m.robots[n.first].states[n.second].id + "\""; };
    std::function<void(const Node&)> visit = [&](const Node& n) {
      colour[n.first][n.second] = 1;
      const StateSpec& st = m.robots[n.first].states[n.second];
      std::vector<std::pair<Node, int>> waits;
      if (n.second > 0) waits.push_back({{n.first, n.second - 1}, -1});
      for (std::size_t k = 0; k < st.guards.size(); ++k)
        if (st.guards[k].kind == GuardKind::kState)
          waits.push_back({{static_cast<std::size_t>(st.guards[k].robot), static_cast<std::size_t>(st.guards[k].state)},
                           static_cast<int>(k)});
      for (const auto& [next, guard] : waits) {
        path.push_back({n, guard});
        const int c = colour[next.first][next.second];
        if (c == 1) {
          // The circle: from `next` along the path back to it. Reported at its first guard.
          std::size_t from = 0;
          while (path[from].first != next) ++from;
          std::string circle;
          const ParsedGuard* at = nullptr;
          std::size_t at_robot = 0;
          for (std::size_t i = from; i < path.size(); ++i) {
            const auto& [node, g] = path[i];
            const Node to = i + 1 < path.size() ? path[i + 1].first : next;
            circle += name(node) + (g < 0 ? " follows " : " waits for ") + name(to) + (i + 1 < path.size() ? ", " : "");
            if (g >= 0 && at == nullptr) {
              at = &parsed_guards[node.first][node.second][static_cast<std::size_t>(g)];
              at_robot = node.first;
            }
          }
          failAt(robot_objects[at_robot], at->pointer,
                 "expected guards that do not wait on each other in a circle: " + circle +
                     "; none of them can start before a guard times out");
        }
        if (c == 0) visit(next);
        path.pop_back();
      }
      colour[n.first][n.second] = 2;
    };
    for (std::size_t ri = 0; ri < m.robots.size(); ++ri)
      for (std::size_t si = 0; si < m.robots[ri].states.size(); ++si)
        if (colour[ri][si] == 0) visit({ri, si});
  }
  return m;
}

}  // namespace rhid::mission
