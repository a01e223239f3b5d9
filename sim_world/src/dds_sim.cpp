#include "rhid/sim/dds_sim.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <thread>
#include <vector>

#include "rhid/common/error.hpp"
#include "rhid/dds/run_mode.hpp"
#include "rhid/model/pose_msg.hpp"
#include "rhid/sim/world_file.hpp"

namespace rhid::sim {

static_assert(kWireNameLength == static_cast<std::size_t>(msg::kNameLength), "the world loader's name limit is the IDL's");

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

// How far an object may start inside another body: 0 is resting on it; the rest allows for the
// rounding of the file's numbers (Bullet's contact solve takes out a penetration this small
// within a step or two).
constexpr double kObjectStartTolerance = 1e-3;  // m

std::string secondsText(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g s", s);
  return buf;
}

struct Tracked {
  std::string name;
  int id;
  enum Kind { kRobotBase, kRobotEe, kObject, kObstacle, kBin } kind;
  int index;  // robot / object / obstacle / bin index
  int link = -1;
};

struct Captured {
  std::uint64_t frame;
  long publish_step;
  std::int64_t stamp_ns;
  msg::MocapFrame msg;
};

// A FIFO of captured frames with a fixed capacity, allocated once.
class InFlight {
 public:
  explicit InFlight(std::size_t capacity) : ring_(std::max<std::size_t>(capacity, 1)) {}
  bool empty() const { return size_ == 0; }
  const Captured& front() const { return ring_[head_]; }
  void pop() {
    head_ = (head_ + 1) % ring_.size();
    --size_;
  }
  void push(Captured&& c) {
    if (size_ == ring_.size()) throw Error("mocap: more frames in flight than the latency allows (" + std::to_string(size_) + ")");
    ring_[(head_ + size_) % ring_.size()] = std::move(c);
    ++size_;
  }

 private:
  std::vector<Captured> ring_;
  std::size_t head_ = 0, size_ = 0;
};

}  // namespace

int runDdsSim(DdsSimOptions& opt) {
  auto log = process::setupLogging("sim_world", opt.common);
  process::installStopHandlers();
  const WorldFile wf = loadWorldFile(opt.common.config);
  const dds::RunMode mode = opt.clock == "lockstep" ? dds::RunMode::Lockstep : dds::RunMode::RealTime;
  const unsigned seed = opt.seed >= 0 ? static_cast<unsigned>(opt.seed) : wf.mocap.seed;

  WorldConfig wc;
  wc.solver_iterations = wf.solver_iterations;
  wc.solver_warm_start = wf.solver_warm_start;
  World world(wc);
  const double dt = wc.dt;
  const int nr = static_cast<int>(wf.robots.size());
  std::vector<int> robots;
  for (const WorldRobot& r : wf.robots) {
    RobotSpec spec;
    spec.name = r.name;
    spec.urdf = r.urdf;
    spec.parameters = r.parameters;
    spec.q0 = r.q0;
    spec.gripper_opening0 = r.gripper_opening;
    robots.push_back(world.addRobot(spec));
    world.setGripper(robots.back(), r.gripper_opening);
  }
  std::vector<int> obstacles;
  for (const ScenarioObstacle& ob : wf.obstacles) obstacles.push_back(addScenarioObstacle(world, ob));
  std::vector<int> objects, bins;
  for (const WorldObject& o : wf.objects) objects.push_back(world.addObject({o.name, o.shape, o.pose, o.mass, o.friction}));
  for (const WorldBin& b : wf.bins) bins.push_back(world.addBin(b.name, b.pose, b.outer_half_xy, b.height, b.wall_thickness));
  // Robots that overlap each other or an obstacle at the start are a penetration the plant
  // resolves violently; measured in Bullet on the collision shapes, as the runs' distances are.
  for (int i = 0; i < nr; ++i) {
    for (int j = i + 1; j < nr; ++j)
      if (const std::string why = startOverlap(world, robots[j], world.distanceBetweenRobots(robots[j], robots[i], 0.05));
          !why.empty())
        throw Error(wf.file + ": /robots/" + std::to_string(j) + "/q0: expected a start clear of robot \"" + wf.robots[i].name +
                    "\" (" + why + ")");
    for (std::size_t k = 0; k < obstacles.size(); ++k)
      if (const std::string why = startOverlap(world, robots[i], world.distanceToObstacle(robots[i], obstacles[k], 0.05));
          !why.empty())
        throw Error(wf.file + ": /obstacles/" + std::to_string(k) + ": expected an obstacle clear of robot \"" +
                    wf.robots[i].name + "\" at the start (" + why + ")");
    for (std::size_t k = 0; k < bins.size(); ++k)
      if (const std::string why = startOverlap(world, robots[i], world.distanceToObstacle(robots[i], bins[k], 0.05));
          !why.empty())
        throw Error(wf.file + ": /bins/" + std::to_string(k) + "/pose: expected a bin clear of robot \"" +
                    wf.robots[i].name + "\" at the start (" + why + ")");
  }
  // Objects may rest on a surface (a distance of 0, give or take the rounding of the file's
  // numbers), not start inside anything: the solver would push them out at once.
  using Kind = World::BodyKind;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const auto check = [&](Kind kind, int index, const std::string& what) {
      const DistanceResult d = world.distanceFromObject(objects[i], kind, index, 0.01);
      if (!d.valid || d.distance >= -kObjectStartTolerance) return;
      char depth[64];
      std::snprintf(depth, sizeof depth, "%.2f mm", -1e3 * d.distance);
      const std::string into = kind == Kind::kRobot ? "its " + world.linkName(index, d.other_link) : "it";
      throw Error(wf.file + ": /objects/" + std::to_string(i) + "/pose: expected an object clear of " + what +
                  " at the start (it is " + depth + " into " + into + "; resting on a surface is fine)");
    };
    check(Kind::kFloor, -1, "the floor");
    for (std::size_t k = 0; k < obstacles.size(); ++k) check(Kind::kObstacle, obstacles[k], "obstacle \"" + wf.obstacles[k].name + "\"");
    for (std::size_t k = 0; k < bins.size(); ++k) check(Kind::kObstacle, bins[k], "bin \"" + wf.bins[k].name + "\"");
    for (int k = 0; k < nr; ++k) check(Kind::kRobot, robots[k], "robot \"" + wf.robots[k].name + "\"");
    for (std::size_t k = 0; k < i; ++k) check(Kind::kObject, objects[k], "object \"" + wf.objects[k].name + "\"");
  }

  std::vector<Tracked> tracked;
  for (int i = 0; i < nr; ++i) {
    tracked.push_back({robotBaseBody(wf.robots[i]), 100 * wf.robots[i].id, Tracked::kRobotBase, i,
                       world.linkId(robots[i], "base_footprint")});
    tracked.push_back({robotEndEffectorBody(wf.robots[i]), 100 * wf.robots[i].id + 1, Tracked::kRobotEe, i,
                       world.linkId(robots[i], "end_effector")});
  }
  for (std::size_t i = 0; i < objects.size(); ++i) tracked.push_back({wf.objects[i].name, 1000 + int(i), Tracked::kObject, int(i)});
  for (std::size_t i = 0; i < obstacles.size(); ++i) tracked.push_back({wf.obstacles[i].name, 2000 + int(i), Tracked::kObstacle, int(i)});
  for (std::size_t i = 0; i < bins.size(); ++i) tracked.push_back({wf.bins[i].name, 3000 + int(i), Tracked::kBin, int(i)});
  if (tracked.size() > static_cast<std::size_t>(msg::kMaxBodies))
    throw Error(wf.file + ": /robots, /objects, /obstacles, /bins: expected at most " + std::to_string(msg::kMaxBodies) +
                " tracked bodies (2 per robot, 1 per object, obstacle and bin: what a mocap frame holds), got " +
                std::to_string(tracked.size()));

  // DDS.
  auto participant = dds::makeParticipant(opt.common.dds, opt.common.domain, {opt.common.dds_config, "sim_world"});
  // One joint-state writer per robot, each in the robot's partition (dds::robotPartition).
  std::vector<dds::Writer<msg::JointState>> js_writers;
  js_writers.reserve(nr);
  for (int i = 0; i < nr; ++i) {
    dds::TopicSpec spec = dds::runTopic<msg::JointState>(mode);
    spec.qos.partition = dds::robotPartition(wf.robots[i].id);
    js_writers.push_back(participant->createWriter<msg::JointState>(spec));
  }
  auto mocap_writer = participant->createWriter<msg::MocapFrame>(dds::runTopic<msg::MocapFrame>(mode));
  auto clock_writer = participant->createWriter<msg::SimClock>(dds::runTopic<msg::SimClock>(mode));
  auto cmd_reader = participant->createReader<msg::ActuatorCommand>(dds::runTopic<msg::ActuatorCommand>(mode));
  auto grip_reader = participant->createReader<msg::GripperCommand>(dds::runTopic<msg::GripperCommand>(mode));
  auto status_reader = participant->createReader<msg::AgentStatus>(dds::runTopic<msg::AgentStatus>(mode));
  log->info("world {} ({} robots, {} obstacles, {} objects, {} bins), {} clock, {} s, DDS {} domain {}", wf.name, nr,
            obstacles.size(), objects.size(), bins.size(), opt.clock, opt.duration_s, opt.common.dds, opt.common.domain);
  process::signalReady(opt.common);

  auto robotIndex = [&](int id) {
    for (int i = 0; i < nr; ++i)
      if (wf.robots[i].id == id) return i;
    return -1;
  };
  std::vector<msg::AgentStatus> statuses;
  auto agentsAlive = [&]() {
    std::vector<bool> alive(nr, false);
    statuses.clear();
    status_reader.readAlive(statuses);
    for (const auto& s : statuses)
      if (int i = robotIndex(s.robot_id); i >= 0) alive[i] = true;
    return alive;
  };

  // Wait for every agent and the hub; name whoever is missing.
  {
    const auto deadline = Clock::now() + std::chrono::duration<double>(wf.peer_timeout_s);
    for (;;) {
      const std::vector<bool> alive = agentsAlive();
      std::vector<std::string> missing;
      for (int i = 0; i < nr; ++i)
        if (!alive[i]) missing.push_back("robot_agent --robot " + std::to_string(wf.robots[i].id) + " (" + wf.robots[i].name + ")");
      bool js_matched = true;
      for (const auto& w : js_writers) js_matched = js_matched && w.status().matched >= 1;
      if (cmd_reader.status().matched < nr || !js_matched)
        if (missing.empty()) missing.push_back("the agents' joint-state readers / command writers");
      if (mocap_writer.status().matched < 1) missing.push_back("hub (no reader of rhid/mocap_frame)");
      if (missing.empty()) break;
      if (process::stopRequested()) return process::stopExitCode();
      if (Clock::now() > deadline) {
        std::string list;
        for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
        log->error("peers missing after {:.0f} s: {}", wf.peer_timeout_s, list);
        process::writeResult(opt.common, "sim_world", {{"passed", false}, {"error", "peers missing: " + list}});
        return 3;
      }
      status_reader.waitForData(100ms);
    }
    log->info("all {} agents and the hub are present", nr);
  }

  // Mocap schedule: frame n (from 1) captured at step round((n-1) * (1/rate) / dt), published
  // latency later.
  const long latency_steps = std::lround(wf.mocap.latency_s / dt);
  const double capture_period_steps = 1.0 / (wf.mocap.rate_hz * dt);
  std::uint64_t next_frame = 1, last_published_frame = 0;
  msg::MocapFrame last_mocap{};  // the newest published, to re-send
  // Frames captured and not yet published, oldest first: a ring sized for the latency, so that
  // the loop does not allocate (a deque of frames this size allocates a block per frame).
  // (At most one frame is captured per step, and one per capture period.)
  InFlight in_flight(static_cast<std::size_t>(std::min<double>(latency_steps, std::ceil(latency_steps / capture_period_steps))) + 2);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  auto capture = [&](long step) {
    Captured c;
    c.frame = next_frame++;
    c.publish_step = step + latency_steps;
    c.stamp_ns = static_cast<std::int64_t>(std::llround(step * dt * 1e9));
    c.msg.frame_number = c.frame;
    c.msg.stamp_ns = c.stamp_ns;
    for (const Tracked& t : tracked) {
      Pose p;
      switch (t.kind) {
        case Tracked::kRobotBase:
        case Tracked::kRobotEe: p = world.linkPose(robots[t.index], t.link); break;
        case Tracked::kObject: p = world.objectPose(objects[t.index]); break;
        case Tracked::kObstacle: p = world.obstaclePose(obstacles[t.index]); break;
        case Tracked::kBin: p = wf.bins[t.index].pose; break;
      }
      if (wf.mocap.position_noise_m > 0)
        p.p += wf.mocap.position_noise_m * Vec3(noise(rng), noise(rng), noise(rng));
      if (wf.mocap.orientation_noise_rad > 0) {
        const Vec3 w = wf.mocap.orientation_noise_rad * Vec3(noise(rng), noise(rng), noise(rng));
        if (w.norm() > 0) p.R = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * p.R;
      }
      msg::RigidBody b{};
      b.id = t.id;
      b.name = std::string_view(t.name);
      b.pose = toMsg(p);
      b.tracking_valid = true;
      c.msg.bodies.push_back(b);
    }
    in_flight.push(std::move(c));
  };

  // Ground truth, every 10 steps.
  std::ofstream truth(std::filesystem::path(opt.common.out) / "sim_world.csv");
  truth << "t";
  for (const WorldRobot& r : wf.robots)
    truth << "," << r.name << "_x," << r.name << "_y," << r.name << "_yaw," << r.name << "_ee_x," << r.name << "_ee_y,"
          << r.name << "_ee_z," << r.name << "_min_obstacle_distance," << r.name << "_held";
  for (const WorldObject& o : wf.objects) truth << "," << o.name << "_x," << o.name << "_y," << o.name << "_z";
  if (nr > 1) truth << ",robot_robot_distance";
  truth << "\n";

  const long steps = std::lround(opt.duration_s / dt);
  std::vector<bool> held(nr, false);
  std::vector<long> held_at(nr, -1);
  std::vector<std::uint32_t> gripper_applied(nr, 0);
  std::vector<msg::GripperCommand> gripper_latest(nr);
  std::vector<bool> gripper_seen(nr, false);
  std::vector<msg::ActuatorCommand> latest(nr);
  std::vector<bool> have_latest(nr, false);
  std::vector<double> min_obstacle(nr, INFINITY);
  double min_robot_robot = INFINITY;
  std::vector<long> contact_steps(nr, 0);
  long late_commands = 0, overruns = 0, republished = 0, skipped_answers = 0;
  const auto wall_start = Clock::now();
  auto last_rtf_wall = wall_start;
  long last_rtf_step = 0;
  double rtf = 0.0;
  auto next_tick = Clock::now();
  bool stopped = false;

  auto takeGripper = [&]() {
    grip_reader.takeEach([&](const msg::GripperCommand& g) {
      if (int i = robotIndex(g.robot_id); i >= 0 && (!gripper_seen[i] || g.command_seq >= gripper_latest[i].command_seq)) {
        gripper_latest[i] = g;
        gripper_seen[i] = true;
      }
    });
  };
  // up_to: in lockstep, the gripper command the applied actuator command was computed with; a
  // newer one (the agent may already have answered the next step) waits for its own step.
  auto applyGripper = [&](int i, std::uint32_t up_to) {
    if (!gripper_seen[i] || gripper_latest[i].command_seq <= gripper_applied[i]) return;
    if (gripper_latest[i].command_seq > up_to) return;
    const msg::GripperCommand& g = gripper_latest[i];
    switch (g.action) {
      case msg::GripperAction::Open: world.openGripper(robots[i]); break;
      case msg::GripperAction::Close: world.closeGripper(robots[i]); break;
      case msg::GripperAction::Position: world.setGripper(robots[i], g.target_opening); break;
    }
    gripper_applied[i] = g.command_seq;
    log->info("step {}: {} gripper command {} applied", world.stepCount(), wf.robots[i].name, g.command_seq);
  };
  auto hold = [&](int i, long k, const std::string& why) {
    if (held[i]) return;
    held[i] = true;
    held_at[i] = k;
    world.holdRobot(robots[i]);
    log->error("step {}: {}: holding {} (brakes and gravity compensation)", k, why, wf.robots[i].name);
  };

  // Lockstep with a one-step command delay (lockstep_command_delay_steps = 1): the command
  // sim_world applies over step k answers the joint state of step k-1 (of step 0 for k = 0), so
  // Bullet computes step k while the agents compute their answers to step k. Real time behaves
  // the same way: an answer arrives after sim_world has stepped on.
  const int delay = mode == dds::RunMode::Lockstep ? wf.lockstep_command_delay_steps : 0;
  std::vector<std::array<msg::JointState, 2>> sent(nr);  // joint states by step parity, to re-send
  // Commands by step (step % 4), so the one for the step being applied is found whatever came after it.
  std::vector<std::array<msg::ActuatorCommand, 4>> answers(nr);
  std::vector<std::array<bool, 4>> have_answer(nr, std::array<bool, 4>{false, false, false, false});
  std::vector<msg::ActuatorCommand> applied(nr);  // the command applied over the current step
  std::vector<bool> got(nr, false);
  double command_wait_s = 0.0, physics_s = 0.0;  // wall time waiting for the agents' commands, in Bullet
  bool hub_step_answered = false;  // lockstep: a step with hub data (a mocap frame) has been answered
  auto hasAnswer = [&](int i, long step) {
    const std::size_t slot = static_cast<std::size_t>(step) % 4;
    return have_answer[i][slot] && answers[i][slot].step == static_cast<std::uint64_t>(step);
  };
  auto gather = [&]() {
    cmd_reader.takeEach([&](const msg::ActuatorCommand& c) {
      const int i = robotIndex(c.robot_id);
      if (i < 0) return;
      if (!have_latest[i] || c.step >= latest[i].step) {
        latest[i] = c;
        have_latest[i] = true;
      }
      answers[i][c.step % 4] = c;
      have_answer[i][c.step % 4] = true;
    });
    takeGripper();
  };
  // Lockstep: wait until every robot not held has answered `step` (re-sending its joint states
  // from `step` to `newest`, the newest published, when the answer is late); false when a stop
  // was requested. Re-sending only `step` would push a newer step out of the agent's 4-deep
  // reader, and the agent would skip it.
  auto waitForAnswers = [&](long step, long newest, long k) {
    const auto wait_start = Clock::now();
    auto last_send = wait_start;
    for (;;) {
      gather();
      bool done = true;
      for (int i = 0; i < nr; ++i) {
        // An agent that has answered a later step will not answer this one (it missed the
        // step's joint state, seen once at the start across vendors): it is not waited for.
        got[i] = hasAnswer(i, step) || (have_latest[i] && latest[i].step > static_cast<std::uint64_t>(step));
        done = done && (got[i] || held[i]);
      }
      if (done || process::stopRequested()) break;
      cmd_reader.waitForData(5ms);
      const auto now = Clock::now();
      if (now - last_send > 20ms) {
        bool resent = false;
        for (int i = 0; i < nr; ++i)
          if (!got[i] && !held[i]) {
            for (long j = step; j <= newest; ++j) js_writers[i].write(sent[i][static_cast<std::size_t>(j) % 2]);
            ++republished;
            resent = true;
          }
        // And the newest mocap frame: the agents may be waiting for the hub's data of it, and
        // a first frame written before the hub's reader had matched across vendors is never
        // delivered (volatile); the hub writes that frame's data again for a repeat.
        if (resent && last_published_frame > 0) mocap_writer.write(last_mocap);
        last_send = now;
      }
      // The world does not move while it waits, so a silent agent costs time, not safety:
      // hold it only after agent_timeout_s without its command. Its status liveliness alone
      // is not enough here: a live agent on an overloaded machine lost it (2 s lease) and was
      // held for nothing. A dead one is named as gone.
      // Until the first step that needs the hub's data has been answered, the agents may
      // still be waiting on discovery between vendors (a Fast DDS writer's first samples reach
      // a Cyclone reader only once Cyclone has discovered it, seen to take 5-6 s): allow
      // peer_timeout_s then.
      const double timeout = hub_step_answered ? wf.agent_timeout_s : wf.peer_timeout_s;
      if (now - wait_start > std::chrono::duration<double>(timeout)) {
        const std::vector<bool> alive = agentsAlive();
        for (int i = 0; i < nr; ++i)
          if (!got[i] && !held[i])
            hold(i, k, "no command from robot_agent of " + wf.robots[i].name + " for " + secondsText(timeout) +
                           (alive[i] ? "" : "; it is gone (its status lost liveliness)"));
      }
    }
    if (nr > 0 && sent[0][static_cast<std::size_t>(step) % 2].mocap_frame > 0) hub_step_answered = true;
    command_wait_s += std::chrono::duration<double>(Clock::now() - wait_start).count();
    return !process::stopRequested();
  };
  // Heap allocations of the loop once warm (counted when the tests preload the probe).
  constexpr long kAllocationWarmupSteps = 200;
  process::LoopAllocations loop_allocations;
  for (long k = 0;; ++k) {
    if (process::stopRequested()) {
      stopped = true;
      break;
    }
    if (k == kAllocationWarmupSteps) loop_allocations.begin(k);
    const double t = k * dt;
    const std::int64_t stamp = static_cast<std::int64_t>(std::llround(t * 1e9));
    // Mocap: publish what is due, capture when due. With the command delay, the agents answer
    // step k-1 with the hub's data of the frame that step names: a newer frame goes out only
    // once they have (its hub data would otherwise race their reads).
    if (static_cast<double>(k) >= std::round((next_frame - 1) * capture_period_steps)) capture(k);
    if (delay > 0 && k > 0 && !in_flight.empty() && in_flight.front().publish_step <= k &&
        !waitForAnswers(k - 1, k - 1, k)) {
      stopped = true;
      break;
    }
    while (!in_flight.empty() && in_flight.front().publish_step <= k) {
      mocap_writer.write(in_flight.front().msg);
      last_mocap = in_flight.front().msg;
      last_published_frame = in_flight.front().frame;
      in_flight.pop();
    }
    // Encoders.
    for (int i = 0; i < nr; ++i) {
      const RobotState s = world.robotState(robots[i]);
      msg::JointState& js = sent[i][static_cast<std::size_t>(k) % 2];
      js.robot_id = wf.robots[i].id;
      js.step = static_cast<std::uint64_t>(k);
      js.stamp_ns = stamp;
      for (int j = 0; j < kNv; ++j) {
        js.q[j] = s.q[j];
        js.qd[j] = s.qd[j];
      }
      js.gripper_opening = s.gripperOpening();
      js.mocap_frame = last_published_frame;
      const VecA applied_tau = world.appliedActuatorTorques(robots[i]);
      for (int j = 0; j < kNumActuators; ++j) js.tau_applied[j] = applied_tau[j];
      js_writers[i].write(js);
    }
    msg::SimClock clk{};
    clk.step = static_cast<std::uint64_t>(k);
    clk.sim_time_ns = stamp;
    clk.step_ns = static_cast<std::int64_t>(std::llround(dt * 1e9));
    clk.mode = mode == dds::RunMode::Lockstep ? msg::ClockMode::Lockstep : msg::ClockMode::RealTime;
    clk.real_time_factor = rtf;
    clk.finished = k >= steps;
    // Every 10 steps (and the last): its readers watch for the run's end and show progress; in
    // lockstep the joint states carry each step.
    if (k % 10 == 0 || clk.finished) clock_writer.write(clk);
    if (k % 10 == 0) {
      truth << t;
      for (int i = 0; i < nr; ++i) {
        const RobotState s = world.robotState(robots[i]);
        const Pose ee = world.linkPose(robots[i], tracked[2 * i + 1].link);
        double dmin = INFINITY;
        for (int o : obstacles) dmin = std::min(dmin, world.distanceToObstacle(robots[i], o, 0.5).distance);
        for (int b : bins) dmin = std::min(dmin, world.distanceToObstacle(robots[i], b, 0.5).distance);
        min_obstacle[i] = std::min(min_obstacle[i], dmin);
        truth << "," << s.q[0] << "," << s.q[1] << "," << s.q[2] << "," << ee.p.x() << "," << ee.p.y() << "," << ee.p.z()
              << "," << (std::isfinite(dmin) ? dmin : -1.0) << "," << (held[i] ? 1 : 0);
      }
      for (int o : objects) {
        const Pose p = world.objectPose(o);
        truth << "," << p.p.x() << "," << p.p.y() << "," << p.p.z();
      }
      if (nr > 1) {
        const double d = world.distanceBetweenRobots(robots[0], robots[1], 0.5).distance;
        min_robot_robot = std::min(min_robot_robot, d);
        truth << "," << (std::isfinite(d) ? d : -1.0);
      }
      truth << "\n";
    }
    if (k >= steps) break;

    // Commands for step k.
    if (mode == dds::RunMode::Lockstep) {
      const long answered = delay > 0 && k > 0 ? k - 1 : k;
      if (!waitForAnswers(answered, k, k)) {
        stopped = true;
        break;
      }
      for (int i = 0; i < nr; ++i) {
        if (!got[i]) continue;
        if (hasAnswer(i, answered)) {
          applied[i] = answers[i][static_cast<std::size_t>(answered) % 4];
          continue;
        }
        // Skipped by its agent: apply the answer to the next step it did answer.
        long next = answered + 1;
        while (!hasAnswer(i, next) && next < answered + 4) ++next;
        applied[i] = hasAnswer(i, next) ? answers[i][static_cast<std::size_t>(next) % 4] : latest[i];
        ++skipped_answers;
        log->warn("step {}: robot_agent of {} did not answer step {}: applying its answer to step {}", k,
                  wf.robots[i].name, answered, applied[i].step);
      }
      // Gripper commands the actuator command depends on.
      for (int i = 0; i < nr; ++i) {
        if (held[i] || !got[i]) continue;
        const auto wait_start2 = Clock::now();
        auto missing = [&] {
          const std::uint32_t needed = applied[i].gripper_command_seq;
          return needed > 0 && (!gripper_seen[i] || gripper_latest[i].command_seq < needed);
        };
        while (missing() &&
               Clock::now() - wait_start2 < std::chrono::duration<double>(wf.agent_timeout_s)) {
          grip_reader.waitForData(5ms);
          takeGripper();
        }
        applyGripper(i, applied[i].gripper_command_seq);
      }
    } else {
      gather();
      for (int i = 0; i < nr; ++i) {
        if (held[i]) continue;
        if (have_latest[i] && latest[i].step + 1 < static_cast<std::uint64_t>(k)) ++late_commands;
        const long age = have_latest[i] ? k - static_cast<long>(latest[i].step) : k;
        if (age * dt > wf.command_timeout_s && k * dt > wf.command_timeout_s)
          hold(i, k, "no command from robot_agent of " + wf.robots[i].name + " for " + std::to_string(age) + " steps");
        applyGripper(i, std::numeric_limits<std::uint32_t>::max());
        if (have_latest[i]) applied[i] = latest[i];
      }
    }
    for (int i = 0; i < nr; ++i) {
      if (held[i] || !have_latest[i]) continue;
      VecA tau;
      for (int j = 0; j < kNumActuators; ++j) tau[j] = applied[i].tau[j];
      world.setActuatorTorques(robots[i], tau);
    }
    const auto step_start = Clock::now();
    world.step();
    physics_s += std::chrono::duration<double>(Clock::now() - step_start).count();
    for (int i = 0; i < nr; ++i)
      if (world.contacts(robots[i]).obstacle_points > 0) ++contact_steps[i];
    // Real-time pacing and the real-time factor.
    const auto now = Clock::now();
    if (mode == dds::RunMode::RealTime) {
      next_tick += std::chrono::microseconds(1000);
      if (now > next_tick + 1ms) {
        ++overruns;
        next_tick = now;
      } else {
        std::this_thread::sleep_until(next_tick);
      }
    }
    if (now - last_rtf_wall > 1s) {
      rtf = (k - last_rtf_step) * dt / std::chrono::duration<double>(now - last_rtf_wall).count();
      last_rtf_wall = now;
      last_rtf_step = k;
    }
  }
  loop_allocations.end(static_cast<long>(world.stepCount()));
  truth.flush();
  // The final SimClock ends the other processes: make sure it is delivered before leaving. A
  // run stopped by a signal wrote no final clock; waiting would only wait out a dead reader
  // (a killed hub's, until its lease ends), as the launcher's teardown did for 2 s.
  if (!stopped) clock_writer.waitForAcknowledgments(2s);
  const double wall = std::chrono::duration<double>(Clock::now() - wall_start).count();
  const double sim_time = world.time();
  nlohmann::json result;
  result["passed"] = !stopped;
  result["clock"] = opt.clock;
  result["steps"] = world.stepCount();
  result["sim_time_s"] = sim_time;
  result["wall_time_s"] = wall;
  result["real_time_factor"] = wall > 0 ? sim_time / wall : 0.0;
  result["physics_s"] = physics_s;
  if (mode == dds::RunMode::Lockstep) result["lockstep_command_wait_s"] = command_wait_s;
  result["late_commands"] = late_commands;
  result["overruns"] = overruns;
  result["republished_joint_states"] = republished;
  result["loop_heap_allocations"] = loop_allocations.json(true);
  if (mode == dds::RunMode::Lockstep) {
    result["lockstep_command_delay_steps"] = delay;
    result["lockstep_unanswered_steps"] = skipped_answers;
  }
  if (nr > 1) result["min_robot_robot_distance_m"] = std::isfinite(min_robot_robot) ? nlohmann::json(min_robot_robot) : nlohmann::json(nullptr);
  nlohmann::json rs = nlohmann::json::array();
  for (int i = 0; i < nr; ++i) {
    const Pose ee = world.linkPose(robots[i], tracked[2 * i + 1].link);
    rs.push_back({{"id", wf.robots[i].id},
                  {"name", wf.robots[i].name},
                  {"held", held[i]},
                  {"held_at_step", held_at[i]},
                  {"end_effector", {ee.p.x(), ee.p.y(), ee.p.z()}},
                  {"min_obstacle_distance_m", std::isfinite(min_obstacle[i]) ? nlohmann::json(min_obstacle[i]) : nlohmann::json(nullptr)},
                  {"obstacle_contact_steps", contact_steps[i]},
                  {"saturated_commands", world.actuatorStats(robots[i]).saturated},
                  {"rejected_commands", world.actuatorStats(robots[i]).rejected_commands}});
  }
  result["robots"] = rs;
  nlohmann::json os = nlohmann::json::array();
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const Pose p = world.objectPose(objects[i]);
    os.push_back({{"name", wf.objects[i].name}, {"position", {p.p.x(), p.p.y(), p.p.z()}}});
  }
  result["objects"] = os;
  process::writeResult(opt.common, "sim_world", result);
  log->info("{}: {} steps, {:.2f} s simulated in {:.2f} s ({:.1f}x real time), {} late commands, {} overruns, {} re-sent states",
            stopped ? "stopped" : "finished", world.stepCount(), sim_time, wall, wall > 0 ? sim_time / wall : 0.0, late_commands,
            overruns, republished);
  return stopped ? process::stopExitCode() : 0;
}

}  // namespace rhid::sim
