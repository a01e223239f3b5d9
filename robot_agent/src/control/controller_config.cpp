#include "rhid/control/controller_config.hpp"

#include <cstdio>
#include <set>

#include "rhid/common/error.hpp"
#include "rhid/common/limits.hpp"
#include "rhid/control/tasks/obstacle_avoidance_task.hpp"
#include "rhid/control/time_base_generator.hpp"

namespace rhid {

namespace {

// Gains of one task: k1, k2, k3 for the super-twisting law, kp, kd for PD / HQP. Fields the
// chosen law does not use are rejected rather than ignored.
TaskGains readGains(JsonObject& o, const std::string& type) {
  TaskGains g;
  if (type == "rhid") {
    g.stc.k1 = o.gain("k1");
    g.stc.k2 = o.gain("k2");
    g.stc.k3 = o.gain("k3");
    for (const char* k : {"kp", "kd"})
      if (o.has(k)) o.fail(k, "no PD gain here: \"" + std::string(k) + "\" is used by the pd and hqp controllers only");
  } else {
    g.kp = o.gainOrZero("kp");
    g.kd = o.gainOrZero("kd");
    for (const char* k : {"k1", "k2", "k3"})
      if (o.has(k)) o.fail(k, "no super-twisting gain here: \"" + std::string(k) + "\" is used by the rhid controller only");
  }
  return g;
}

// "disturbance_observer": {"gain": K} (1/s), any controller type; absent: off.
DisturbanceObserverConfig readObserver(JsonObject& json, double dt) {
  DisturbanceObserverConfig c;
  if (!json.has("disturbance_observer")) return c;
  JsonObject o = json.object("disturbance_observer");
  const double max_gain = DisturbanceObserver::kMaxGainTimesDt / dt;
  char expected[160];
  std::snprintf(expected, sizeof expected,
                "a bandwidth in 1/s from %g to %g (a time constant of at most 10 s and at least 5 control periods)",
                DisturbanceObserver::kMinGain, max_gain);
  c.gain = o.within("gain", DisturbanceObserver::kMinGain, max_gain, expected);
  o.finish();
  return c;
}

}  // namespace

void requireEndEffectorFrames(const ControllerConfig& config, const JsonObject& json, const std::string& why) {
  const bool hqp = config.type == "hqp";
  const std::pair<const char*, const std::string*> frames[] = {
      {"position", hqp ? &config.hqp.frame : &config.rhid.position.frame},
      {"orientation", hqp ? &config.hqp.frame : &config.rhid.orientation.frame}};
  for (const auto& [key, frame] : frames)
    if (*frame != "end_effector")
      throw Error(json.file() + ": " + json.pointer(key) + "/frame: expected \"end_effector\" (" + why + "), got \"" +
                  *frame + "\"");
}

void requireKnownFrames(const ControllerConfig& config, const Model& model, const JsonObject& json) {
  auto require = [&](const std::string& pointer, const std::string& frame) {
    if (model.hasFrame(frame)) return;
    std::string links;
    for (const auto& f : model.frames) links += (links.empty() ? "" : ", ") + f.name;
    throw Error(json.file() + ": " + pointer + ": expected a link of " + model.urdf_file.string() + " (" + links +
                "), got \"" + shortened(frame) + "\"");
  };
  if (config.type == "hqp") {
    require(json.pointer("position") + "/frame", config.hqp.frame);
    return;
  }
  require(json.pointer("position") + "/frame", config.rhid.position.frame);
  require(json.pointer("orientation") + "/frame", config.rhid.orientation.frame);
  const auto& points = config.rhid.obstacles.points;
  for (std::size_t i = 0; i < points.size(); ++i)
    require(json.pointer("obstacles") + "/control_points/" + std::to_string(i) + "/frame", points[i].frame);
}

void requireBufferFitsTheJoints(const ControllerConfig& config, const Model& model, const JsonObject& json) {
  const double buffer = config.type == "hqp" ? config.hqp.joint_limit_buffer : config.rhid.joint_limits.buffer;
  for (int j = kNumBaseDof; j < kNv; ++j) {
    const JointLimits& l = model.limits[j];
    if (2.0 * buffer < l.upper - l.lower) continue;
    char range[64];
    std::snprintf(range, sizeof range, "%.6g", 0.5 * (l.upper - l.lower));
    json.fail("joint_limits/buffer", "a joint-limit buffer below half of every arm joint's range (" +
                                  model.bodies[j].joint_name + ": " + range + " rad), got " +
                                  std::to_string(buffer) + " rad");
  }
}

ControllerConfig readControllerConfig(JsonObject& json) {
  ControllerConfig cfg;
  cfg.type = json.choice("type", {"rhid", "pd", "hqp"});
  if (cfg.type == "hqp") {
    HqpControllerConfig& h = cfg.hqp;
    JsonObject pos = json.object("position");
    if (pos.has("frame")) h.frame = pos.string("frame");
    h.kp_position = pos.gain("kp");
    h.kd_position = pos.gainOrZero("kd");
    pos.finish();
    if (json.has("orientation")) {
      JsonObject ori = json.object("orientation");
      if (ori.has("frame") && ori.string("frame") != h.frame)
        ori.fail("frame", "the position task's frame (the hqp controller has one end-effector frame)");
      h.kp_orientation = ori.gain("kp");
      h.kd_orientation = ori.gainOrZero("kd");
      ori.finish();
    }
    JsonObject jl = json.object("joint_limits");
    h.joint_limit_buffer = jl.positiveAtMost("buffer", kMaxAngle, "a buffer in rad, > 0 and at most 2 pi");
    jl.finish();
    JsonObject opt = json.object("hqp");
    h.joint_limit_horizon = opt.positiveAtMost("joint_limit_horizon", kMaxSeconds, "a horizon in s, > 0 and at most 1e6");
    h.regularization = opt.positiveAtMost("regularization", 1.0, "a regularization weight > 0 and at most 1");
    opt.finish();
    if (json.has("posture")) {
      JsonObject p = json.object("posture");
      h.posture_kd = p.gainOrZero("kd");
      p.finish();
    }
    h.disturbance_observer = readObserver(json, h.dt);
    json.finish();
    return cfg;
  }

  RhidControllerConfig& r = cfg.rhid;
  r.law = cfg.type == "rhid" ? ControlLaw::kSuperTwisting : ControlLaw::kPd;
  if (json.has("hierarchy")) {
    const auto& h = json.raw("hierarchy");
    if (!h.is_array() || h.empty()) json.fail("hierarchy", "a non-empty array of task names", &h);
    r.hierarchy.clear();
    for (std::size_t i = 0; i < h.size(); ++i) {
      if (!h[i].is_string()) json.fail("hierarchy/" + std::to_string(i), "a task name", &h[i]);
      try {
        r.hierarchy.push_back(taskKindFromName(h[i].get<std::string>()));
      } catch (const Error& e) {
        json.fail("hierarchy/" + std::to_string(i), "joint_limits, obstacles, orientation or position", &h[i]);
      }
      for (std::size_t j = 0; j < i; ++j)
        if (r.hierarchy[j] == r.hierarchy[i]) json.fail("hierarchy/" + std::to_string(i), "each task once", &h[i]);
    }
  }
  if (json.has("tbg_order")) r.tbg_order = json.integer("tbg_order", 5, TimeBaseGenerator::kMaxOrder);
  if (json.has("rank_threshold")) r.rank_threshold = json.positiveAtMost("rank_threshold", 1.0, "a relative threshold > 0 and at most 1");
  if (json.has("conflict_threshold")) {
    r.conflict_threshold = json.number("conflict_threshold");
    if (!(r.conflict_threshold >= 0.0 && r.conflict_threshold < 1.0)) json.fail("conflict_threshold", "a number in [0, 1)", json.peek("conflict_threshold"));
  }
  if (json.has("new_goal_integrals"))
    r.keep_integrals_on_new_goal = json.choice("new_goal_integrals", {"keep", "reset"}) == "keep";
  if (json.has("intermediate_value"))
    r.intermediate_value =
        json.choice("intermediate_value", {"paper", "full"}) == "paper" ? IntermediateValue::kPaper : IntermediateValue::kFull;

  JsonObject pos = json.object("position");
  if (pos.has("frame")) r.position.frame = pos.string("frame");
  r.position.gains = readGains(pos, cfg.type);
  pos.finish();
  JsonObject ori = json.object("orientation");
  if (ori.has("frame")) r.orientation.frame = ori.string("frame");
  r.orientation.gains = readGains(ori, cfg.type);
  ori.finish();
  JsonObject jl = json.object("joint_limits");
  r.joint_limits.buffer = jl.positiveAtMost("buffer", kMaxAngle, "a buffer in rad, > 0 and at most 2 pi");
  r.joint_limits.ramp = jl.positiveAtMost("ramp", kMaxAngle, "a ramp in rad, > 0 and at most 2 pi");
  if (r.joint_limits.ramp > r.joint_limits.buffer) jl.fail("ramp", "a ramp no longer than the buffer (" + std::to_string(r.joint_limits.buffer) + " rad)");
  r.joint_limits.gains = readGains(jl, cfg.type);
  jl.finish();
  if (json.has("obstacles")) {
    JsonObject ob = json.object("obstacles");
    r.obstacles.d_m = ob.length("d_m");
    r.obstacles.d_M = ob.positiveLength("d_M");
    if (!(r.obstacles.d_M > r.obstacles.d_m)) ob.fail("d_M", "a number > d_m");
    std::set<std::string> names;
    for (JsonObject& p : ob.objects("control_points")) {
      ControlPointConfig cp;
      cp.name = p.string("name");
      p.requireUniqueName("name", cp.name, names, "the control points");
      cp.frame = p.string("frame");
      cp.offset = p.has("offset") ? p.offset("offset") : Vec3::Zero();
      cp.radius = p.length("radius");
      cp.gains = readGains(p, cfg.type);
      p.finish();
      if (r.obstacles.points.size() == static_cast<std::size_t>(ObstacleAvoidanceTask::kMaxPoints))
        p.fail("name", "at most " + std::to_string(ObstacleAvoidanceTask::kMaxPoints) + " control points (this is one more)");
      r.obstacles.points.push_back(cp);
    }
    ob.finish();
  }
  if (json.has("posture")) {
    JsonObject p = json.object("posture");
    r.posture.kp = p.gainOrZero("kp");
    r.posture.kd = p.gainOrZero("kd");
    p.finish();
  }
  if (json.has("hqp")) json.fail("hqp", "no \"hqp\" block unless \"type\" is \"hqp\"");
  r.disturbance_observer = readObserver(json, r.dt);
  json.finish();
  return cfg;
}

std::unique_ptr<Controller> makeController(const Model& model, const ControllerConfig& config) {
  if (config.type == "hqp") return std::make_unique<HqpController>(model, config.hqp);
  return std::make_unique<RhidController>(model, config.rhid);
}

}  // namespace rhid
