#pragma once
// Feasibility check of a mission against the robots' limits (the paper's Remark 4.2 assumes a
// feasible profile; this checks it before anything moves). docs/missions.md, "Feasibility
// check", says what each estimate is. In short, per motion state:
//   - the plan: the state starts where the previous target left the end effector (the start
//     q for the first state); frames are their nominal/fixed poses, another robot's gripper is
//     its planned end-effector pose, and an object taken by a gripper (close with "object")
//     follows that gripper in the plan;
//   - the TBG profile (1)-(3) with e'(0) = 0: end-effector peak speed max|h1'| d and peak
//     acceleration max|h1''| d for the distance d, both taken from rhid::TimeBaseGenerator;
//   - a rough inverse kinematics (inertia-weighted damped least squares with a posture term in
//     the null space, like the controller's lowest level) gives the end configuration q*; the
//     joint path q(t) = q0 + (1 - h1(t)) (q* - q0) follows the same profile, so the arm joint
//     speeds are (q* - q0) h1'(t) and the wheel speeds J_b^T times the base twist;
//   - the torque estimate is the nominal model's inverse dynamics (RNEA: A(q) qdd + b(q, qd),
//     gravity included) along that path, distributed to the 9 actuators by (79)-(80) and
//     compared with their effort limits;
//   - workspace: a target below the floor, above or below the heights the end effector can
//     reach from any base pose, or that the inverse kinematics cannot reach within the joint
//     limits, is infeasible.

#include <iosfwd>
#include <string>
#include <vector>

#include "rhid/mission/mission.hpp"
#include "rhid/model/model.hpp"

namespace rhid::mission {

struct CheckOptions {
  int tbg_order = 5;                     // the controller's TBG order r
  int samples = 400;                     // points along each motion's profile
  double floor_height = 0.0;             // m: targets below are infeasible
  double joint_margin = 0.05;            // rad: the IK keeps arm joints this far inside their limits
  double ik_position_tolerance = 1e-3;   // m
  double ik_orientation_tolerance = 1e-2;  // rad
  double limit_fraction = 1.0;           // a peak above this fraction of a limit is infeasible
};

// Peaks of the normalised TBG (t_f = 1): max |h1'| and max |h1''| on [0, 1]; for a distance d
// and time t_d, the profile's peak speed is dh1 d / t_d and its peak acceleration ddh1 d / t_d^2.
struct TbgPeaks {
  double dh1 = 0.0, ddh1 = 0.0;
};
TbgPeaks tbgPeaks(int order);

// Heights of the end-effector origin over the arm's joint ranges (the base is planar, so the
// height does not depend on the base pose).
struct HeightRange {
  double min = 0.0, max = 0.0;
};
HeightRange reachableHeights(const Model& model);
// "" when a target at height z is inside the range and not below the floor, else why not
// ("target below the floor (z = ...)" or "unreachable height z = ... m (the end effector
// reaches ... to ... m)"). The range is met to kHeightTolerance.
inline constexpr double kHeightTolerance = 1e-6;  // m
std::string heightProblem(const HeightRange& range, double z, double floor_height);

// The rough inverse kinematics used by the check.
struct ReachResult {
  VecN q = VecN::Zero();
  double position_error = 0.0;     // m
  double orientation_error = 0.0;  // rad (0 when the orientation is not regulated)
  bool converged = false;
  int iterations = 0;
};
ReachResult solveReach(const Model& model, const VecN& q_start, const Pose& target, bool orientation,
                       const VecN& q_posture, const CheckOptions& options = {});

struct StateCheck {
  std::string robot, state;
  double t0 = 0.0, t_d = 0.0;        // s
  bool motion = false;
  double distance = 0.0;             // m, end effector from the state's start pose to its target
  double rotation = 0.0;             // rad, likewise (0 when the orientation is not regulated)
  double peak_speed = 0.0;           // m/s of the end effector along the TBG profile
  double peak_accel = 0.0;           // m/s^2
  double velocity_ratio = 0.0;       // worst |speed| / limit over arm joints and wheels
  std::string velocity_limiter;      // which one
  double peak_joint_speed = 0.0, joint_speed_limit = 0.0;  // of the limiter (rad/s)
  double torque_ratio = 0.0;         // worst |tau_a| / effort limit over the 9 actuators
  std::string torque_limiter;
  double peak_torque = 0.0, torque_limit = 0.0;  // of the limiter (N m)
  bool feasible = true;
  bool out_of_reach = false;         // the target's height is outside what the arm reaches, or below the floor
  std::string reach_problem;         // then: that reason alone (heightProblem)
  std::string reason;                // why not (or a note), empty when nothing to say
};

struct FeasibilityReport {
  std::string mission;
  std::vector<StateCheck> states;    // robot by robot, state by state
  bool feasible() const;
};

// models[i] is the control model of mission.robots[i] (nominal parameters).
FeasibilityReport checkFeasibility(const Mission& mission, const std::vector<const Model*>& models,
                                   const CheckOptions& options = {});
// Loads each robot's URDF with the nominal parameters (loadNominalModel).
FeasibilityReport checkFeasibility(const Mission& mission, const CheckOptions& options = {});
// mission.robots[robot]'s URDF with the parameter file beside it (youbot_nominal.json for
// youbot.urdf); an error names the mission file and /robots/<id>/urdf.
Model loadNominalModel(const Mission& mission, std::size_t robot);

// One row per state: robot, state, t_0, t_d, distance, peak v, speed vs limit, peak a, torque
// vs limit, verdict, reason.
void printReport(std::ostream& out, const FeasibilityReport& report);

}  // namespace rhid::mission
