// robot_agent: one robot's controller as a process. It reads its joint states (1 kHz, from
// sim_world) and the hub's data (its own end-effector pose from mocap, the obstacle set, the
// target frames), runs the RHID controller (or a baseline) at every joint state, and publishes
// actuator torques, gripper commands, its status and telemetry. As in the paper, task errors
// use the external (mocap) measurement and the dynamics the encoders. The agent either
// regulates one goal (a distributed scenario) or runs a timed mission (mission_fsm).
//   robot_agent --robot ID --config AGENT.json --domain N --dds cyclone|fast --out DIR [--ready-fd FD]
//
// Lockstep: the answer to step k is computed from the JointState of step k, the hub's data of
// exactly the mocap frame that JointState names, and (missions) the other agents' status of
// step k - 1, all waited for, so a run is deterministic. Real time: each JointState is answered
// with the newest data; skipped steps and compute overruns are counted as deadline misses.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>

#include "agent_tasks.hpp"
#include "rhid/common/error.hpp"
#include "rhid/common/json_reader.hpp"
#include "rhid/common/process.hpp"
#include "rhid/common/limits.hpp"
#include "rhid/control/controller_config.hpp"
#include "rhid/dds/run_mode.hpp"
#include "rhid/model/pose_msg.hpp"
#include "rhid/mission/feasibility.hpp"
#include "rhid/mission/mission.hpp"
#include "rhid/model/algorithms.hpp"

using namespace rhid;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

// How far (m, and rad of rotation) the hub's pose of a fixed mission frame may be from the
// mission's: the wire carries doubles, so anything beyond rounding is a different pose.
constexpr double kFixedFrameTolerance = 1e-6;

struct AgentConfig {
  std::string file;
  std::filesystem::path urdf, parameters;
  std::string clock;
  ControllerConfig controller;
  bool measure_mocap = true;
  std::optional<agent::GoalTaskConfig> task;  // one goal, or
  std::filesystem::path mission;              // a mission file
  int telemetry_decimation = 10;
  double peer_timeout_s = 30.0;
};

Quat readQuat(JsonObject& o, const std::string& key) {
  const Eigen::Vector4d v = o.vector<4>(key);
  if (std::abs(v.norm() - 1.0) > 1e-6) o.fail(key, "a unit quaternion [w, x, y, z]");
  return Quat(v[0], v[1], v[2], v[3]).normalized();
}

AgentConfig loadAgentConfig(const std::filesystem::path& file) {
  const nlohmann::json json = readJsonFile(file);
  JsonObject root(json, file.string(), "");
  AgentConfig c;
  c.file = file.string();
  if (root.has("description")) root.string("description");
  const std::filesystem::path dir = file.parent_path();
  auto existing = [&](JsonObject& o, const std::string& key) { return o.existingFile(key, dir); };
  JsonObject robot = root.object("robot");
  c.urdf = existing(robot, "urdf");
  c.parameters = existing(robot, "parameters");
  const Model model = loadModel(robot, "urdf", c.urdf, loadParameters(c.parameters));
  robot.finish();
  c.clock = root.choice("clock", {"lockstep", "real_time"});
  JsonObject ctl = root.object("controller");
  c.controller = readControllerConfig(ctl);
  c.measure_mocap = root.choice("measurement", {"mocap", "forward_kinematics"}) == "mocap";
  requireEndEffectorFrames(c.controller, ctl,
                           "the agent measures the end_effector link, by mocap or by forward kinematics");
  requireKnownFrames(c.controller, model, ctl);
  requireBufferFitsTheJoints(c.controller, model, ctl);
  if (root.has("task") == root.has("mission")) root.fail("task", "exactly one of \"task\" (one goal) and \"mission\" (a mission file)");
  if (root.has("task")) {
    JsonObject task = root.object("task");
    agent::GoalTaskConfig t;
    JsonObject goal = task.object("goal");
    t.goal.p = goal.position("position");
    if (goal.has("quaternion_wxyz")) {
      t.goal.R = readQuat(goal, "quaternion_wxyz");
      t.goal.orientation = true;
    } else {
      if (!goal.has("orientation") || goal.boolean("orientation")) goal.fail("quaternion_wxyz", "a goal orientation, or \"orientation\": false");
      t.goal.orientation = false;
    }
    if (const std::string why = mission::heightProblem(mission::reachableHeights(model), t.goal.p.z(), 0.0); !why.empty())
      goal.fail("position", "a position the end effector can reach; " + why);
    goal.finish();
    t.goal.t_f = task.within("t_f", 1e-3, kMaxSeconds, "a convergence time in seconds, at least 0.001 (one control step) and at most 1e6");
    t.start_s = task.nonNegativeSeconds("start_s");
    JsonObject acc = task.object("acceptance");
    t.position_threshold = acc.positiveLength("final_position_error_m");
    if (t.goal.orientation)
      t.orientation_threshold = acc.positiveAtMost("final_orientation_error", 1.0, kOrientationThresholdExpected);
    acc.finish();
    task.finish();
    c.task = t;
  } else {
    c.mission = existing(root, "mission");
    if (c.controller.type != "rhid" && c.controller.type != "pd")
      root.fail("controller", "an rhid or pd controller for a mission (the mission sets task stacks)");
  }
  JsonObject tel = root.object("telemetry");
  c.telemetry_decimation = tel.integer("decimation");
  if (c.telemetry_decimation < 1) tel.fail("decimation", "an integer >= 1");
  tel.finish();
  if (root.has("peer_timeout_s")) c.peer_timeout_s = root.seconds("peer_timeout_s");
  root.finish();
  return c;
}

// The hub's obstacles in the controller's form; the robot's own bodies are skipped.
int toControllerObstacles(const msg::ObstacleSet& set, int robot_id, std::array<Obstacle, 32>& out) {
  int n = 0;
  for (const msg::Obstacle& o : set.obstacles) {
    if (o.id / 1000 == robot_id) continue;
    if (n >= static_cast<int>(out.size())) break;
    Obstacle& c = out[n++];
    c.id = o.id;
    const Pose p = fromMsg(o.pose);
    c.center = p.p;
    c.velocity = Vec3(o.velocity[0], o.velocity[1], o.velocity[2]);
    switch (o.shape) {
      case msg::ObstacleShape::Sphere:
        c.shape = ObstacleShape::kSphere;
        c.size = Vec3(o.size[0], 0, 0);
        break;
      case msg::ObstacleShape::Box: {
        c.shape = ObstacleShape::kBox;
        c.size = 0.5 * Vec3(o.size[0], o.size[1], o.size[2]);
        const Vec3 x = p.R.col(0);
        c.yaw = std::atan2(x.y(), x.x());
        break;
      }
      case msg::ObstacleShape::Cylinder:
        c.shape = ObstacleShape::kCylinder;
        c.size = Vec3(o.size[0], 0.5 * o.size[1], 0);
        break;
    }
  }
  return n;
}

// The mission's feasibility check (rhid_mission check) for this robot's states, at load: a
// target no arm configuration reaches in height (or under the floor) is an error; the other
// findings (speed and torque estimates, the rough inverse kinematics) are warnings. This
// robot is checked with the agent's own model (its config's urdf and parameters), the
// mission's other robots, whose plans its targets may follow, with their nominal models.
void refuseTargetsOutOfReach(const mission::Mission& m, int robot_id, const Model& own, spdlog::logger& log) {
  const int index = [&] {
    for (std::size_t i = 0; i < m.robots.size(); ++i)
      if (m.robots[i].robot_id == robot_id) return static_cast<int>(i);
    return -1;
  }();
  if (index < 0) return;  // MissionTask names the missing robot
  const std::string& id = m.robots[index].id;
  std::vector<Model> others;
  others.reserve(m.robots.size());
  std::vector<const Model*> models;
  for (std::size_t i = 0; i < m.robots.size(); ++i) {
    if (static_cast<int>(i) == index) {
      models.push_back(&own);
      continue;
    }
    others.push_back(mission::loadNominalModel(m, i));
    models.push_back(&others.back());
  }
  const mission::FeasibilityReport report = mission::checkFeasibility(m, models);
  for (const mission::StateCheck& s : report.states) {
    if (s.robot != id || s.feasible) continue;
    if (s.out_of_reach)
      throw Error(m.file.string() + ": /robots/" + id + "/states/" + std::to_string(m.robots[index].stateIndex(s.state)) +
                  "/target: expected a target the end effector can reach, got (state " + s.state + ") " +
                  s.reach_problem);
    log.warn("mission {}: state {}: {} (rhid_mission check)", m.file.string(), s.state, s.reason);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"robot_agent: the RHID controller of one robot at 1 kHz, on DDS."};
  process::CommonOptions opt;
  int robot_id = 0;
  app.add_option("--robot", robot_id, "robot id (as in the world file)")->required()->check(CLI::Range(kMinRobotId, kMaxRobotId));
  process::addCommonOptions(app, opt);
  if (const int rc = process::parse(app, argc, argv, "robot_agent"); rc >= 0) return rc;
  const std::string name = "robot_agent_" + std::to_string(robot_id);
  try {
    auto log = process::setupLogging(name, opt);
    process::installStopHandlers();
    const AgentConfig cfg = loadAgentConfig(opt.config);
    const dds::RunMode mode = cfg.clock == "lockstep" ? dds::RunMode::Lockstep : dds::RunMode::RealTime;
    const Model model = loadModel(cfg.urdf, loadParameters(cfg.parameters));
    std::unique_ptr<Controller> controller = makeController(model, cfg.controller);
    std::optional<mission::Mission> mission;
    std::unique_ptr<agent::AgentTask> task;
    agent::MissionTask* mission_task = nullptr;
    if (cfg.task) {
      task = std::make_unique<agent::GoalTask>(*controller, *cfg.task);
    } else {
      mission = mission::loadMission(cfg.mission);
      // The task first: it refuses a start state outside the joint limits, naming the field,
      // before the check below would report the same as one state's warning.
      auto mt = std::make_unique<agent::MissionTask>(*mission, robot_id, model, static_cast<RhidController&>(*controller));
      refuseTargetsOutOfReach(*mission, robot_id, model, *log);
      mission_task = mt.get();
      task = std::move(mt);
    }

    auto p = dds::makeParticipant(opt.dds, opt.domain, {opt.dds_config, name});
    dds::TopicSpec state_spec = dds::runTopic<msg::JointState>(mode);
    state_spec.qos.partition = dds::robotPartition(robot_id);  // this robot's joint states only
    auto states = p->createReader<msg::JointState>(state_spec);
    auto poses = p->createReader<msg::RobotPose>(dds::runTopic<msg::RobotPose>(mode));
    auto obstacle_sets = p->createReader<msg::ObstacleSet>(dds::runTopic<msg::ObstacleSet>(mode));
    auto target_frames = p->createReader<msg::TargetFrame>(dds::runTopic<msg::TargetFrame>(mode));
    // The peers' statuses: a history of 4 per peer, so that in lockstep the previous step's status
    // is still there when the peer has already written this step's (see takeHub).
    dds::TopicSpec peer_spec = dds::runTopic<msg::AgentStatus>(mode);
    peer_spec.qos.depth = 4;
    auto peer_statuses = p->createReader<msg::AgentStatus>(peer_spec);
    auto sim_clock = p->createReader<msg::SimClock>(dds::runTopic<msg::SimClock>(mode));
    auto commands = p->createWriter<msg::ActuatorCommand>(dds::runTopic<msg::ActuatorCommand>(mode));
    auto grippers = p->createWriter<msg::GripperCommand>(dds::runTopic<msg::GripperCommand>(mode));
    // 4 deep like the peers' readers: a status written while the previous one is still being
    // delivered does not replace it (keep-last 1 would), so a peer gets every step's status.
    dds::TopicSpec status_spec = dds::runTopic<msg::AgentStatus>(mode);
    status_spec.qos.depth = 4;
    auto status_writer = p->createWriter<msg::AgentStatus>(status_spec);
    auto telemetry_writer = p->createWriter<msg::Telemetry>(dds::runTopic<msg::Telemetry>(mode));
    msg::AgentStatus status{};
    status.robot_id = robot_id;
    status.state_index = -1;
    status.phase = msg::AgentPhase::Starting;
    status.health = msg::Health::Ok;
    status.stamp_ns = -1;  // before step 0 (stamp 0): a peer never takes it for a step's status
    status_writer.write(status);
    log->info("robot {} agent: controller {}, {}, {} clock, DDS {} domain {}", robot_id, controller->name(),
              mission ? "mission " + mission->name : std::string("one goal"), cfg.clock, opt.dds, opt.domain);
    process::signalReady(opt);

    std::ofstream csv(std::filesystem::path(opt.out) / (name + ".csv"));
    csv << "step,t,state,ep_x,ep_y,ep_z,eo_x,eo_y,eo_z,sp_x,sp_y,sp_z,so_x,so_y,so_z,"
           "tau_1,tau_2,tau_3,tau_4,tau_5,tau_6,tau_7,tau_8,tau_9,"
           "q_x,q_y,q_yaw,q_1,q_2,q_3,q_4,q_5,f_jl_1,f_jl_2,f_jl_3,f_jl_4,f_jl_5,min_obstacle_distance,saturated";
    const std::vector<std::string> control_points = controller->controlPointNames();
    const int num_control_points = std::min<int>(static_cast<int>(control_points.size()), 8);
    for (int j = 0; j < num_control_points; ++j) csv << ",f_obs_" << control_points[j];
    // The plant's report of the torques it applied over the step before this one, and the
    // disturbance observer's estimate (0 when it is off).
    for (int j = 1; j <= kNumActuators; ++j) csv << ",tau_applied_" << j;
    for (const char* c : {"x", "y", "yaw", "1", "2", "3", "4", "5"}) csv << ",dob_" << c;
    csv << "\n";
    csv.precision(17);

    const int ee = model.frameIndex("end_effector");
    Data fk(model);
    std::array<Obstacle, 32> obs{};
    msg::RobotPose pose{};
    bool have_pose = false;
    msg::ObstacleSet set{};
    bool have_set = false;
    // Mission frames: the latest TargetFrame stamp per mission frame (-1: none).
    std::vector<std::int64_t> frame_stamp(mission ? mission->frames.size() : 0, -1);
    // A fixed mission frame must be where the hub puts it: the mission's checks used the
    // mission's pose, the states use the hub's. The first one that is not (index, pose).
    int fixed_mismatch = -1;
    Pose fixed_mismatch_pose = Pose::identity();
    std::uint64_t last_step = 0;
    DisturbanceObserverCounts observer_counts;  // the last step's, for the result
    std::int64_t last_stamp = -1;
    bool first = true, finished = false;
    msg::ActuatorCommand cmd{}, prev_cmd{};  // the answers to the last two steps
    cmd.robot_id = robot_id;
    prev_cmd.robot_id = robot_id;
    prev_cmd.step = std::numeric_limits<std::uint64_t>::max();
    // Lockstep: joint states taken but not answered yet, oldest first (sim_world's one-step
    // command delay lets it publish step k+1 before this agent has answered step k).
    // A fixed buffer (no heap in the loop): the reader keeps 4 per robot in lockstep.
    std::array<msg::JointState, 8> unanswered{};
    std::size_t num_unanswered = 0;
    std::uint32_t gripper_seq = 0;
    bool gripper_closed = false;
    long deadline_misses = 0, computed = 0;
    double worst_compute_us = 0.0;
    const auto start_wait = Clock::now();
    std::vector<msg::JointState> batch;
    batch.reserve(16);
    // Peers' statuses not yet applied (lockstep applies the previous step's, see takeHub).
    struct PeerQueue {
      std::array<msg::AgentStatus, 4> items{};
      std::size_t count = 0;
    };
    std::vector<PeerQueue> peer_queue(mission ? mission->robots.size() : 0);
    const bool has_peers = mission && mission->robots.size() > 1;

    auto takeHub = [&]() {
      poses.takeEach([&](const msg::RobotPose& rp) {
        if (rp.robot_id == robot_id && (!have_pose || rp.frame_number >= pose.frame_number)) {
          pose = rp;
          have_pose = true;
        }
      });
      obstacle_sets.takeEach([&](const msg::ObstacleSet& s) {
        if (!have_set || s.frame_number >= set.frame_number) {
          set = s;
          have_set = true;
        }
      });
      if (mission_task) {
        target_frames.takeEach([&](const msg::TargetFrame& tf) {
          const int i = mission->frameIndex(tf.name.view());
          if (i < 0 || tf.stamp_ns < frame_stamp[i]) return;
          frame_stamp[i] = tf.stamp_ns;
          if (tf.valid) {
            const Pose p = fromMsg(tf.pose);
            mission_task->frames().set(i, p);
            const mission::FrameSpec& spec = mission->frames[i];
            if (spec.kind == mission::FrameKind::kFixed && fixed_mismatch < 0 &&
                !((p.p - spec.pose.p).norm() <= kFixedFrameTolerance &&
                  Quat(p.R).angularDistance(Quat(spec.pose.R)) <= kFixedFrameTolerance)) {
              fixed_mismatch = i;
              fixed_mismatch_pose = p;
            }
          } else {
            mission_task->frames().invalidate(i);
          }
        });
        peer_statuses.takeEach([&](const msg::AgentStatus& s) {
          for (std::size_t r = 0; r < mission->robots.size(); ++r) {
            if (mission->robots[r].robot_id != s.robot_id || s.robot_id == robot_id) continue;
            PeerQueue& pq = peer_queue[r];
            if (s.stamp_ns < mission_task->peers().stamp_ns[r]) return;
            if (pq.count == pq.items.size()) {  // cannot happen in lockstep (a peer is at most one step ahead)
              for (std::size_t i = 1; i < pq.count; ++i) pq.items[i - 1] = pq.items[i];
              --pq.count;
            }
            pq.items[pq.count++] = s;
          }
        });
        // Lockstep: a peer may already have answered this step; its guards-relevant status is
        // the one of the previous step (stamp <= last_stamp), whatever the arrival order, so
        // that two runs see the same peer history. Real time: the newest.
        const std::int64_t cutoff = mode == dds::RunMode::Lockstep ? last_stamp : std::numeric_limits<std::int64_t>::max();
        for (std::size_t r = 0; r < mission->robots.size(); ++r) {
          PeerQueue& pq = peer_queue[r];
          std::size_t use = pq.count;
          for (std::size_t i = 0; i < pq.count; ++i)
            if (pq.items[i].stamp_ns <= cutoff) use = i;  // arrival order = write order (one writer)
          // None of the previous step, only later ones: the peer skipped it (sim_world holds a
          // robot it believes gone and steps on without it). Take the next one rather than wait
          // for a status that will never come.
          if (use == pq.count && pq.count > 0 && mission_task->peers().stamp_ns[r] < cutoff) use = 0;
          if (use == pq.count) continue;
          const msg::AgentStatus& s = pq.items[use];
          agent::PeerView& pv = mission_task->peers();
          pv.stamp_ns[r] = s.stamp_ns;
          mission::PeerStatus& ps = pv.peers[r];
          ps.valid = s.state_index >= 0 || s.phase != msg::AgentPhase::Starting;
          ps.state_index = s.state_index;
          ps.started = s.phase == msg::AgentPhase::Moving || s.phase == msg::AgentPhase::Gripping ||
                       s.phase == msg::AgentPhase::Idle || s.phase == msg::AgentPhase::Done;
          ps.reached = s.state_index >= 0 && s.stamp_ns - s.state_t0_ns >= s.state_td_ns && ps.started;
          ps.settled = s.settled;
          ps.gripper_closed = s.gripper_closed;
          std::size_t k = 0;
          for (std::size_t i = use + 1; i < pq.count; ++i) pq.items[k++] = pq.items[i];
          pq.count = k;
        }
      }
    };
    // Lockstep: everything this step depends on is there: the hub's data of the step's mocap
    // frame, and every peer's status of the previous step.
    auto hubComplete = [&](const msg::JointState& js) {
      if (js.mocap_frame > 0) {
        if (!have_pose || pose.frame_number < js.mocap_frame || !have_set || set.frame_number < js.mocap_frame) return false;
        if (mission_task)
          for (std::size_t i = 0; i < frame_stamp.size(); ++i)
            if (frame_stamp[i] < pose.stamp_ns) return false;
      }
      return true;
    };
    // Peers whose agent is gone (status liveliness lost while this agent waited for it):
    // no longer waited for; their guards see no status from then on.
    std::vector<char> peer_gone(mission ? mission->robots.size() : 0, 0);
    std::vector<msg::AgentStatus> alive_statuses;
    alive_statuses.reserve(16);
    auto peersComplete = [&]() {
      if (mission_task && last_stamp >= 0) {
        const agent::PeerView& pv = mission_task->peers();
        for (std::size_t r = 0; r < mission->robots.size(); ++r)
          if (mission->robots[r].robot_id != robot_id && !peer_gone[r] && pv.stamp_ns[r] < last_stamp) return false;
      }
      return true;
    };
    // Called while a peer's status is awaited: a peer whose status writer lost liveliness, and
    // has been waited for 2 s already, is taken as gone (sim_world holds its robot after
    // agent_timeout_s without commands and steps on).
    auto checkPeersAlive = [&](std::uint64_t step) {
      alive_statuses.clear();
      peer_statuses.readAlive(alive_statuses);
      for (std::size_t r = 0; r < mission->robots.size(); ++r) {
        const int id = mission->robots[r].robot_id;
        if (id == robot_id || peer_gone[r] || mission_task->peers().stamp_ns[r] >= last_stamp) continue;
        bool alive = false;
        for (const auto& a : alive_statuses) alive = alive || a.robot_id == id;
        if (alive) continue;
        peer_gone[r] = 1;
        mission_task->peers().peers[r].valid = false;
        log->error("step {}: robot_agent of robot {} is gone (its status lost liveliness): not waited for any more; "
                   "guards on it see no status",
                   step, id);
      }
    };
    long waits_for_hub = 0, waits_for_peers = 0;
    double input_wait_s = 0.0;
    // A hub reader that has delivered nothing at all after kSilentReader of waiting is created
    // anew, once: a fresh endpoint is announced and matched again. Seen once, unexplained: a
    // Cyclone agent's RobotPose reader never received the Fast DDS hub's poses while every
    // other pair matched (docs/dds-topics.md, "Lockstep").
    constexpr auto kSilentReader = 5s;
    bool hub_readers_renewed = false;
    const auto readerState = [](const dds::ReaderStatus& s) {
      return "its reader matched " + std::to_string(s.matched) + " writer(s) and took " + std::to_string(s.taken) +
             " sample(s)";
    };
    auto renewSilentHubReaders = [&]() {
      hub_readers_renewed = true;
      const auto renew = [&](auto& reader, const char* what) {
        const dds::ReaderStatus s = reader.status();
        if (s.taken > 0) return;
        log->warn("no {} from the hub after {} s ({}): creating the reader anew", what,
                  std::chrono::duration_cast<std::chrono::seconds>(kSilentReader).count(), readerState(s));
        const dds::TopicSpec spec = reader.topic();
        reader = p->createReader<typename std::remove_reference_t<decltype(reader)>::Message>(spec);
      };
      renew(poses, "robot pose");
      renew(obstacle_sets, "obstacle set");
      if (mission_task) renew(target_frames, "target frame");
    };

    bool sim_seen = false, sim_gone = false;
    bool sim_lapsing = false;           // sim_world's clock has no live writer ...
    Clock::time_point sim_lapse_start;  // ... since then
    auto last_peer_check = Clock::now();
    auto last_status_write = Clock::now();
    // Heap allocations of the loop once warm (counted when the tests preload the probe).
    constexpr long kAllocationWarmupSteps = 200;
    process::LoopAllocations loop_allocations;
    // The run ends with sim_world's last clock; joint states taken before it are still answered.
    while ((!finished || num_unanswered > 0) && !process::stopRequested()) {
      if (computed >= kAllocationWarmupSteps) loop_allocations.begin(computed);
      // sim_world gone without ending the run (its clock writer lost liveliness).
      if (Clock::now() - last_peer_check > 100ms) {
        last_peer_check = Clock::now();
        const dds::ReaderStatus cs = sim_clock.status();
        if (cs.alive_writers > 0) sim_seen = true;
        if (sim_seen && cs.alive_writers == 0) {
          sim_clock.takeEach([&](const msg::SimClock& c) { finished = finished || c.finished; });
          if (finished) break;  // it ended the run, then exited
          // A lapse shorter than kGoneAfterLapse is a stalled process, not a dead one.
          if (!sim_lapsing) sim_lapse_start = Clock::now();
          sim_lapsing = true;
          if (Clock::now() - sim_lapse_start >= dds::kGoneAfterLapse) {
            log->error("sim_world is gone (its clock lost liveliness) before the run ended");
            sim_gone = true;
            break;
          }
        } else {
          sim_lapsing = false;
        }
      }
      // The next joint state of this robot: in lockstep every step in order, in real time the newest.
      std::optional<msg::JointState> js;
      batch.clear();
      states.take(batch);
      if (mode == dds::RunMode::Lockstep) {
        for (const auto& s : batch) {
          if (s.robot_id != robot_id) continue;
          const auto end = unanswered.begin() + static_cast<std::ptrdiff_t>(num_unanswered);
          const auto at = std::find_if(unanswered.begin(), end, [&](const msg::JointState& u) { return u.step >= s.step; });
          if (at != end && at->step == s.step) continue;  // a re-sent step already waiting
          if (num_unanswered == unanswered.size()) {
            throw Error("lockstep: more than " + std::to_string(unanswered.size()) + " joint states of robot " +
                        std::to_string(robot_id) + " waiting to be answered");
          }
          std::move_backward(at, end, end + 1);
          *at = s;
          ++num_unanswered;
        }
        if (num_unanswered > 0) {
          js = unanswered[0];
          std::move(unanswered.begin() + 1, unanswered.begin() + static_cast<std::ptrdiff_t>(num_unanswered), unanswered.begin());
          --num_unanswered;
        }
      } else {
        for (const auto& s : batch)
          if (s.robot_id == robot_id && (!js || s.step >= js->step)) js = s;
      }
      sim_clock.takeEach([&](const msg::SimClock& c) { finished = finished || c.finished; });
      if (!js) {
        if (first && Clock::now() - start_wait > std::chrono::duration<double>(cfg.peer_timeout_s)) {
          log->error("sim_world missing: no joint state for robot {} after {:.0f} s", robot_id, cfg.peer_timeout_s);
          process::writeResult(opt, name, {{"passed", false}, {"error", "sim_world missing"}});
          return 3;
        }
        states.waitForData(5ms);
        continue;
      }
      if (!first && js->step <= last_step) {
        // sim_world re-sent a step: answer again.
        if (js->step == last_step) commands.write(cmd);
        else if (js->step == prev_cmd.step) commands.write(prev_cmd);
        continue;
      }
      if (!first && js->step > last_step + 1) deadline_misses += static_cast<long>(js->step - last_step - 1);
      // What the plant applied over the last period, for the disturbance observer (configured or not).
      if (!first) {
        VecA applied;
        for (int i = 0; i < kNumActuators; ++i) applied[i] = js->tau_applied[i];
        controller->reportAppliedTorques(applied, js->step == last_step + 1);
      }
      VecN q, qd;
      for (int i = 0; i < kNv; ++i) {
        q[i] = js->q[i];
        qd[i] = js->qd[i];
      }
      if (first && mission_task && (q - mission_task->robot().start_q).cwiseAbs().maxCoeff() > 1e-6) {
        log->error("the world's start state of robot {} is not the mission's start q ({})", robot_id, cfg.mission.string());
        process::writeResult(opt, name, {{"passed", false}, {"error", "world and mission disagree on the start state"}});
        return 2;
      }
      first = false;
      last_step = js->step;
      // Hub data (and peers): in lockstep exactly what this step depends on.
      takeHub();
      if (mode == dds::RunMode::Lockstep) {
        const auto wait_start = Clock::now();
        bool hub_ok = hubComplete(*js), peers_ok = peersComplete();
        if (!hub_ok) ++waits_for_hub;
        if (!peers_ok) ++waits_for_peers;
        while (!(hub_ok && peers_ok) && !process::stopRequested()) {
          if (Clock::now() - wait_start > std::chrono::duration<double>(cfg.peer_timeout_s)) {
            // Name what is missing: the pose, the obstacle set, or which mission frames.
            std::string what = "a peer's status of the previous step";
            if (!hub_ok) {
              what = "the hub's data for mocap frame " + std::to_string(js->mocap_frame) + ": ";
              if (!have_pose || pose.frame_number < js->mocap_frame) {
                what += "robot " + std::to_string(robot_id) + "'s pose; " + readerState(poses.status());
              } else if (!have_set || set.frame_number < js->mocap_frame) {
                what += "the obstacle set; " + readerState(obstacle_sets.status());
              } else {
                std::string names;
                bool never = false;
                for (std::size_t i = 0; i < frame_stamp.size(); ++i)
                  if (frame_stamp[i] < pose.stamp_ns) {
                    never = never || frame_stamp[i] < 0;
                    names += (names.empty() ? "\"" : ", \"") + mission->frames[i].name + "\"" +
                             (frame_stamp[i] < 0 ? " (never received)" : " (late)");
                  }
                what += "the mission's target frames " + names +
                        (never ? "; does the hub's config publish them?" : "; the hub is behind") + "; " +
                        readerState(target_frames.status());
              }
            }
            log->error("step {}: inputs missing after {:.0f} s ({})", js->step, cfg.peer_timeout_s, what);
            process::writeResult(opt, name, {{"passed", false}, {"error", "hub or peer missing"}});
            return 3;
          }
          if (!hub_ok && !hub_readers_renewed && Clock::now() - wait_start > kSilentReader) renewSilentHubReaders();
          // Wake on what is missing.
          if (!hub_ok) {
            if (!have_pose || pose.frame_number < js->mocap_frame) poses.waitForData(1ms);
            else if (!have_set || set.frame_number < js->mocap_frame) obstacle_sets.waitForData(1ms);
            else target_frames.waitForData(1ms);
          } else {
            peer_statuses.waitForData(1ms);
          }
          takeHub();
          hub_ok = hubComplete(*js);
          peers_ok = peersComplete();
          if (hub_ok && !peers_ok && Clock::now() - wait_start > 2s) {
            checkPeersAlive(js->step);
            peers_ok = peersComplete();
          }
          // A peer may be waiting for this agent's previous-step status, written before its
          // reader had matched (volatile): write it again, a repeat changes nothing.
          if (computed > 0 && Clock::now() - last_status_write > 20ms) {
            status_writer.write(status);
            last_status_write = Clock::now();
          }
        }
        input_wait_s += std::chrono::duration<double>(Clock::now() - wait_start).count();
      }
      if (fixed_mismatch >= 0) {
        const mission::FrameSpec& spec = mission->frames[fixed_mismatch];
        const auto where = [](const Pose& p) {
          // rpy as the files write it, R = Rz(yaw) Ry(pitch) Rx(roll), pitch in [-pi/2, pi/2];
          // + 0.0 prints -0 as 0.
          const Mat3& R = p.R;
          const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0)) + 0.0;
          const double roll = std::atan2(R(2, 1), R(2, 2)) + 0.0, yaw = std::atan2(R(1, 0), R(0, 0)) + 0.0;
          return fmt::format("xyz ({:.6g}, {:.6g}, {:.6g}) rpy ({:.6g}, {:.6g}, {:.6g})", p.p.x() + 0.0, p.p.y() + 0.0,
                             p.p.z() + 0.0, roll, pitch, yaw);
        };
        log->error("{}: /frames/{}/pose: the fixed frame \"{}\" is at {} in the mission, but the hub publishes it at {} "
                   "(more than {:g} m or rad apart): the mission was checked for a frame that is not where the run "
                   "puts it; make the hub config publish it as a fixed frame (\"pose\") at the mission's pose",
                   cfg.mission.string(), spec.name, spec.name, where(spec.pose), where(fixed_mismatch_pose),
                   kFixedFrameTolerance);
        process::writeResult(opt, name, {{"passed", false}, {"error", "mission and hub disagree on fixed frame " + spec.name}});
        return 2;
      }
      const auto c0 = Clock::now();
      const std::int64_t t_ns = js->stamp_ns;
      const double t = t_ns * 1e-9;
      if (computed == 0) controller->setPostureReference(q);  // hold the start posture until a goal comes
      const agent::GripperRequest g = task->before(t_ns, q);
      if (g.send) {
        msg::GripperCommand gc{};
        gc.robot_id = robot_id;
        gc.command_seq = ++gripper_seq;
        gc.stamp_ns = t_ns;
        gc.action = g.close ? msg::GripperAction::Close : msg::GripperAction::Open;
        gc.max_force = 0.0;  // not a setting: sim_world's fingers push with their URDF effort limit
        grippers.write(gc);
        gripper_closed = g.close;
        log->info("t {:.3f} s: gripper {}", t, g.close ? "close" : "open");
      }
      if (have_set) {
        const int n = toControllerObstacles(set, robot_id, obs);
        controller->setObstacles(obs.data(), n);
      }
      Pose measured;
      if (cfg.measure_mocap && have_pose && pose.end_effector_valid) {
        measured = fromMsg(pose.end_effector);
      } else {
        forwardKinematics(model, fk, q);
        measured = framePose(model, fk, ee);
      }
      const ControlOutput& out = controller->step(t, q, qd, &measured);
      observer_counts = out.observer_counts;
      task->after(t_ns, out, measured);
      prev_cmd = cmd;
      cmd.step = js->step;
      cmd.stamp_ns = js->stamp_ns;
      cmd.gripper_command_seq = gripper_seq;
      for (int i = 0; i < kNumActuators; ++i) cmd.tau[i] = out.tau_a[i];
      commands.write(cmd);
      const double compute_us = std::chrono::duration<double, std::micro>(Clock::now() - c0).count();
      worst_compute_us = std::max(worst_compute_us, compute_us);
      if (mode == dds::RunMode::RealTime && compute_us > 1000.0) ++deadline_misses;
      ++computed;
      last_stamp = js->stamp_ns;
      // Status (every step in lockstep: the other agents' guards wait for it) and telemetry.
      status.stamp_ns = js->stamp_ns;
      task->fillStatus(status);
      status.gripper_closed = gripper_closed;
      if (!out.ok) status.health = msg::Health::Degraded;
      status.deadline_misses = static_cast<std::uint32_t>(deadline_misses);
      // Every step in lockstep with peers (their guards and lockstep waits read it), else 10 Hz.
      if ((mode == dds::RunMode::Lockstep && has_peers) || js->step % 100 == 0) {
        status_writer.write(status);
        last_status_write = Clock::now();
      }
      if (js->step % static_cast<std::uint64_t>(cfg.telemetry_decimation) == 0) {
        msg::Telemetry tm{};
        tm.robot_id = robot_id;
        tm.step = js->step;
        tm.t_ns = js->stamp_ns;
        tm.state_index = status.state_index;
        for (int i = 0; i < 3; ++i) {
          tm.e_position[i] = out.e_p[i];
          tm.e_orientation[i] = out.e_o[i];
          tm.s_position[i] = out.s_p[i];
          tm.s_orientation[i] = out.s_o[i];
        }
        for (int j = 0; j < kNumArmDof; ++j) {
          tm.s_joint_limits[kNumBaseDof + j] = out.joint_limit_sliding[j];
          tm.activation_joint_limits[kNumBaseDof + j] = out.joint_limit_activation[j];
        }
        static_assert(msg::kMaxControlPoints == std::tuple_size_v<decltype(ControlOutput::obstacle_activation)>,
                      "Telemetry carries every control point of the controller");
        for (int j = 0; j < msg::kMaxControlPoints; ++j) {
          tm.s_obstacles[j] = out.obstacle_evasion[j];
          tm.activation_obstacles[j] = out.obstacle_activation[j];
        }
        for (int i = 0; i < kNumActuators; ++i) tm.tau[i] = out.tau_a[i];
        for (int i = 0; i < kNv; ++i) {
          tm.q[i] = q[i];
          tm.qd[i] = qd[i];
        }
        tm.min_obstacle_distance = out.min_obstacle_distance;
        tm.saturation_count = static_cast<std::uint32_t>(out.saturated);
        tm.compute_time_ns = static_cast<std::uint32_t>(compute_us * 1e3);
        telemetry_writer.write(tm);
        csv << js->step << "," << t << "," << status.state_index;
        for (double v : out.e_p) csv << "," << v;
        for (double v : out.e_o) csv << "," << v;
        for (double v : out.s_p) csv << "," << v;
        for (double v : out.s_o) csv << "," << v;
        for (double v : cmd.tau) csv << "," << v;
        for (int i = 0; i < kNv; ++i) csv << "," << q[i];
        for (double v : out.joint_limit_activation) csv << "," << v;
        csv << "," << out.min_obstacle_distance << "," << out.saturated;
        for (int j = 0; j < num_control_points; ++j) csv << "," << out.obstacle_activation[j];
        for (double v : js->tau_applied) csv << "," << v;
        for (int i = 0; i < kNv; ++i) csv << "," << out.disturbance[i];
        csv << "\n";
      }
    }
    loop_allocations.end(computed);
    csv.flush();
    // The last status reaches the hub and the peers; not when stopped by a signal (the others are
    // being stopped too, and a killed hub's reader would hold the wait for its whole second).
    if (!process::stopRequested()) status_writer.waitForAcknowledgments(1s);
    bool passed = task->passed();
    nlohmann::json result = task->result();
    result["robot"] = robot_id;
    result["controller"] = controller->name();
    result["clock"] = cfg.clock;
    result["steps_computed"] = computed;
    result["deadline_misses"] = deadline_misses;
    result["worst_compute_us"] = worst_compute_us;
    result["loop_heap_allocations"] = loop_allocations.json();
    const DisturbanceObserverConfig& observer =
        cfg.controller.type == "hqp" ? cfg.controller.hqp.disturbance_observer : cfg.controller.rhid.disturbance_observer;
    if (observer.gain > 0.0)
      result["disturbance_observer"] = {{"gain", observer.gain},
                                        {"periods_explained", observer_counts.updates},
                                        {"periods_from_reports", observer_counts.from_reports},
                                        {"periods_skipped", observer_counts.skipped}};
    if (mode == dds::RunMode::Lockstep) {
      result["lockstep_steps_waiting_for_hub"] = waits_for_hub;
      result["lockstep_steps_waiting_for_peers"] = waits_for_peers;
      result["lockstep_input_wait_s"] = input_wait_s;
    }
    if (process::stopRequested()) {
      passed = false;
      result["error"] = "stopped by a signal";
    }
    if (sim_gone) {
      passed = false;
      result["error"] = "sim_world is gone";
    }
    result["passed"] = passed;
    process::writeResult(opt, name, result);
    log->info("{}: {} steps, {} deadline misses, worst step {:.1f} us: {}", finished ? "run finished" : "stopped", computed,
              deadline_misses, worst_compute_us, passed ? "PASS" : "FAIL");
    return process::stopRequested() ? process::stopExitCode() : sim_gone ? 4 : (passed ? 0 : 1);
  } catch (const rhid::Error& e) {
    std::cerr << name << ": " << e.what() << "\n";
    return 2;
  } catch (const rhid::dds::Error& e) {
    std::cerr << name << ": DDS: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << name << ": internal error: " << e.what() << "\n";
    return 2;
  }
}
