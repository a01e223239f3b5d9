// hub: the central server of the paper's Fig. 2. It ingests the raw mocap stream and keeps the
// world model: per-robot base and end-effector poses, the obstacle set (shapes from the world
// file, poses from mocap, velocities by finite differences), the target frames missions refer
// to (tracked bodies, fixed frames, each robot's gripper), and the mission clock. It watches the
// agents (status and liveliness) and records their telemetry into the run folder.
//   hub --config HUB.json --domain N --dds cyclone|fast --out DIR [--ready-fd FD]

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <string_view>
#include <utility>
#include <vector>

#include "rhid/common/error.hpp"
#include "rhid/common/json_reader.hpp"
#include "rhid/common/process.hpp"
#include "rhid/dds/run_mode.hpp"
#include "rhid/model/pose_msg.hpp"
#include "rhid/sim/world_file.hpp"

using namespace rhid;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

struct FrameSpec {
  std::string name;
  int id = 0;
  std::string body;            // tracked: mocap body name
  std::optional<Pose> fixed;   // fixed: pose
};

struct HubConfig {
  std::string file, name;
  sim::WorldFile world;
  std::vector<FrameSpec> frames;
  double robot_base_radius = 0.35, robot_gripper_radius = 0.06;
  bool robots_as_obstacles = true;
  bool grippers_as_obstacles = true;
  std::set<std::string> excluded;   // world obstacles the controllers are not given (e.g. a table they work over)
  bool bins_as_obstacles = true;    // each bin as a solid box of its outer size
  double velocity_smoothing = 0.5;  // weight of the new finite difference
  int telemetry_decimation = 1;
  double peer_timeout_s = 30.0;
  std::string clock = "lockstep";
};

HubConfig loadHubConfig(const std::filesystem::path& file) {
  const nlohmann::json json = readJsonFile(file);
  JsonObject root(json, file.string(), "");
  HubConfig c;
  c.file = file.string();
  c.name = root.string("name");
  if (root.has("description")) root.string("description");
  const std::filesystem::path world = root.existingFile("world", file.parent_path(), "an existing world file");
  c.world = sim::loadWorldFile(world);
  c.clock = root.choice("clock", {"lockstep", "real_time"});
  std::set<std::string> bodies;
  for (const auto& r : c.world.robots) {
    bodies.insert(sim::robotBaseBody(r));
    bodies.insert(sim::robotEndEffectorBody(r));
  }
  for (const auto& o : c.world.objects) bodies.insert(o.name);
  for (const auto& o : c.world.obstacles) bodies.insert(o.name);
  for (const auto& b : c.world.bins) bodies.insert(b.name);
  int next_id = 1;
  std::set<std::string> names;
  for (JsonObject& f : root.objects("frames")) {
    FrameSpec s;
    s.name = f.string("name");
    if (!names.insert(s.name).second) f.fail("name", "a frame name used once");
    for (const auto& r : c.world.robots)
      if (s.name == r.name + "/gripper")
        f.fail("name", "a name other than \"" + s.name + "\", the frame the hub adds for robot " + r.name + "'s gripper",
               &f.raw("name"));
    if (s.name.empty() || s.name.size() > sim::kWireNameLength)
      f.fail("name", "a non-empty frame name of at most " + std::to_string(sim::kWireNameLength) + " characters", &f.raw("name"));
    s.id = next_id++;
    if (f.has("body") == f.has("pose")) f.fail("body", "exactly one of \"body\" (a tracked mocap body) and \"pose\" (a fixed frame)");
    if (f.has("body")) {
      s.body = f.string("body");
      if (!bodies.count(s.body)) {
        std::string known;
        for (const auto& b : bodies) known += (known.empty() ? "" : ", ") + b;
        f.fail("body", "a body the world's mocap tracks (" + known + ")", &f.raw("body"));
      }
    } else {
      JsonObject p = f.object("pose");
      s.fixed = sim::readPose(p);
    }
    f.finish();
    c.frames.push_back(s);
  }
  // Each robot's gripper is a frame too.
  for (const auto& r : c.world.robots) c.frames.push_back({r.name + "/gripper", next_id++, sim::robotEndEffectorBody(r), {}});
  JsonObject ro = root.object("robots_as_obstacles");
  c.robots_as_obstacles = ro.boolean("enabled");
  c.robot_base_radius = ro.positiveLength("base_radius");
  c.robot_gripper_radius = ro.positiveLength("gripper_radius");
  c.grippers_as_obstacles = ro.boolean("grippers");
  ro.finish();
  if (root.has("exclude_obstacles")) {
    const auto& ex = root.raw("exclude_obstacles");
    if (!ex.is_array()) root.fail("exclude_obstacles", "an array of obstacle names", &ex);
    for (std::size_t i = 0; i < ex.size(); ++i) {
      if (!ex[i].is_string()) root.fail("exclude_obstacles/" + std::to_string(i), "an obstacle name", &ex[i]);
      const std::string n = ex[i].get<std::string>();
      bool known = false;
      for (const auto& o : c.world.obstacles) known = known || o.name == n;
      if (!known) root.fail("exclude_obstacles/" + std::to_string(i), "an obstacle of the world", &ex[i]);
      c.excluded.insert(n);
    }
  }
  c.bins_as_obstacles = root.boolean("bins_as_obstacles");
  c.velocity_smoothing = root.positive("velocity_smoothing");
  if (c.velocity_smoothing > 1.0) root.fail("velocity_smoothing", "a weight in (0, 1]");
  c.telemetry_decimation = root.integer("telemetry_decimation");
  if (c.telemetry_decimation < 1) root.fail("telemetry_decimation", "an integer >= 1");
  if (root.has("peer_timeout_s")) c.peer_timeout_s = root.seconds("peer_timeout_s");
  root.finish();
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hub: mocap in; per-robot poses, obstacle set, target frames and mission clock out; agents\n"
               "watched; telemetry recorded into the run folder."};
  process::CommonOptions opt;
  process::addCommonOptions(app, opt);
  if (const int rc = process::parse(app, argc, argv, "hub"); rc >= 0) return rc;
  try {
    auto log = process::setupLogging("hub", opt);
    process::installStopHandlers();
    const HubConfig cfg = loadHubConfig(opt.config);
    const dds::RunMode mode = cfg.clock == "lockstep" ? dds::RunMode::Lockstep : dds::RunMode::RealTime;
    auto p = dds::makeParticipant(opt.dds, opt.domain, {opt.dds_config, "hub"});
    auto mocap = p->createReader<msg::MocapFrame>(dds::runTopic<msg::MocapFrame>(mode));
    auto sim_clock = p->createReader<msg::SimClock>(dds::runTopic<msg::SimClock>(mode));
    auto statuses = p->createReader<msg::AgentStatus>(dds::runTopic<msg::AgentStatus>(mode));
    auto telemetry = p->createReader<msg::Telemetry>(dds::runTopic<msg::Telemetry>(mode));
    auto poses = p->createWriter<msg::RobotPose>(dds::runTopic<msg::RobotPose>(mode));
    auto obstacles = p->createWriter<msg::ObstacleSet>(dds::runTopic<msg::ObstacleSet>(mode));
    auto frames = p->createWriter<msg::TargetFrame>(dds::runTopic<msg::TargetFrame>(mode));
    auto mission = p->createWriter<msg::MissionClock>(dds::runTopic<msg::MissionClock>(mode));
    log->info("hub {} for world {}: {} robots, {} obstacles, {} frames, DDS {} domain {}", cfg.name, cfg.world.name,
              cfg.world.robots.size(), cfg.world.obstacles.size(), cfg.frames.size(), opt.dds, opt.domain);
    process::signalReady(opt);

    // Wait for sim_world (the source of everything).
    {
      const auto deadline = Clock::now() + std::chrono::duration<double>(cfg.peer_timeout_s);
      while (mocap.status().matched < 1) {
        if (process::stopRequested()) return process::stopExitCode();
        if (Clock::now() > deadline) {
          log->error("sim_world missing: no writer of rhid/mocap_frame after {:.0f} s", cfg.peer_timeout_s);
          process::writeResult(opt, "hub", {{"passed", false}, {"error", "sim_world missing"}});
          return 3;
        }
        mocap.waitForMatched(1, 200ms);
      }
    }
    // The mission clock is the simulation time from 0: mission files give every state's start on
    // it (a first state may start later by an absolute time).
    constexpr std::int64_t t0_ns = 0;
    std::map<std::string, int> obstacle_index;
    for (std::size_t i = 0; i < cfg.world.obstacles.size(); ++i) obstacle_index[cfg.world.obstacles[i].name] = int(i);
    std::vector<Vec3> last_pos(cfg.world.obstacles.size(), Vec3::Zero()), velocity(cfg.world.obstacles.size(), Vec3::Zero());
    std::int64_t last_stamp = -1;
    std::uint64_t last_frame_number = 0;
    std::map<int, std::ofstream> telemetry_files;
    std::map<int, long> telemetry_counts;
    std::map<int, msg::AgentStatus> last_status;
    std::vector<int> gone;  // agents whose status lost liveliness, in that order (reserved: an
    gone.reserve(64);       // agent leaving at the run's end must not allocate in the loop)
    std::uint64_t frames_done = 0, rewrites = 0;
    bool finished = false, sim_seen = false, sim_gone = false;
    bool sim_lapsing = false;           // sim_world's clock has no live writer ...
    Clock::time_point sim_lapse_start;  // ... since then
    msg::ObstacleSet set{};
    std::vector<msg::RobotPose> last_poses, frame_poses;
    last_poses.reserve(cfg.world.robots.size());
    frame_poses.reserve(cfg.world.robots.size());
    // Frames taken at once: reserved, and a take never asks for more than fits, so a burst (the
    // hub behind sim_world on a loaded machine: two frames in one take) does not grow it in the
    // loop. The reader keeps at most 4 (lockstep) or 1 (real time); the rest waits for the next take.
    std::vector<msg::MocapFrame> batch;
    batch.reserve(16);
    // What every frame looks up, formed once, so that the loop does not allocate: the robots'
    // body names, and the frame's bodies sorted by name (then by position in the frame, the last
    // of equal names winning).
    std::vector<std::pair<std::string, std::string>> robot_bodies;  // base, end effector
    for (const auto& r : cfg.world.robots) robot_bodies.emplace_back(sim::robotBaseBody(r), sim::robotEndEffectorBody(r));
    struct NamedBody {
      std::string_view name;
      std::size_t index;
      const msg::RigidBody* body;
    };
    std::vector<NamedBody> by_name;
    by_name.reserve(static_cast<std::size_t>(msg::kMaxBodies));
    const auto body = [&](std::string_view name) -> const msg::RigidBody* {
      const auto it = std::upper_bound(by_name.begin(), by_name.end(), name,
                                       [](std::string_view n, const NamedBody& b) { return n < b.name; });
      return it != by_name.begin() && std::prev(it)->name == name ? std::prev(it)->body : nullptr;
    };
    std::vector<msg::AgentStatus> alive;
    std::vector<int> alive_ids;
    alive.reserve(64);
    alive_ids.reserve(64);
    auto last_monitor = Clock::now();
    auto last_write = Clock::now();
    // Heap allocations of the loop once warm (counted when the tests preload the probe): after
    // 24 frames and once every robot's first status and first telemetry sample have been met
    // (each adds an entry to the maps above, and the telemetry opens its file). A robot that
    // never reports leaves the loop uncounted, which the result says.
    constexpr std::uint64_t kAllocationWarmupFrames = 24;
    process::LoopAllocations loop_allocations;
    const auto everyRobotMet = [&] {
      for (const auto& r : cfg.world.robots)
        if (!last_status.count(r.id) || !telemetry_files.count(r.id)) return false;
      return true;
    };
    while (!finished && !process::stopRequested()) {
      if (!loop_allocations.begun() && frames_done >= kAllocationWarmupFrames && everyRobotMet())
        loop_allocations.begin(static_cast<long>(frames_done));
      mocap.waitForData(20ms);
      batch.clear();
      mocap.take(batch, batch.capacity());
      // Lockstep: an agent waits for this frame's poses and obstacle set before it answers the
      // step, and the run waits for the agent. Writes are reliable but volatile, so a sample
      // written before the writer had matched an agent's reader (discovery across vendors can
      // take a second, dds-notes) is never delivered to it: with no new frame for 20 ms, write
      // the last ones again (agents keep the newest frame number, a repeat changes nothing).
      if (batch.empty() && mode == dds::RunMode::Lockstep && frames_done > 0 && Clock::now() - last_write > 20ms) {
        for (const msg::RobotPose& rp : last_poses) poses.write(rp);
        obstacles.write(set);
        last_write = Clock::now();
        ++rewrites;
      }
      if (!batch.empty()) last_write = Clock::now();
      for (const msg::MocapFrame& f : batch) {
        // A frame sim_world sent again (lockstep: its first write may have been lost to
        // discovery, see sim_world) or an old one: write this frame's data again, do not
        // process it twice (the velocity estimate would see dt = 0).
        if (frames_done > 0 && f.frame_number <= last_frame_number) {
          if (mode == dds::RunMode::Lockstep) {
            for (const msg::RobotPose& rp : last_poses) poses.write(rp);
            obstacles.write(set);
            ++rewrites;
          }
          continue;
        }
        last_frame_number = f.frame_number;
        by_name.clear();
        for (std::size_t i = 0; i < f.bodies.size(); ++i) by_name.push_back({f.bodies[i].name.view(), i, &f.bodies[i]});
        std::sort(by_name.begin(), by_name.end(), [](const NamedBody& a, const NamedBody& b) {
          return a.name != b.name ? a.name < b.name : a.index < b.index;
        });
        const double dt = last_stamp >= 0 ? (f.stamp_ns - last_stamp) * 1e-9 : 0.0;
        // Robots.
        frame_poses.clear();
        for (std::size_t k = 0; k < cfg.world.robots.size(); ++k) {
          msg::RobotPose rp{};
          rp.robot_id = cfg.world.robots[k].id;
          rp.frame_number = f.frame_number;
          rp.stamp_ns = f.stamp_ns;
          if (const msg::RigidBody* b = body(robot_bodies[k].first); b && b->tracking_valid) {
            rp.base = b->pose;
            rp.base_valid = true;
          }
          if (const msg::RigidBody* b = body(robot_bodies[k].second); b && b->tracking_valid) {
            rp.end_effector = b->pose;
            rp.end_effector_valid = true;
          }
          frame_poses.push_back(rp);
        }
        // Obstacles: world geometry, mocap pose, finite-difference velocity.
        set.source_id = 0;
        set.frame_number = f.frame_number;
        set.stamp_ns = f.stamp_ns;
        set.obstacles.clear();
        for (const auto& [name, i] : obstacle_index) {
          if (cfg.excluded.count(name)) continue;
          const msg::RigidBody* tracked = body(name);
          if (!tracked || !tracked->tracking_valid) continue;
          const sim::ScenarioObstacle& ob = cfg.world.obstacles[i];
          const Pose pose = fromMsg(tracked->pose);
          if (dt > 0) {
            const Vec3 v = (pose.p - last_pos[i]) / dt;
            velocity[i] = cfg.velocity_smoothing * v + (1 - cfg.velocity_smoothing) * velocity[i];
          }
          last_pos[i] = pose.p;
          msg::Obstacle o{};
          o.id = 1 + i;
          o.pose = toMsg(pose);
          if (ob.shape == ObstacleShape::kBox) {
            o.shape = msg::ObstacleShape::Box;
            o.size = {2 * ob.size[0], 2 * ob.size[1], 2 * ob.size[2]};
          } else {
            o.shape = msg::ObstacleShape::Cylinder;
            o.size = {ob.size[0], 2 * ob.size[1], 0.0};
          }
          o.velocity = {velocity[i][0], velocity[i][1], velocity[i][2]};
          set.obstacles.push_back(o);
        }
        // Bins: ids after the world obstacles'; a solid box of the outer size from the floor up.
        for (std::size_t i = 0; cfg.bins_as_obstacles && i < cfg.world.bins.size(); ++i) {
          const sim::WorldBin& b = cfg.world.bins[i];
          const msg::RigidBody* tracked = body(b.name);
          if (!tracked || !tracked->tracking_valid) continue;
          Pose pose = fromMsg(tracked->pose);
          pose.p += pose.R * Vec3(0.0, 0.0, 0.5 * b.height);
          msg::Obstacle o{};
          o.id = static_cast<int>(1 + cfg.world.obstacles.size() + i);
          o.shape = msg::ObstacleShape::Box;
          o.pose = toMsg(pose);
          o.size = {2 * b.outer_half_xy[0], 2 * b.outer_half_xy[1], b.height};
          set.obstacles.push_back(o);
        }
        if (cfg.robots_as_obstacles) {
          for (std::size_t k = 0; k < cfg.world.robots.size(); ++k) {
            const auto& r = cfg.world.robots[k];
            // Ids 1000 * robot id + 1 (base), + 2 (gripper): an agent skips its own robot's.
            if (const msg::RigidBody* base = body(robot_bodies[k].first)) {
              msg::Obstacle o{};
              o.id = 1000 * r.id + 1;
              o.shape = msg::ObstacleShape::Cylinder;
              Pose pose = fromMsg(base->pose);
              pose.p.z() += 0.1;
              o.pose = toMsg(pose);
              o.size = {cfg.robot_base_radius, 0.2, 0.0};
              set.obstacles.push_back(o);
            }
            if (const msg::RigidBody* gripper = body(robot_bodies[k].second); cfg.grippers_as_obstacles && gripper) {
              msg::Obstacle o{};
              o.id = 1000 * r.id + 2;
              o.shape = msg::ObstacleShape::Sphere;
              o.pose = gripper->pose;
              o.size = {cfg.robot_gripper_radius, 0.0, 0.0};
              set.obstacles.push_back(o);
            }
          }
        }
        obstacles.write(set);
        // Target frames.
        for (const FrameSpec& fs : cfg.frames) {
          msg::TargetFrame tf{};
          tf.frame_id = fs.id;
          tf.name = std::string_view(fs.name);
          tf.stamp_ns = f.stamp_ns;
          if (fs.fixed) {
            tf.pose = toMsg(*fs.fixed);
            tf.valid = true;
          } else if (const msg::RigidBody* b = body(fs.body)) {
            tf.pose = b->pose;
            tf.valid = b->tracking_valid;
          }
          frames.write(tf);
        }
        msg::MissionClock mc{};
        mc.t0_ns = t0_ns;
        mc.stamp_ns = f.stamp_ns;
        mc.mission_time_ns = f.stamp_ns >= t0_ns ? f.stamp_ns - t0_ns : 0;
        mc.state = f.stamp_ns >= t0_ns ? msg::MissionState::Running : msg::MissionState::Waiting;
        mc.epoch = 1;
        mc.mode = mode == dds::RunMode::Lockstep ? msg::ClockMode::Lockstep : msg::ClockMode::RealTime;
        mission.write(mc);
        // Poses last: an agent waiting for this frame wakes on them and then finds the
        // obstacle set and the target frames already there.
        for (const msg::RobotPose& rp : frame_poses) poses.write(rp);
        if (&f == &batch.back()) last_poses = frame_poses;
        last_stamp = f.stamp_ns;
        ++frames_done;
      }
      // Telemetry recording.
      telemetry.takeEach([&](const msg::Telemetry& t) {
        long& n = telemetry_counts[t.robot_id];
        if (n++ % cfg.telemetry_decimation != 0) return;
        auto& out = telemetry_files[t.robot_id];
        if (!out.is_open()) {
          out.open(std::filesystem::path(opt.out) / ("telemetry_robot" + std::to_string(t.robot_id) + ".csv"));
          out << "t,state,ep_x,ep_y,ep_z,eo_x,eo_y,eo_z,sp_x,sp_y,sp_z,so_x,so_y,so_z,min_obstacle_distance,saturated\n";
        }
        out << t.t_ns * 1e-9 << "," << t.state_index;
        for (double v : t.e_position) out << "," << v;
        for (double v : t.e_orientation) out << "," << v;
        for (double v : t.s_position) out << "," << v;
        for (double v : t.s_orientation) out << "," << v;
        out << "," << t.min_obstacle_distance << "," << t.saturation_count << "\n";
      });
      // Monitor the agents and watch for the end of the run.
      if (Clock::now() - last_monitor > 200ms) {
        last_monitor = Clock::now();
        alive.clear();
        statuses.readAlive(alive);
        alive_ids.clear();
        for (const auto& s : alive) {
          alive_ids.push_back(s.robot_id);
          auto it = last_status.find(s.robot_id);
          if (it == last_status.end() || it->second.state_index != s.state_index)
            log->info("robot {}: state {} ({}), |e_p| {:.4f} m, |e_o| {:.4f}", s.robot_id, s.state_index,
                      s.state_name.view(), s.position_error, s.orientation_error);
          last_status[s.robot_id] = s;
        }
        for (const auto& [id, s] : last_status)
          if (std::find(alive_ids.begin(), alive_ids.end(), id) == alive_ids.end() &&
              std::find(gone.begin(), gone.end(), id) == gone.end()) {
            gone.push_back(id);
            log->error("robot_agent of robot {} is gone (its status lost liveliness)", id);
          }
      }
      sim_clock.takeEach([&](const msg::SimClock& c) { finished = finished || c.finished; });
      const dds::ReaderStatus cs = sim_clock.status();
      if (cs.alive_writers > 0) sim_seen = true;
      // The final clock may arrive, and sim_world exit, between the take and the status: read
      // once more before calling it gone. And a lapse shorter than kGoneAfterLapse is a stalled
      // process on a loaded machine, not a dead one.
      if (sim_seen && cs.alive_writers == 0 && !finished)
        sim_clock.takeEach([&](const msg::SimClock& c) { finished = finished || c.finished; });
      if (cs.alive_writers > 0 || finished || !sim_seen) {
        sim_lapsing = false;
      } else if (!sim_lapsing) {
        sim_lapsing = true;
        sim_lapse_start = Clock::now();
      }
      if (sim_lapsing && Clock::now() - sim_lapse_start >= dds::kGoneAfterLapse) {
        log->error("sim_world is gone (its clock lost liveliness) before the run ended");
        sim_gone = true;
        break;
      }
    }
    loop_allocations.end(static_cast<long>(frames_done));
    nlohmann::json result{{"passed", !process::stopRequested() && !sim_gone},
                          {"mocap_frames", frames_done},
                          {"lockstep_rewrites", rewrites},
                          {"loop_heap_allocations", loop_allocations.json()},
                          {"agents_gone", gone}};
    for (auto& [id, f] : telemetry_files) f.flush();
    process::writeResult(opt, "hub", result);
    log->info("{}: {} mocap frames processed, {} lockstep re-writes", finished ? "run finished" : "stopped", frames_done, rewrites);
    return process::stopRequested() ? process::stopExitCode() : sim_gone ? 4 : 0;
  } catch (const rhid::Error& e) {
    std::cerr << "hub: " << e.what() << "\n";
    return 2;
  } catch (const rhid::dds::Error& e) {
    std::cerr << "hub: DDS: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "hub: internal error: " << e.what() << "\n";
    return 2;
  }
}
