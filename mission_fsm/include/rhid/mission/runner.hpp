#pragma once
// The timed mission FSM of one robot (docs/missions.md, "Runtime"). Each tick of the 1 kHz
// mission clock, in this order:
//   1. runner.tick(t, frames, peers): enters the state whose t_0 has come (the first tick with
//      t >= t_0, in integer nanoseconds), evaluates its guards on the other robots' statuses,
//      and at the state's start samples its target frame and issues the controller commands
//      (task stack, goal with t_f = t_d) through the ControllerPort, so that the controller's
//      step at this same tick starts the TBG from e(0), e'(0) sampled then; gripper actions
//      come out in the TickOutput at their times.
//   2. the controller's step at t.
//   3. runner.observe(feedbackFrom(step output)): errors, settled flag and lost rank of that
//      step, attributed to the state that was active at t.
// A state without a target issues nothing to the controller: its goal, TBG and integrators
// keep running. Transitions are data (a table built at construction): window end -> next
// state (or done), guard timeout -> hold or abort, target frame missing after t_w -> hold.
// Outside the table, a target sampled at the state's start under the floor, or above or below
// every height the end effector can reach, stops the mission in `holding` (startState).
//
// tick() and observe() do not allocate; status and summary strings are views into the Mission,
// which must outlive the runner.

#include <array>
#include <limits>
#include <nlohmann/json.hpp>
#include <span>
#include <string_view>
#include <vector>

#include "rhid/control/controller.hpp"
#include "rhid/mission/mission.hpp"
#include "rhid/model/model.hpp"

namespace rhid {
class RhidController;
}

namespace rhid::mission {

// What the runner asks of the controller.
class ControllerPort {
 public:
  virtual ~ControllerPort() = default;
  virtual void setTaskStack(const TaskKind* stack, int count) = 0;
  virtual void setGoal(const EndEffectorGoal& goal) = 0;
  virtual void clearGoal() = 0;
};

// Forwards to the RHID controller (none of its calls allocates).
class RhidControllerPort final : public ControllerPort {
 public:
  explicit RhidControllerPort(RhidController& controller) : controller_(controller) {}
  void setTaskStack(const TaskKind* stack, int count) override;
  void setGoal(const EndEffectorGoal& goal) override;
  void clearGoal() override;

 private:
  RhidController& controller_;
};

// Current poses of the mission's frames, indexed like Mission::frames (robot grippers
// included), filled by the agent from the hub's TargetFrame / RobotPose samples. A frame keeps
// its last pose until it is set again or invalidated.
class FrameInputs {
 public:
  explicit FrameInputs(const Mission& mission);
  int index(std::string_view name) const;  // -1 if the mission has no such frame
  void set(int frame, const Pose& pose);
  void invalidate(int frame);
  bool valid(int frame) const { return valid_[frame] != 0; }
  const Pose& pose(int frame) const { return poses_[frame]; }
  int size() const { return static_cast<int>(poses_.size()); }

 private:
  const Mission& mission_;
  std::vector<Pose> poses_;
  std::vector<char> valid_;
};

enum class Phase {
  kPending,    // before the first state's t_0
  kGuardWait,  // at or after t_0, waiting for the state's guards
  kMoving,     // motion state, t - start < t_d
  kGripping,   // state without a target, t - start < t_d
  kIdle,       // t_w (and any gap before an absolute next t_0)
  kHolding,    // a guard timed out with "hold" (or the target frame was still missing after t_w): no new motion
  kAborted,    // a guard timed out with "abort": goal cleared
  kDone        // the last state's window ended; the last goal keeps being regulated
};
const char* phaseName(Phase p);

enum class Health { kOk, kDegraded, kHold, kAbort };
const char* healthName(Health h);

// What another robot publishes, as far as guards need it. From a DDS AgentStatus: state_index;
// started = phase is moving, gripping or idle (or later state); reached = mission time -
// state start >= t_d; settled; and gripper_closed from its latest GripperCommand.
struct PeerStatus {
  bool valid = false;     // a status has been received
  int state_index = -1;
  bool started = false;   // the current state's actions have started (guards passed)
  bool reached = false;   // the current state has run for its t_d
  bool settled = false;
  bool gripper_closed = false;
};

// From the controller's step at this tick.
struct ControllerFeedback {
  bool valid = false;             // false: no step ran (errors are not updated)
  bool ok = true;                 // the controller's own health flag
  bool goal_active = false;
  double position_error = 0.0;    // |e_p| [m]
  double orientation_error = 0.0; // |e_xi|
  std::array<int, 8> lost_rank{}; // per level, highest priority first (posture last)
  int num_levels = 0;
};
ControllerFeedback feedbackFrom(const ControlOutput& out);

struct RobotStatus {
  int robot = -1;                 // index in Mission::robots
  int robot_id = 0;
  int state_index = -1;           // -1 before the first state is entered
  std::string_view state_id;
  Phase phase = Phase::kPending;
  MissionTime state_t0 = 0;       // scheduled t_0 of the current state
  MissionTime state_start = 0;    // when its actions started (t_0 + guard delay)
  MissionTime t_d = 0;
  double time_in_state = 0.0;     // s since state_start (since t_0 while waiting for guards)
  bool started = false;
  bool reached = false;
  bool settled = false;           // errors of the running goal under the tolerances
  double position_error = 0.0, orientation_error = 0.0;
  bool gripper_closed = false;    // as last commanded
  Health health = Health::kOk;
  std::string_view message;       // why the health is not ok
};
PeerStatus peerStatus(const RobotStatus& status);

struct TickOutput {
  GripperCommand gripper = GripperCommand::kNone;  // a gripper command to send now
  bool state_entered = false;     // a state was entered at this tick (t >= its t_0)
  bool state_started = false;     // a state's actions started at this tick
  bool goal_set = false;          // setGoal was issued at this tick
  EndEffectorGoal goal;           // the goal issued (when goal_set)
};

// Per state, for the launcher's run summary.
struct StateSummary {
  std::string_view id;
  bool motion = false;
  bool entered = false, started = false, completed = false, skipped = false;
  double t0 = 0.0, start = 0.0, t_d = 0.0;  // s: scheduled t_0, actual start
  double guard_delay = 0.0;                 // s
  // First time (s from the start) after which the errors stayed under the tolerances until the
  // state's end; NaN when they did not settle (or there was no goal to regulate).
  double settle_time = std::numeric_limits<double>::quiet_NaN();
  double final_position_error = std::numeric_limits<double>::quiet_NaN();
  double final_orientation_error = std::numeric_limits<double>::quiet_NaN();
  bool regulates_orientation = false;
  bool conflict = false;          // the controller lost rank on the state's task levels
  bool pass = false;
  std::string_view note;          // why not passed, or "" when passed
};

// The summary as the launcher reads it from an agent's result file (docs/processes.md, "Result
// files"): one object per state with name, t_d, settle_time (null = never), position_error,
// orientation_error (null when not regulated or never measured), passed, plus t_0, start,
// guard_delay, motion, conflict, note. Not for the 1 kHz loop (it allocates).
nlohmann::json summaryJson(const std::vector<StateSummary>& summary);
// Every state passed.
bool missionPassed(const std::vector<StateSummary>& summary);

struct RunnerOptions {
  MissionTime tick = kTickNs;
  double position_tolerance = 0.01;    // m
  double orientation_tolerance = 0.02; // |e_xi|
  double settle_slack = 0.0;           // s: a motion state passes if it settled by t_d + slack
  double floor_height = 0.0;           // m: a target below it is not sent (as rhid_mission check)
};

class MissionRunner {
 public:
  MissionRunner(const Mission& mission, std::string_view robot_id, const Model& model, ControllerPort& controller,
                const RunnerOptions& options = {});

  // Step 1 of a tick (before the controller's step at t). peers: one entry per mission robot
  // (this robot's own entry is ignored).
  const TickOutput& tick(MissionTime t, const FrameInputs& frames, std::span<const PeerStatus> peers);
  // Step 3 of the tick: the controller's output of its step at the same t.
  void observe(const ControllerFeedback& feedback);

  const RobotStatus& status() const { return status_; }
  const std::vector<StateSummary>& summary() const { return summary_; }
  bool finished() const;  // done, holding or aborted
  const RobotSpec& robot() const { return robot_; }

 private:
  enum class Event { kWindowEnd, kGuardTimeoutHold, kGuardTimeoutAbort, kTargetMissing };
  static constexpr int kToHold = -2, kToAbort = -3, kToDone = -4;
  struct Transition {
    int from;
    Event event;
    int to;
  };
  // One state object per mission state, mc_rtc style: configure once, start when its guards
  // pass, run every tick, teardown at its window end (or when the mission stops in it).
  struct State {
    const StateSpec* spec = nullptr;
    void configure(const StateSpec& s) { spec = &s; }
  };

  int transition(int from, Event e) const;
  bool fire(Event e, MissionTime t);  // follows the transition table; false when the mission stops
  void enter(int k, MissionTime t);
  bool startState(MissionTime t, const FrameInputs& frames);
  void runState(MissionTime t);
  void teardown(MissionTime t, bool completed, std::string_view note);
  void stop(Phase phase, Health health, std::string_view message, MissionTime t);
  bool guardsMet(std::span<const PeerStatus> peers, int* timed_out, MissionTime t) const;

  const Mission& mission_;
  const RobotSpec& robot_;
  int robot_index_;
  ControllerPort& controller_;
  RunnerOptions options_;
  double reach_min_ = 0.0, reach_max_ = 0.0;  // heights the end effector reaches (m)
  std::vector<State> states_;
  std::vector<Transition> transitions_;
  std::vector<StateSummary> summary_;
  RobotStatus status_;
  TickOutput out_;
  int current_ = -1;
  bool started_ = false;        // the current state's actions started
  MissionTime start_ = 0;       // when
  std::size_t next_action_ = 0;
  MissionTime last_t_ = 0;
  bool ticked_ = false;
  // The goal the controller regulates (this state's or an earlier one's).
  bool has_goal_ = false;
  bool goal_orientation_ = false;
  int stack_size_ = -1;         // -1: the controller's configured stack (none set yet)
  MissionTime in_tolerance_since_ = -1;
};

}  // namespace rhid::mission
