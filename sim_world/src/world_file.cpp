#include "rhid/sim/world_file.hpp"

#include <cstdio>
#include <fstream>
#include <limits>
#include <set>

#include "rhid/common/error.hpp"
#include "rhid/common/json_reader.hpp"
#include "rhid/common/limits.hpp"

namespace rhid::sim {

std::string robotBaseBody(const WorldRobot& r) { return r.name + "/base"; }
std::string robotEndEffectorBody(const WorldRobot& r) { return r.name + "/end_effector"; }

WorldFile loadWorldFile(const std::filesystem::path& file) {
  const nlohmann::json json = readJsonFile(file);
  JsonObject root(json, file.string(), "");
  WorldFile w;
  w.file = file.string();
  const std::filesystem::path dir = file.parent_path();
  auto path = [&](JsonObject& o, const std::string& key) { return o.existingFile(key, dir); };
  w.name = root.string("name");
  if (root.has("description")) root.string("description");
  std::set<std::string> names;
  auto unique = [&](JsonObject& o, const std::string& name, std::size_t suffix = 0) {
    if (!names.insert(name).second) o.fail("name", "a name used once in the world (\"" + name + "\" repeats)");
    if (name.empty() || name.size() + suffix > kWireNameLength)
      o.fail("name", "a non-empty name of at most " + std::to_string(kWireNameLength - suffix) + " characters (mocap body names" +
                         (suffix ? ", with \"/end_effector\" appended," : "") + " hold " + std::to_string(kWireNameLength) + ")",
             &o.raw("name"));
    // The mocap names a robot's bodies "<robot>/base" and "<robot>/end_effector": a world name
    // with a '/' could be one of them (an obstacle "robot1/base" replaced the robot's base body).
    if (name.find('/') != std::string::npos)
      o.fail("name", "a name without '/' (the mocap names robot bodies <robot>/<body>)", &o.raw("name"));
  };
  std::set<int> ids;
  for (JsonObject& r : root.objects("robots")) {
    WorldRobot robot;
    robot.id = r.integer("id", kMinRobotId, kMaxRobotId);
    if (!ids.insert(robot.id).second) r.fail("id", "a robot id used once", r.peek("id"));
    robot.name = r.string("name");
    unique(r, robot.name, std::string("/end_effector").size());
    robot.urdf = path(r, "urdf");
    robot.parameters = loadParameters(path(r, "parameters"));
    // The description with the parameter file as it is (its own payload, if any); the world's
    // payload below replaces that one.
    const Model model = loadModel(r, "urdf", robot.urdf, robot.parameters);
    if (!r.has("payload")) r.fail("payload", "a payload object or null");
    if (!r.isNull("payload")) {
      JsonObject p = r.object("payload");
      Payload pl;
      pl.link = p.string("link");
      if (!model.hasFrame(pl.link)) p.fail("link", "the name of a link of " + robot.urdf.string(), p.peek("link"));
      pl.inertial = readInertial(p);
      p.finish();
      robot.parameters.payload = pl;
    } else {
      r.raw("payload");
    }
    const std::vector<double> q0 = r.numbers("q0");
    if (q0.size() != static_cast<std::size_t>(kNv)) r.fail("q0", "8 numbers: x, y, yaw, q1..q5");
    for (int i = 0; i < kNv; ++i) robot.q0[i] = q0[i];
    if (const std::string why = startStateProblem(model, robot.q0); !why.empty())
      r.fail("q0", "a start state inside the robot's limits; " + why, r.peek("q0"));
    char travel[96];
    std::snprintf(travel, sizeof travel, "an opening in m within [0, %.4g] (the fingers' travel)", model.gripper_max_opening);
    robot.gripper_opening = r.within("gripper_opening", 0.0, model.gripper_max_opening, travel);
    r.finish();
    w.robots.push_back(robot);
  }
  if (w.robots.empty()) root.fail("robots", "at least one robot");
  if (root.has("obstacles"))
    for (JsonObject& o : root.objects("obstacles")) {
      w.obstacles.push_back(readObstacle(o));
      unique(o, w.obstacles.back().name);
    }
  if (root.has("objects"))
    for (JsonObject& o : root.objects("objects")) {
      WorldObject ob;
      ob.name = o.string("name");
      unique(o, ob.name);
      const std::string shape = o.choice("shape", {"box", "cylinder"});
      if (shape == "box") {
        ob.shape = Shape::box(o.halfExtents("half_extents"));
      } else {
        ob.shape = Shape::cylinder(o.positiveLength("radius"), o.positiveLength("half_height"));
      }
      JsonObject pose = o.object("pose");
      ob.pose = readPose(pose);
      ob.mass = o.within("mass", kMinMass, kMaxObjectMass, "a mass in kg, at least 1e-4 and at most 1000");
      ob.friction = o.positiveAtMost("friction", kMaxFrictionCoefficient, "a friction coefficient > 0 and at most 10");
      o.finish();
      w.objects.push_back(ob);
    }
  if (root.has("bins"))
    for (JsonObject& o : root.objects("bins")) {
      WorldBin b;
      b.name = o.string("name");
      unique(o, b.name);
      JsonObject pose = o.object("pose");
      b.pose = readPose(pose);
      b.outer_half_xy = o.vector<2>("outer_half_xy");
      b.height = o.positiveLength("height");
      b.wall_thickness = o.positiveLength("wall_thickness");
      if (!(b.outer_half_xy.maxCoeff() <= kMaxDistance))
        o.fail("outer_half_xy", "half sizes in m of at most 1000", o.peek("outer_half_xy"));
      if (!(b.outer_half_xy.minCoeff() > b.wall_thickness))
        o.fail("outer_half_xy", "half sizes > wall_thickness (" + std::to_string(b.wall_thickness) + " m)",
               o.peek("outer_half_xy"));
      if (!(b.height > b.wall_thickness))
        o.fail("height", "a height > wall_thickness (" + std::to_string(b.wall_thickness) + " m)", o.peek("height"));
      o.finish();
      w.bins.push_back(b);
    }
  JsonObject m = root.object("mocap");
  w.mocap.rate_hz = m.within("rate_hz", 1.0, 1000.0, "a rate of at least 1 Hz and at most 1000 Hz (the simulation step)");
  w.mocap.latency_s = m.nonNegative("latency_s");
  // (sim_world keeps the frames in flight in a ring sized by the latency.)
  if (w.mocap.latency_s > 1.0) m.fail("latency_s", "a latency of at most 1 s", m.peek("latency_s"));
  w.mocap.position_noise_m = m.nonNegative("position_noise_m");
  if (w.mocap.position_noise_m > 1.0) m.fail("position_noise_m", "a noise of at most 1 m", m.peek("position_noise_m"));
  w.mocap.orientation_noise_rad = m.nonNegative("orientation_noise_rad");
  if (w.mocap.orientation_noise_rad > 3.141592653589793)
    m.fail("orientation_noise_rad", "a noise of at most pi rad", m.peek("orientation_noise_rad"));
  w.mocap.seed = static_cast<unsigned>(m.integer("seed", 0, std::numeric_limits<int>::max()));
  m.finish();
  if (root.has("command_timeout_s")) w.command_timeout_s = root.seconds("command_timeout_s");
  if (root.has("agent_timeout_s")) w.agent_timeout_s = root.seconds("agent_timeout_s");
  if (root.has("peer_timeout_s")) w.peer_timeout_s = root.seconds("peer_timeout_s");
  // 50 is the shipped worlds' (docs/sim-world.md); 10000 would already be ~30 ms a step.
  if (root.has("solver_iterations")) w.solver_iterations = root.integer("solver_iterations", 1, 10000);
  if (root.has("solver_warm_start")) w.solver_warm_start = root.boolean("solver_warm_start");
  if (root.has("lockstep_command_delay_steps")) {
    w.lockstep_command_delay_steps = root.integer("lockstep_command_delay_steps");
    if (w.lockstep_command_delay_steps != 0 && w.lockstep_command_delay_steps != 1)
      root.fail("lockstep_command_delay_steps", "0 (a step applies the answer to its own joint state) or 1 (the answer to the previous step's)");
  }
  root.finish();
  return w;
}

}  // namespace rhid::sim
