#include "rhid/sim/scenario.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <set>

#include "rhid/common/error.hpp"
#include "rhid/common/json_reader.hpp"
#include "rhid/common/output_dir.hpp"
#include "rhid/common/limits.hpp"
#include "rhid/control/tasks/orientation_task.hpp"
#include "rhid/mission/feasibility.hpp"
#include "rhid/model/base_kinematics.hpp"
#include "rhid/sim/world.hpp"

namespace rhid::sim {

namespace {

Quat readOrientation(JsonObject& goal) {
  const bool q = goal.has("quaternion_wxyz"), r = goal.has("rpy");
  if (q == r) goal.fail("quaternion_wxyz", "exactly one of \"quaternion_wxyz\" and \"rpy\" (or \"orientation\": false)");
  if (q) {
    const Eigen::Vector4d v = goal.vector<4>("quaternion_wxyz");
    if (std::abs(v.norm() - 1.0) > 1e-6) goal.fail("quaternion_wxyz", "a unit quaternion [w, x, y, z]");
    return Quat(v[0], v[1], v[2], v[3]).normalized();
  }
  const Vec3 rpy = goal.angles("rpy");  // fixed-axis roll, pitch, yaw (URDF convention)
  return Quat(Eigen::AngleAxisd(rpy[2], Vec3::UnitZ()) * Eigen::AngleAxisd(rpy[1], Vec3::UnitY()) *
              Eigen::AngleAxisd(rpy[0], Vec3::UnitX()));
}

}  // namespace

std::string startOverlap(const World& world, int robot, const DistanceResult& d) {
  if (!d.valid || d.distance > 0.0) return {};
  char depth[64];
  std::snprintf(depth, sizeof depth, "%.1f mm", -1e3 * d.distance);
  return "its " + world.linkName(robot, d.robot_link) + " overlaps by " + depth;
}

int addScenarioObstacle(World& world, const ScenarioObstacle& ob) {
  ObstacleSpec os;
  os.name = ob.name;
  const Shape shape = ob.shape == ObstacleShape::kBox ? Shape::box(ob.size) : Shape::cylinder(ob.size[0], ob.size[1]);
  os.parts = {{shape, Pose::identity()}};
  os.pose.p = ob.positionAt(0.0);
  os.pose.R = Eigen::AngleAxisd(ob.yaw, Vec3::UnitZ()).toRotationMatrix();
  os.kinematic = !ob.path.empty();
  const int id = world.addObstacle(os);
  if (os.kinematic) {
    const Mat3 R = os.pose.R;
    world.setObstacleTrajectory(id, [ob, R](double t) { return Pose{R, ob.positionAt(t)}; });
  }
  return id;
}

Vec3 ScenarioObstacle::positionAt(double t) const {
  if (path.empty()) return center;
  if (t <= path.front().t) return path.front().position;
  for (std::size_t k = 1; k < path.size(); ++k) {
    if (t <= path[k].t) {
      const double a = (t - path[k - 1].t) / (path[k].t - path[k - 1].t);
      return (1 - a) * path[k - 1].position + a * path[k].position;
    }
  }
  return path.back().position;
}

Vec3 ScenarioObstacle::velocityAt(double t) const {
  if (path.size() < 2 || t < path.front().t || t >= path.back().t) return Vec3::Zero();
  for (std::size_t k = 1; k < path.size(); ++k)
    if (t < path[k].t) return (path[k].position - path[k - 1].position) / (path[k].t - path[k - 1].t);
  return Vec3::Zero();
}

ScenarioObstacle readObstacle(JsonObject& o) {
  ScenarioObstacle ob;
  ob.name = o.string("name");
  const std::string shape = o.choice("shape", {"box", "cylinder"});
  ob.center = o.position("center");
  if (shape == "box") {
    ob.shape = ObstacleShape::kBox;
    ob.size = o.halfExtents("half_extents");
    if (o.has("yaw")) ob.yaw = o.angle("yaw");
  } else {
    ob.shape = ObstacleShape::kCylinder;
    ob.size = Vec3(o.positiveLength("radius"), o.positiveLength("half_height"), 0.0);
  }
  if (o.has("path")) {
    for (JsonObject& w : o.objects("path")) {
      Waypoint wp{w.nonNegativeSeconds("t"), w.position("position")};
      if (!ob.path.empty() && !(wp.t > ob.path.back().t)) w.fail("t", "times increasing along the path");
      ob.path.push_back(wp);
      w.finish();
    }
    if (ob.path.size() < 2) o.fail("path", "at least two waypoints");
  }
  o.finish();
  return ob;
}

Pose readPose(JsonObject& o) {
  Pose p;
  p.p = o.position("position");
  p.R = readOrientation(o).toRotationMatrix();
  o.finish();
  return p;
}

Scenario loadScenario(const std::filesystem::path& file) {
  const nlohmann::json json = readJsonFile(file);
  JsonObject root(json, file.string(), "");
  Scenario s;
  s.file = file.string();
  const std::filesystem::path dir = file.parent_path();
  auto path = [&](JsonObject& o, const std::string& key) { return o.existingFile(key, dir); };
  s.name = root.string("name");
  if (s.name.empty()) root.fail("name", "a non-empty name (it heads the result line)", root.peek("name"));
  if (root.has("description")) s.description = root.string("description");

  JsonObject robot = root.object("robot");
  s.urdf = path(robot, "urdf");
  s.nominal = path(robot, "nominal");
  s.truth = path(robot, "true");
  const Model nominal = loadModel(robot, "urdf", s.urdf, loadParameters(s.nominal));
  const std::vector<double> q0 = robot.numbers("q0");
  if (q0.size() != static_cast<std::size_t>(kNv)) robot.fail("q0", "8 numbers: x, y, yaw, q1..q5");
  for (int i = 0; i < kNv; ++i) s.q0[i] = q0[i];
  if (!robot.has("payload")) robot.fail("payload", "a payload object or null");
  if (!robot.isNull("payload")) {
    JsonObject p = robot.object("payload");
    Payload pl;
    pl.link = p.string("link");
    if (!nominal.hasFrame(pl.link)) p.fail("link", "the name of a link of " + s.urdf.string(), p.peek("link"));
    pl.inertial = readInertial(p);
    p.finish();
    s.payload = pl;
  } else {
    robot.raw("payload");
  }
  robot.finish();

  s.goal.t_f = root.within("t_f", 1e-3, kMaxSeconds, "a convergence time in seconds, at least 0.001 (one control step) and at most 1e6");
  s.duration = root.seconds("duration");
  if (s.duration < s.goal.t_f) root.fail("duration", "a duration >= t_f");
  JsonObject goal = root.object("goal");
  s.goal.position = true;
  s.goal.p = goal.position("position");
  if (goal.has("orientation")) {
    if (goal.boolean("orientation")) goal.fail("orientation", "false (or give quaternion_wxyz / rpy)");
    s.goal.orientation = false;
  } else {
    s.goal.orientation = true;
    s.goal.R = readOrientation(goal);
  }
  // A goal the arm cannot reach from any base pose (above or below its heights, or under the
  // floor) is refused here: the controller would chase it into a singularity.
  if (const std::string why = startStateProblem(nominal, s.q0); !why.empty())
    robot.fail("q0", "a start state inside the robot's limits; " + why, robot.peek("q0"));
  if (const std::string why = mission::heightProblem(mission::reachableHeights(nominal), s.goal.p.z(), 0.0); !why.empty())
    goal.fail("position", "a position the end effector can reach; " + why);
  goal.finish();

  if (root.has("measurement")) s.measure_from_plant = root.choice("measurement", {"plant", "forward_kinematics"}) == "plant";

  if (root.has("obstacles")) {
    std::set<std::string> names;
    for (JsonObject& o : root.objects("obstacles")) {
      ScenarioObstacle ob = readObstacle(o);
      o.requireUniqueName("name", ob.name, names, "the scenario's obstacles");
      s.obstacles.push_back(ob);
    }
    // An obstacle that overlaps the robot at the start is a penetration the plant resolves
    // violently (an obstacle on the robot's base ran to errors of 1e27 m): measured in Bullet on
    // the robot's collision shapes, as the runs' minimum distance is.
    World probe;
    RobotSpec spec;
    spec.name = "robot";
    spec.urdf = s.urdf;
    spec.parameters = loadParameters(s.truth);
    spec.q0 = s.q0;
    const int rb = probe.addRobot(spec);
    for (std::size_t k = 0; k < s.obstacles.size(); ++k) {
      const std::string why = startOverlap(probe, rb, probe.distanceToObstacle(rb, addScenarioObstacle(probe, s.obstacles[k])));
      if (!why.empty()) root.fail("obstacles/" + std::to_string(k), "an obstacle clear of the robot at the start (" + why + ")");
    }
  }

  JsonObject ctl = root.object("controller");
  s.controller = readControllerConfig(ctl);
  requireKnownFrames(s.controller, nominal, ctl);
  requireBufferFitsTheJoints(s.controller, nominal, ctl);
  if (s.controller.type != "hqp") {
    // The goal's errors are judged: a task of the goal that is not in the hierarchy would be judged
    // without anything regulating it.
    const auto& h = s.controller.rhid.hierarchy;
    const auto has = [&](TaskKind k) { return std::find(h.begin(), h.end(), k) != h.end(); };
    if (!has(TaskKind::kPosition))
      ctl.fail("hierarchy", "a hierarchy with \"position\" (the scenario's goal is a position)", ctl.peek("hierarchy"));
    if (s.goal.orientation && !has(TaskKind::kOrientation))
      ctl.fail("hierarchy", "a hierarchy with \"orientation\" (the goal has an orientation; or set the goal's "
               "\"orientation\": false)", ctl.peek("hierarchy"));
  }
  if (s.measure_from_plant)
    requireEndEffectorFrames(s.controller, ctl,
                             "\"measurement\": \"plant\" measures the end_effector link; \"forward_kinematics\" "
                             "measures the position task's frame");

  JsonObject acc = root.object("acceptance");
  // null: measured and reported, not a pass criterion (the HQP baseline in Exp. 4).
  if (!acc.has("final_position_error_m")) acc.fail("final_position_error_m", "a threshold in m, or null to report only");
  if (acc.isNull("final_position_error_m")) {
    acc.raw("final_position_error_m");
    s.acceptance.final_position_error_m.reset();
  } else {
    s.acceptance.final_position_error_m = acc.positiveLength("final_position_error_m");
  }
  if (s.goal.orientation)
    s.acceptance.final_orientation_error =
        acc.positiveAtMost("final_orientation_error", 1.0, kOrientationThresholdExpected);
  if (acc.has("settle_fraction")) {
    const Eigen::Vector2d f = acc.vector<2>("settle_fraction");
    if (!(f[0] >= 0 && f[1] >= f[0] && f[1] <= kMaxSettleFraction))
      acc.fail("settle_fraction", "[low, high] with 0 <= low <= high <= 1000", acc.peek("settle_fraction"));
    s.acceptance.settle_fraction = std::array<double, 2>{f[0], f[1]};
  }
  if (acc.has("min_obstacle_distance_m")) s.acceptance.min_obstacle_distance_m =
        acc.within("min_obstacle_distance_m", -kMaxDistance, kMaxDistance, "a distance in m within [-1000, 1000]");
  if (acc.has("joint_limits")) s.acceptance.joint_limits = acc.boolean("joint_limits");
  if (acc.has("joint_speed_limits")) s.acceptance.joint_speed_limits = acc.boolean("joint_speed_limits");
  acc.finish();
  root.finish();
  return s;
}

void setDisturbanceObserver(Scenario& s, double gain) {
  DisturbanceObserverConfig& target =
      s.controller.type == "hqp" ? s.controller.hqp.disturbance_observer : s.controller.rhid.disturbance_observer;
  const double dt = s.controller.type == "hqp" ? s.controller.hqp.dt : s.controller.rhid.dt;
  const double max_gain = DisturbanceObserver::kMaxGainTimesDt / dt;
  if (!(gain >= DisturbanceObserver::kMinGain && gain <= max_gain)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "--disturbance-observer: expected a bandwidth in 1/s from %g to %g, got %g",
                  DisturbanceObserver::kMinGain, max_gain, gain);
    throw Error(buf);
  }
  if (target.gain > 0.0) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", target.gain);
    throw Error("--disturbance-observer: " + s.file + ": /controller/disturbance_observer is set already (" + buf +
                " 1/s); give one of the two");
  }
  target.gain = gain;
}

namespace {

// Telemetry, one row per control step, written through a FILE buffer.
class Telemetry {
 public:
  Telemetry(const std::filesystem::path& file, const std::vector<std::string>& points) : points_(points.size()) {
    f_ = std::fopen(file.string().c_str(), "w");
    if (!f_) throw Error(file.string() + ": cannot write telemetry");
    std::fprintf(f_, "t");
    for (const char* g : {"ep", "epd", "sp", "eo", "eod", "so"})
      for (const char* a : {"x", "y", "z"}) std::fprintf(f_, ",%s_%s", g, a);
    for (int j = 1; j <= kNumArmDof; ++j) std::fprintf(f_, ",jl_f_%d", j);
    for (int j = 1; j <= kNumArmDof; ++j) std::fprintf(f_, ",jl_s_%d", j);
    for (const auto& p : points) std::fprintf(f_, ",obs_f_%s,obs_u_%s", p.c_str(), p.c_str());
    for (int k = 0; k < kNumActuators; ++k) std::fprintf(f_, ",tau_%s", kActuatorNames[k]);
    const char* q[kNv] = {"x", "y", "yaw", "1", "2", "3", "4", "5"};
    for (int i = 0; i < kNv; ++i) std::fprintf(f_, ",q_%s", q[i]);
    for (int i = 0; i < kNv; ++i) std::fprintf(f_, ",qd_%s", q[i]);
    for (int i = 0; i < kNv; ++i) std::fprintf(f_, ",dob_%s", q[i]);
    std::fprintf(f_, ",min_obstacle_distance,min_obstacle_distance_model,position_error,orientation_error,saturated,"
                     "lost_rank_sum,ok\n");
  }
  ~Telemetry() {
    if (f_) std::fclose(f_);
  }
  void row(double t, const ControlOutput& o, const VecA& tau, const VecN& q, const VecN& qd, double min_dist,
           double pos_err, double ori_err) {
    std::fprintf(f_, "%.3f", t);
    for (const Vec3* v : {&o.e_p, &o.e_p_desired, &o.s_p, &o.e_o, &o.e_o_desired, &o.s_o})
      std::fprintf(f_, ",%.6g,%.6g,%.6g", (*v)[0], (*v)[1], (*v)[2]);
    for (double a : o.joint_limit_activation) std::fprintf(f_, ",%.4g", a);
    for (double a : o.joint_limit_sliding) std::fprintf(f_, ",%.5g", a);
    for (std::size_t i = 0; i < points_; ++i) std::fprintf(f_, ",%.4g,%.5g", o.obstacle_activation[i], o.obstacle_evasion[i]);
    for (int k = 0; k < kNumActuators; ++k) std::fprintf(f_, ",%.5g", tau[k]);
    for (int i = 0; i < kNv; ++i) std::fprintf(f_, ",%.6g", q[i]);
    for (int i = 0; i < kNv; ++i) std::fprintf(f_, ",%.5g", qd[i]);
    for (int i = 0; i < kNv; ++i) std::fprintf(f_, ",%.5g", o.disturbance[i]);
    int lost = 0;
    for (int i = 0; i < o.num_levels; ++i) lost += o.levels[i].lost_rank;
    std::fprintf(f_, ",%.5g,%.5g,%.6g,%.6g,%d,%d,%d\n", std::isfinite(min_dist) ? min_dist : -1.0,
                 o.min_obstacle_distance < 1e8 ? o.min_obstacle_distance : -1.0, pos_err, ori_err, o.saturated, lost,
                 o.ok ? 1 : 0);
  }

 private:
  std::FILE* f_ = nullptr;
  std::size_t points_;
};

nlohmann::json optionalNumber(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }

}  // namespace

ScenarioResult runScenario(const Scenario& s, const std::filesystem::path& out_dir) {
  createOutputDirectory(out_dir);
  const auto wall_start = std::chrono::steady_clock::now();
  ScenarioResult r;
  r.scenario = s.name;
  r.observer_gain = s.controller.type == "hqp" ? s.controller.hqp.disturbance_observer.gain
                                               : s.controller.rhid.disturbance_observer.gain;
  r.controller = s.controller.type + (r.observer_gain > 0.0 ? "+observer" : "");
  r.t_f = s.goal.t_f;
  r.duration = s.duration;

  const Model nominal = loadModel(s.urdf, loadParameters(s.nominal));
  RobotParameters truth = loadParameters(s.truth);
  if (s.payload) truth.payload = s.payload;

  World world;
  RobotSpec spec;
  spec.name = "robot";
  spec.urdf = s.urdf;
  spec.parameters = truth;
  spec.q0 = s.q0;
  const int robot = world.addRobot(spec);
  std::vector<int> obstacle_ids;
  std::vector<Obstacle> controller_obstacles(s.obstacles.size());
  for (std::size_t k = 0; k < s.obstacles.size(); ++k) {
    const ScenarioObstacle& ob = s.obstacles[k];
    obstacle_ids.push_back(addScenarioObstacle(world, ob));
    controller_obstacles[k].id = static_cast<int>(k);
    controller_obstacles[k].shape = ob.shape;
    controller_obstacles[k].yaw = ob.yaw;
    controller_obstacles[k].size = ob.size;
  }

  std::unique_ptr<Controller> controller = makeController(nominal, s.controller);
  controller->setPostureReference(s.q0);
  controller->setGoal(s.goal);
  Telemetry telemetry(out_dir / "telemetry.csv", controller->controlPointNames());
  const int ee_link = world.linkId(robot, "end_effector");
  const double dt = world.config().dt;
  const long steps = std::lround(s.duration / dt);
  const long tf_step = std::lround(s.goal.t_f / dt);
  const Mat34 wheel_map = baseWrenchMap(nominal.base);
  double last_outside = 0.0;
  double min_dist = INFINITY;
  r.min_joint_limit_margin_rad = INFINITY;
  {
    const Pose ee0 = world.linkPose(robot, ee_link);
    r.initial_distance_m = (ee0.p - s.goal.p).norm();
  }
  for (long k = 0; k <= steps; ++k) {
    const double t = k * dt;
    const RobotState st = world.robotState(robot);
    const Pose ee = world.linkPose(robot, ee_link);
    for (std::size_t j = 0; j < s.obstacles.size(); ++j) {
      controller_obstacles[j].center = s.obstacles[j].positionAt(t);
      controller_obstacles[j].velocity = s.obstacles[j].velocityAt(t);
    }
    if (!controller_obstacles.empty())
      controller->setObstacles(controller_obstacles.data(), static_cast<int>(controller_obstacles.size()));
    const ControlOutput& out = controller->step(t, st.q, st.qd, s.measure_from_plant ? &ee : nullptr);
    world.setActuatorTorques(robot, out.tau_a);

    // Ground truth from the plant.
    const double pos_err = (ee.p - s.goal.p).norm();
    const double ori_err = s.goal.orientation ? orientationError(Quat(ee.R), s.goal.R).e.norm() : 0.0;
    if (pos_err >= 0.005) last_outside = t;
    if (k == tf_step) {
      r.final_position_error_m = pos_err;
      r.final_orientation_error = ori_err;
    }
    double step_min = INFINITY;
    for (int id : obstacle_ids) step_min = std::min(step_min, world.distanceToObstacle(robot, id, 1.0).distance);
    min_dist = std::min(min_dist, step_min);
    if (world.contacts(robot).obstacle_points > 0) ++r.obstacle_contact_steps;
    if (out.goal_active) r.max_tracking_error_m = std::max(r.max_tracking_error_m, (out.e_p - out.e_p_desired).norm());
    for (int j = 0; j < kNumArmDof; ++j) {
      const int i = kNumBaseDof + j;
      const double margin = std::min(st.q[i] - nominal.limits[i].lower, nominal.limits[i].upper - st.q[i]);
      if (margin < r.min_joint_limit_margin_rad) {
        r.min_joint_limit_margin_rad = margin;
        r.min_margin_joint = nominal.bodies[i].joint_name;
      }
      r.max_joint_limit_activation = std::max(r.max_joint_limit_activation, out.joint_limit_activation[j]);
    }
    {
      // Arm joints against their URDF speed; the base through its wheels against theirs.
      const auto consider = [&](double speed, double limit, const std::string& name) {
        double ratio = speed / limit;
        if (!std::isfinite(ratio)) ratio = INFINITY;  // a NaN speed counts as over any limit
        if (ratio > r.max_speed_ratio) {
          r.max_speed_ratio = ratio;
          r.max_speed = speed;
          r.max_speed_time_s = t;
          r.max_speed_coordinate = name;
        }
      };
      for (int i = kNumBaseDof; i < kNv; ++i)
        consider(std::abs(st.qd[i]), nominal.limits[i].velocity, nominal.bodies[i].joint_name);
      const Vec4 wheel = wheelSpeeds(wheel_map, st.q[2], st.qd[0], st.qd[1], st.qd[2]);
      for (int w = 0; w < kNumWheels; ++w)
        consider(std::abs(wheel[w]), nominal.base.wheel_velocity, kActuatorNames[w]);
    }
    if (out.saturated > 0) ++r.saturation_steps;
    if (!out.ok) ++r.controller_error_steps;
    telemetry.row(t, out, out.tau_a, st.q, st.qd, step_min, pos_err, ori_err);
    if (k == steps) {
      r.end_position_error_m = pos_err;
      r.end_orientation_error = ori_err;
    }
    if (k < steps) world.step();
  }
  r.settle_time_s = last_outside;
  if (!obstacle_ids.empty()) r.min_obstacle_distance_m = min_dist;
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  // Acceptance.
  const Acceptance& a = s.acceptance;
  if (a.final_position_error_m)
    r.checks.push_back({"final_position_error_m", r.final_position_error_m, 0.0, *a.final_position_error_m,
                        r.final_position_error_m <= *a.final_position_error_m});
  if (s.goal.orientation)
    r.checks.push_back({"final_orientation_error", r.final_orientation_error, 0.0, a.final_orientation_error,
                        r.final_orientation_error <= a.final_orientation_error});
  if (a.settle_fraction) {
    const double f = r.settle_time_s / s.goal.t_f;
    r.checks.push_back({"settle_fraction_of_t_f", f, (*a.settle_fraction)[0], (*a.settle_fraction)[1],
                        f >= (*a.settle_fraction)[0] && f <= (*a.settle_fraction)[1]});
  }
  if (a.min_obstacle_distance_m && r.min_obstacle_distance_m)
    r.checks.push_back({"min_obstacle_distance_m", *r.min_obstacle_distance_m, *a.min_obstacle_distance_m, INFINITY,
                        *r.min_obstacle_distance_m > *a.min_obstacle_distance_m && r.obstacle_contact_steps == 0});
  if (a.joint_limits)
    r.checks.push_back({"min_joint_limit_margin_rad", r.min_joint_limit_margin_rad, 0.0, INFINITY,
                        r.min_joint_limit_margin_rad > 0.0});
  if (a.joint_speed_limits)
    r.checks.push_back({"max_speed_ratio", r.max_speed_ratio, 0.0, 1.0, r.max_speed_ratio <= 1.0});
  r.checks.push_back({"controller_error_steps", static_cast<double>(r.controller_error_steps), 0.0, 0.0,
                      r.controller_error_steps == 0});
  r.passed = true;
  for (const auto& c : r.checks) r.passed = r.passed && c.passed;

  nlohmann::json j;
  j["scenario"] = r.scenario;
  j["scenario_file"] = s.file;
  j["controller"] = r.controller;
  j["disturbance_observer_gain"] = r.observer_gain > 0.0 ? nlohmann::json(r.observer_gain) : nlohmann::json(nullptr);
  j["t_f"] = r.t_f;
  j["duration"] = r.duration;
  j["initial_distance_m"] = r.initial_distance_m;
  j["final_position_error_m"] = r.final_position_error_m;
  j["final_orientation_error"] = s.goal.orientation ? nlohmann::json(r.final_orientation_error) : nlohmann::json(nullptr);
  j["end_position_error_m"] = r.end_position_error_m;
  j["end_orientation_error"] = s.goal.orientation ? nlohmann::json(r.end_orientation_error) : nlohmann::json(nullptr);
  j["settle_time_s"] = r.settle_time_s;
  j["min_obstacle_distance_m"] = optionalNumber(r.min_obstacle_distance_m);
  j["obstacle_contact_steps"] = r.obstacle_contact_steps;
  j["max_tracking_error_m"] = r.max_tracking_error_m;
  j["min_joint_limit_margin_rad"] = r.min_joint_limit_margin_rad;
  j["min_joint_limit_margin_joint"] = r.min_margin_joint;
  j["max_joint_limit_activation"] = r.max_joint_limit_activation;
  j["max_speed_ratio"] = r.max_speed_ratio;
  j["max_speed_coordinate"] = r.max_speed_coordinate;
  j["max_speed"] = r.max_speed;
  j["max_speed_time_s"] = r.max_speed_time_s;
  j["saturation_steps"] = r.saturation_steps;
  j["controller_error_steps"] = r.controller_error_steps;
  j["wall_time_s"] = r.wall_time_s;
  nlohmann::json checks = nlohmann::json::array();
  for (const auto& c : r.checks)
    checks.push_back({{"name", c.name}, {"value", c.value},
                      {"low", std::isfinite(c.threshold_low) ? nlohmann::json(c.threshold_low) : nlohmann::json(nullptr)},
                      {"high", std::isfinite(c.threshold_high) ? nlohmann::json(c.threshold_high) : nlohmann::json(nullptr)},
                      {"passed", c.passed}});
  j["checks"] = checks;
  j["passed"] = r.passed;
  std::ofstream(out_dir / "result.json") << j.dump(2) << "\n";
  return r;
}

std::string summaryLine(const ScenarioResult& r) {
  char buf[512];
  std::snprintf(buf, sizeof buf, "%s %s: |e_p(t_f)| %.2f mm, |e_o(t_f)| %.4f, settled %.3f s (%.2f t_f), ",
                r.scenario.c_str(), r.controller.c_str(), 1e3 * r.final_position_error_m, r.final_orientation_error,
                r.settle_time_s, r.settle_time_s / r.t_f);
  std::string line = buf;
  if (r.min_obstacle_distance_m) {
    std::snprintf(buf, sizeof buf, "min obstacle distance %.3f m (%d contact steps), ", *r.min_obstacle_distance_m,
                  r.obstacle_contact_steps);
    line += buf;
  }
  std::snprintf(buf, sizeof buf,
                "joint-limit margin %.3f rad (%s), max |e - e_d| %.2f mm, max speed %.2fx its limit (%s, %.2f at %.3f s): %s",
                r.min_joint_limit_margin_rad, r.min_margin_joint.c_str(), 1e3 * r.max_tracking_error_m, r.max_speed_ratio,
                r.max_speed_coordinate.c_str(), r.max_speed, r.max_speed_time_s, r.passed ? "PASS" : "FAIL");
  return line + buf;
}

}  // namespace rhid::sim
