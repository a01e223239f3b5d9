#include "rhid/mission/runner.hpp"

#include <algorithm>
#include <cmath>

#include "rhid/common/error.hpp"
#include "rhid/control/rhid_controller.hpp"
#include "rhid/mission/feasibility.hpp"

namespace rhid::mission {

void RhidControllerPort::setTaskStack(const TaskKind* stack, int count) { controller_.setTaskStack(stack, count); }
void RhidControllerPort::setGoal(const EndEffectorGoal& goal) { controller_.setGoal(goal); }
void RhidControllerPort::clearGoal() { controller_.clearGoal(); }

FrameInputs::FrameInputs(const Mission& mission)
    : mission_(mission), poses_(mission.frames.size()), valid_(mission.frames.size(), 0) {}

int FrameInputs::index(std::string_view name) const { return mission_.frameIndex(name); }

void FrameInputs::set(int frame, const Pose& pose) {
  poses_[frame] = pose;
  valid_[frame] = pose.p.allFinite() && pose.R.allFinite() ? 1 : 0;
}

void FrameInputs::invalidate(int frame) { valid_[frame] = 0; }

const char* phaseName(Phase p) {
  switch (p) {
    case Phase::kPending: return "pending";
    case Phase::kGuardWait: return "guard_wait";
    case Phase::kMoving: return "moving";
    case Phase::kGripping: return "gripping";
    case Phase::kIdle: return "idle";
    case Phase::kHolding: return "holding";
    case Phase::kAborted: return "aborted";
    case Phase::kDone: return "done";
  }
  return "?";
}

const char* healthName(Health h) {
  switch (h) {
    case Health::kOk: return "ok";
    case Health::kDegraded: return "degraded";
    case Health::kHold: return "hold";
    case Health::kAbort: return "abort";
  }
  return "?";
}

ControllerFeedback feedbackFrom(const ControlOutput& out) {
  ControllerFeedback f;
  f.valid = true;
  f.ok = out.ok;
  f.goal_active = out.goal_active;
  f.position_error = out.e_p.norm();
  f.orientation_error = out.e_o.norm();
  f.num_levels = std::min<int>(out.num_levels, static_cast<int>(f.lost_rank.size()));
  for (int i = 0; i < f.num_levels; ++i) f.lost_rank[i] = out.levels[i].lost_rank;
  return f;
}

PeerStatus peerStatus(const RobotStatus& s) {
  PeerStatus p;
  p.valid = true;
  p.state_index = s.state_index;
  p.started = s.started;
  p.reached = s.reached;
  p.settled = s.settled;
  p.gripper_closed = s.gripper_closed;
  return p;
}

nlohmann::json summaryJson(const std::vector<StateSummary>& summary) {
  const auto number = [](double v) { return std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v); };
  nlohmann::json out = nlohmann::json::array();
  for (const StateSummary& s : summary) {
    out.push_back({{"name", std::string(s.id)},
                   {"t_0", s.t0},
                   {"t_d", s.t_d},
                   {"start", s.started ? nlohmann::json(s.start) : nlohmann::json(nullptr)},
                   {"guard_delay", s.guard_delay},
                   {"motion", s.motion},
                   {"settle_time", number(s.settle_time)},
                   {"position_error", number(s.final_position_error)},
                   {"orientation_error", number(s.final_orientation_error)},
                   {"conflict", s.conflict},
                   {"passed", s.pass},
                   {"note", std::string(s.note)}});
  }
  return out;
}

bool missionPassed(const std::vector<StateSummary>& summary) {
  return std::all_of(summary.begin(), summary.end(), [](const StateSummary& s) { return s.pass; });
}

namespace {
constexpr std::string_view kNoteGuardHold = "guard timeout: holding";
constexpr std::string_view kNoteGuardAbort = "guard timeout: aborted";
constexpr std::string_view kNoteTargetMissing = "target frame not received within t_w of the state's t_0: holding";
constexpr std::string_view kNoteOutOfReach =
    "target under the floor or outside the heights the end effector reaches: holding";
constexpr std::string_view kNoteSkipped = "skipped: the clock passed its window before it could run";
constexpr std::string_view kNoteNotRun = "not run: the mission stopped in an earlier state";
constexpr std::string_view kNoteNotSettled = "errors did not settle under the tolerances";
constexpr std::string_view kNoteLate = "settled later than t_d";
constexpr std::string_view kNoteController = "the controller reported a fault";
constexpr std::string_view kNoteStopped = "the mission stopped in this state";
}  // namespace

MissionRunner::MissionRunner(const Mission& mission, std::string_view robot_id, const Model& model,
                             ControllerPort& controller, const RunnerOptions& options)
    : mission_(mission),
      robot_(mission.robots.at([&] {
        const int i = mission.robotIndex(robot_id);
        if (i < 0) throw Error(mission.file.string() + ": the mission has no robot \"" + std::string(robot_id) + "\"");
        return static_cast<std::size_t>(i);
      }())),
      robot_index_(mission.robotIndex(robot_id)),
      controller_(controller),
      options_(options) {
  if (options_.tick <= 0) throw Error("mission runner: the tick must be > 0");
  const HeightRange reach = reachableHeights(model);
  reach_min_ = reach.min;
  reach_max_ = reach.max;
  for (int i = kNumBaseDof; i < kNv; ++i) {
    const JointLimits& l = model.limits[i];
    if (robot_.start_q[i] < l.lower || robot_.start_q[i] > l.upper)
      throw Error(mission.file.string() + ": /robots/" + robot_.id + "/start/q/" + std::to_string(i) + ": expected " +
                  model.bodies[i].joint_name + " within [" + std::to_string(l.lower) + ", " + std::to_string(l.upper) +
                  "] of " + model.name + ", got " + std::to_string(robot_.start_q[i]));
  }
  const int n = static_cast<int>(robot_.states.size());
  states_.resize(n);
  summary_.resize(n);
  for (int k = 0; k < n; ++k) {
    const StateSpec& s = robot_.states[k];
    states_[k].configure(s);
    StateSummary& sum = summary_[k];
    sum.id = s.id;
    sum.motion = s.has_target;
    sum.t0 = toSeconds(s.t0);
    sum.t_d = toSeconds(s.t_d);
    sum.note = kNoteNotRun;
    // Transitions as data.
    transitions_.push_back({k, Event::kWindowEnd, k + 1 < n ? k + 1 : kToDone});
    transitions_.push_back({k, Event::kGuardTimeoutHold, kToHold});
    transitions_.push_back({k, Event::kGuardTimeoutAbort, kToAbort});
    transitions_.push_back({k, Event::kTargetMissing, kToHold});
  }
  status_.robot = robot_index_;
  status_.robot_id = robot_.robot_id;
  status_.gripper_closed = robot_.start_gripper_closed;
}

bool MissionRunner::finished() const {
  return status_.phase == Phase::kDone || status_.phase == Phase::kHolding || status_.phase == Phase::kAborted;
}

int MissionRunner::transition(int from, Event e) const {
  for (const Transition& tr : transitions_)
    if (tr.from == from && tr.event == e) return tr.to;
  return kToHold;
}

bool MissionRunner::guardsMet(std::span<const PeerStatus> peers, int* timed_out, MissionTime t) const {
  const StateSpec& s = *states_[current_].spec;
  bool all = true;
  *timed_out = -1;
  for (std::size_t i = 0; i < s.guards.size(); ++i) {
    const Guard& g = s.guards[i];
    bool met = false;
    if (g.robot >= 0 && static_cast<std::size_t>(g.robot) < peers.size()) {
      const PeerStatus& p = peers[g.robot];
      if (p.valid) {
        if (g.kind == GuardKind::kGripper) {
          met = p.gripper_closed == g.gripper_closed;
        } else if (p.state_index > g.state) {
          met = true;
        } else if (p.state_index == g.state) {
          met = g.condition == StateCondition::kStarted ? p.started
                : g.condition == StateCondition::kReached ? p.reached
                                                          : p.settled;
        }
      }
    }
    if (!met) {
      all = false;
      if (*timed_out < 0 && t >= s.t0 + g.timeout) *timed_out = static_cast<int>(i);
    }
  }
  return all;
}

void MissionRunner::enter(int k, MissionTime t) {
  current_ = k;
  started_ = false;
  next_action_ = 0;
  in_tolerance_since_ = -1;
  const StateSpec& s = *states_[k].spec;
  status_.state_index = k;
  status_.state_id = s.id;
  status_.state_t0 = s.t0;
  status_.state_start = s.t0;
  status_.t_d = s.t_d;
  status_.started = false;
  status_.reached = false;
  status_.phase = Phase::kGuardWait;
  summary_[k].entered = true;
  summary_[k].note = kNoteStopped;
  out_.state_entered = true;
  (void)t;
}

bool MissionRunner::startState(MissionTime t, const FrameInputs& frames) {
  const StateSpec& s = *states_[current_].spec;
  if (s.has_target) {
    const int f = s.target.frame;
    if (f < 0 || f >= frames.size() || !frames.valid(f)) return false;
    const Pose target = applyOffset(frames.pose(f), s.target.offset);
    const double z = target.p.z();
    if (!(z >= options_.floor_height && z >= reach_min_ - kHeightTolerance && z <= reach_max_ + kHeightTolerance)) {
      // No base pose and no arm configuration reaches it (the controller would chase it into
      // a singularity): keep regulating the last goal.
      stop(Phase::kHolding, Health::kHold, kNoteOutOfReach, t);
      return true;
    }
    EndEffectorGoal goal;
    goal.position = true;
    goal.p = target.p;
    goal.orientation = s.regulates_orientation;
    goal.R = Quat(target.R);
    goal.t_f = toSeconds(s.t_d);
    controller_.setTaskStack(s.tasks.data(), s.num_tasks);
    controller_.setGoal(goal);
    out_.goal_set = true;
    out_.goal = goal;
    has_goal_ = true;
    goal_orientation_ = s.regulates_orientation;
    stack_size_ = s.num_tasks;
  }
  started_ = true;
  start_ = t;
  in_tolerance_since_ = -1;
  status_.state_start = t;
  status_.started = true;
  StateSummary& sum = summary_[current_];
  sum.started = true;
  sum.start = toSeconds(t);
  sum.guard_delay = toSeconds(t - s.t0);
  sum.regulates_orientation = has_goal_ && goal_orientation_;
  out_.state_started = true;
  return true;
}

void MissionRunner::runState(MissionTime t) {
  const StateSpec& s = *states_[current_].spec;
  const MissionTime in_state = t - start_;
  while (next_action_ < s.gripper.size() && in_state >= s.gripper[next_action_].at) {
    out_.gripper = s.gripper[next_action_].command;
    status_.gripper_closed = out_.gripper == GripperCommand::kClose;
    ++next_action_;
  }
  status_.reached = in_state >= s.t_d;
  status_.phase = status_.reached ? Phase::kIdle : (s.has_target ? Phase::kMoving : Phase::kGripping);
}

void MissionRunner::teardown(MissionTime t, bool completed, std::string_view note) {
  (void)t;
  StateSummary& sum = summary_[current_];
  const StateSpec& s = *states_[current_].spec;
  sum.completed = completed;
  if (!sum.started) {
    sum.skipped = completed;
    sum.pass = false;
    sum.note = completed ? kNoteSkipped : note;
    return;
  }
  if (has_goal_ && in_tolerance_since_ >= 0) sum.settle_time = toSeconds(in_tolerance_since_ - start_);
  if (!completed) {
    sum.pass = false;
    sum.note = note;
    return;
  }
  if (!has_goal_) {
    sum.pass = true;
    sum.note = "";
  } else if (std::isnan(sum.settle_time)) {
    sum.pass = false;
    sum.note = kNoteNotSettled;
  } else if (s.has_target && sum.settle_time > toSeconds(s.t_d) + options_.settle_slack) {
    sum.pass = false;
    sum.note = kNoteLate;
  } else {
    sum.pass = true;
    sum.note = "";
  }
}

bool MissionRunner::fire(Event e, MissionTime t) {
  const int to = transition(current_, e);
  const std::string_view note = e == Event::kGuardTimeoutHold    ? kNoteGuardHold
                                : e == Event::kGuardTimeoutAbort ? kNoteGuardAbort
                                : e == Event::kTargetMissing     ? kNoteTargetMissing
                                                                 : std::string_view();
  switch (to) {
    case kToDone:
      status_.phase = Phase::kDone;
      status_.time_in_state = toSeconds(t - start_);
      return false;
    case kToHold: stop(Phase::kHolding, Health::kHold, note, t); return false;
    case kToAbort: stop(Phase::kAborted, Health::kAbort, note, t); return false;
    default: enter(to, t); return true;
  }
}

void MissionRunner::stop(Phase phase, Health health, std::string_view message, MissionTime t) {
  teardown(t, false, message);
  status_.phase = phase;
  status_.health = health;
  status_.message = message;
  if (phase == Phase::kAborted) {
    controller_.clearGoal();
    has_goal_ = false;
  }
}

const TickOutput& MissionRunner::tick(MissionTime t, const FrameInputs& frames, std::span<const PeerStatus> peers) {
  out_.gripper = GripperCommand::kNone;
  out_.state_entered = out_.state_started = out_.goal_set = false;
  last_t_ = t;
  ticked_ = true;
  if (finished()) {
    if (status_.phase == Phase::kDone) status_.time_in_state = toSeconds(t - start_);
    return out_;
  }
  // Window ends: every state whose successor's t_0 has come is left (first tick with t >= t_0).
  while (true) {
    if (current_ < 0) {
      if (t < robot_.states[0].t0) {
        status_.phase = Phase::kPending;
        return out_;
      }
      enter(0, t);
      continue;
    }
    const StateSpec& s = *states_[current_].spec;
    if (t < s.window_end) break;
    teardown(t, true, "");
    if (!fire(Event::kWindowEnd, t)) return out_;
  }
  if (!started_) {
    int timed_out = -1;
    if (guardsMet(peers, &timed_out, t)) {
      const bool started = startState(t, frames);
      if (finished()) return out_;  // the target was out of reach: holding
      if (!started) {
        // The target frame has not been received (yet): wait for it like a guard, at most the
        // state's t_w (its slack in the schedule); still missing then, hold.
        const StateSpec& s = *states_[current_].spec;
        status_.time_in_state = toSeconds(t - s.t0);
        if (t >= s.t0 + s.t_w) fire(Event::kTargetMissing, t);
        return out_;
      }
    } else {
      status_.time_in_state = toSeconds(t - states_[current_].spec->t0);
      if (timed_out >= 0) {
        const Guard& g = states_[current_].spec->guards[timed_out];
        fire(g.on_timeout == TimeoutAction::kHold ? Event::kGuardTimeoutHold : Event::kGuardTimeoutAbort, t);
      }
      return out_;
    }
  }
  runState(t);
  status_.time_in_state = toSeconds(t - start_);
  return out_;
}

void MissionRunner::observe(const ControllerFeedback& f) {
  if (!f.valid) return;
  status_.position_error = f.position_error;
  status_.orientation_error = f.orientation_error;
  const bool within = has_goal_ && f.position_error < options_.position_tolerance &&
                      (!goal_orientation_ || f.orientation_error < options_.orientation_tolerance);
  status_.settled = within;
  if (!f.ok) {
    if (status_.health == Health::kOk) {
      status_.health = Health::kDegraded;
      status_.message = kNoteController;
    }
  }
  if (current_ < 0 || !started_ || !ticked_) return;
  // Attribute this step to the state active at the last tick (if it is still running).
  if (status_.phase != Phase::kMoving && status_.phase != Phase::kGripping && status_.phase != Phase::kIdle) return;
  StateSummary& sum = summary_[current_];
  if (within) {
    if (in_tolerance_since_ < 0) in_tolerance_since_ = last_t_;
  } else {
    in_tolerance_since_ = -1;
  }
  if (has_goal_) {
    sum.final_position_error = f.position_error;
    sum.final_orientation_error = goal_orientation_ ? f.orientation_error : std::numeric_limits<double>::quiet_NaN();
  }
  const int levels = stack_size_ >= 0 ? std::min(stack_size_, f.num_levels) : f.num_levels - 1;
  for (int i = 0; i < levels; ++i)
    if (f.lost_rank[i] > 0) sum.conflict = true;
}

}  // namespace rhid::mission
