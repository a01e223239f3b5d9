#include "rhid/mission/feasibility.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <ostream>

#include "rhid/common/error.hpp"
#include "rhid/control/time_base_generator.hpp"
#include "rhid/model/algorithms.hpp"
#include "rhid/model/base_kinematics.hpp"

namespace rhid::mission {

namespace {

std::string num(double v, int digits = 2) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// Rotation from R to R_d as a world-axes rotation vector.
Vec3 rotationError(const Mat3& R, const Mat3& R_d) {
  const Eigen::AngleAxisd aa(Mat3(R_d * R.transpose()));
  return aa.angle() * aa.axis();
}


}  // namespace

TbgPeaks tbgPeaks(int order) {
  const TimeBaseGenerator tbg(order, 1.0);
  TbgPeaks p;
  const int n = 20000;
  for (int k = 0; k <= n; ++k) {
    const TimeBaseGenerator::Value v = tbg.evaluate(static_cast<double>(k) / n);
    p.dh1 = std::max(p.dh1, std::abs(v.dh1));
    p.ddh1 = std::max(p.ddh1, std::abs(v.ddh1));
  }
  return p;
}

HeightRange reachableHeights(const Model& model) {
  Data data(model);
  const int ee = model.frameIndex("end_effector");
  // Joints 1 (yaw) and 5 (roll about the tool axis) do not change the height of the tool
  // origin; the three pitch joints are swept on a grid, and the lowest and the highest point
  // are then refined by a pattern search within the joint limits (the grid alone misses an
  // extremum between its points by up to a millimetre).
  const int idx[3] = {kNumBaseDof + 1, kNumBaseDof + 2, kNumBaseDof + 3};
  const int n = 24;
  VecN q = VecN::Zero();
  for (int i = kNumBaseDof; i < kNv; ++i) q[i] = 0.5 * (model.limits[i].lower + model.limits[i].upper);
  auto height = [&](const VecN& x) {
    forwardKinematics(model, data, x);
    return framePose(model, data, ee).p.z();
  };
  HeightRange r{1e300, -1e300};
  VecN q_min = q, q_max = q;
  for (int a = 0; a <= n; ++a)
    for (int b = 0; b <= n; ++b)
      for (int c = 0; c <= n; ++c) {
        const int s[3] = {a, b, c};
        for (int k = 0; k < 3; ++k) {
          const JointLimits& l = model.limits[idx[k]];
          q[idx[k]] = l.lower + (l.upper - l.lower) * s[k] / n;
        }
        const double z = height(q);
        if (z < r.min) r.min = z, q_min = q;
        if (z > r.max) r.max = z, q_max = q;
      }
  for (const double sign : {1.0, -1.0}) {  // +1: refine the highest point, -1: the lowest
    VecN x = sign > 0 ? q_max : q_min;
    double best = sign * height(x);
    double step = 0.0;
    for (int k = 0; k < 3; ++k) step = std::max(step, (model.limits[idx[k]].upper - model.limits[idx[k]].lower) / n);
    while (step > 1e-7) {
      bool improved = false;
      for (int k = 0; k < 3; ++k)
        for (const double d : {step, -step}) {
          VecN y = x;
          const JointLimits& l = model.limits[idx[k]];
          y[idx[k]] = std::clamp(x[idx[k]] + d, l.lower, l.upper);
          const double v = sign * height(y);
          if (v > best) best = v, x = y, improved = true;
        }
      if (!improved) step *= 0.5;
    }
    (sign > 0 ? r.max : r.min) = sign * best;
  }
  return r;
}

std::string heightProblem(const HeightRange& range, double z, double floor_height) {
  if (z < floor_height) return "target below the floor (z = " + num(z, 3) + " m)";
  if (z < range.min - kHeightTolerance || z > range.max + kHeightTolerance)
    return "unreachable height z = " + num(z, 3) + " m (the end effector reaches " + num(range.min, 3) + " to " +
           num(range.max, 3) + " m)";
  return "";
}

namespace {
ReachResult solveReachFrom(const Model& model, const VecN& q_start, const Pose& target, bool orientation,
                           const VecN& q_posture, const CheckOptions& options) {
  Data data(model);
  const int ee = model.frameIndex("end_effector");
  ReachResult res;
  VecN q = q_start;
  const double lambda2 = 1e-6;
  const double posture_gain = 0.2;
  Mat6N J;
  for (int it = 0; it < 3000; ++it) {
    crba(model, data, q);  // also the kinematics
    const Pose P = framePose(model, data, ee);
    Vec6 e = Vec6::Zero();
    e.head<3>() = target.p - P.p;
    if (orientation) e.tail<3>() = rotationError(P.R, target.R);
    res.position_error = e.head<3>().norm();
    res.orientation_error = e.tail<3>().norm();
    const bool task_done = res.position_error < 0.1 * options.ik_position_tolerance &&
                           (!orientation || res.orientation_error < 0.1 * options.ik_orientation_tolerance);
    // Bounded steps: the linearisation holds over a few centimetres / a few degrees.
    const double sp = res.position_error > 0.05 ? 0.05 / res.position_error : 1.0;
    const double so = res.orientation_error > 0.1 ? 0.1 / res.orientation_error : 1.0;
    e.head<3>() *= sp;
    e.tail<3>() *= so;
    frameJacobian(model, data, ee, J);
    // Inertia weighting by the diagonal of A (a heavy base moves less than a light wrist);
    // joints at a limit that the step would push further are locked for this step.
    VecN w_inv;
    for (int i = 0; i < kNv; ++i) w_inv[i] = 1.0 / std::max(data.A(i, i), 1e-6);
    VecN locked = VecN::Zero();
    VecN dq = VecN::Zero();
    for (int pass = 0; pass < 3; ++pass) {
      const int rows = orientation ? 6 : 3;
      Eigen::Matrix<double, 6, kNv> Jm = J;
      for (int i = 0; i < kNv; ++i)
        if (locked[i] > 0) Jm.col(i).setZero();
      const Eigen::MatrixXd Jr = Jm.topRows(rows);
      const Eigen::MatrixXd JW = Jr * w_inv.asDiagonal();
      const Eigen::MatrixXd M = JW * Jr.transpose() + lambda2 * Eigen::MatrixXd::Identity(rows, rows);
      const Eigen::MatrixXd Minv = M.ldlt().solve(Eigen::MatrixXd::Identity(rows, rows));
      const Eigen::MatrixXd pinv = JW.transpose() * Minv;  // W^-1 J^T (J W^-1 J^T)^-1
      VecN post = VecN::Zero();
      for (int i = kNumBaseDof; i < kNv; ++i)
        if (locked[i] == 0) post[i] = posture_gain * (q_posture[i] - q[i]);
      const Eigen::MatrixXd N = Eigen::MatrixXd::Identity(kNv, kNv) - pinv * Jr;
      dq = pinv * e.head(rows) + N * post;
      for (int i = 0; i < kNv; ++i)
        if (locked[i] > 0) dq[i] = 0.0;
      bool changed = false;
      for (int i = kNumBaseDof; i < kNv; ++i) {
        const JointLimits& l = model.limits[i];
        const double lo = l.lower + options.joint_margin, hi = l.upper - options.joint_margin;
        if (locked[i] == 0 && ((q[i] + dq[i] < lo && dq[i] < 0) || (q[i] + dq[i] > hi && dq[i] > 0))) {
          locked[i] = 1;
          changed = true;
        }
      }
      if (!changed) break;
    }
    res.iterations = it + 1;
    if (task_done && dq.norm() < 1e-5) break;
    q += dq;
    for (int i = kNumBaseDof; i < kNv; ++i) {
      const JointLimits& l = model.limits[i];
      q[i] = std::clamp(q[i], l.lower + options.joint_margin, l.upper - options.joint_margin);
    }
  }
  res.q = q;
  res.converged = res.position_error < options.ik_position_tolerance &&
                  (!orientation || res.orientation_error < options.ik_orientation_tolerance);
  return res;
}
}  // namespace

ReachResult solveReach(const Model& model, const VecN& q_start, const Pose& target, bool orientation,
                       const VecN& q_posture, const CheckOptions& options) {
  ReachResult best = solveReachFrom(model, q_start, target, orientation, q_posture, options);
  if (best.converged) return best;
  // Second try from the posture's arm with the base turned towards the target and placed so
  // that the target is in front of the arm (a local solver can stall at a singular start).
  VecN seed = q_posture;
  const double yaw = std::atan2(target.p.y() - q_start[1], target.p.x() - q_start[0]);
  seed[0] = target.p.x() - 0.35 * std::cos(yaw);
  seed[1] = target.p.y() - 0.35 * std::sin(yaw);
  seed[2] = yaw;
  ReachResult second = solveReachFrom(model, seed, target, orientation, q_posture, options);
  const auto score = [](const ReachResult& r) { return r.position_error + 0.1 * r.orientation_error; };
  if (second.converged || score(second) < score(best)) best = second;
  return best;
}

bool FeasibilityReport::feasible() const {
  return std::all_of(states.begin(), states.end(), [](const StateCheck& s) { return s.feasible; });
}

namespace {

struct PlanRobot {
  VecN q = VecN::Zero();
  Pose ee;
};

struct Event {
  MissionTime time;
  int kind;  // 0: gripper action, 1: state start (actions first at equal times)
  int robot, state, action;
};

// Speeds and torques along the joint path q(t) = q0 + (1 - h1(t)) dq of one motion.
void profileLimits(const Model& model, const VecN& q0, const VecN& dq, double t_d, const CheckOptions& o,
                   StateCheck& row) {
  Data data(model);
  const TimeBaseGenerator tbg(o.tbg_order, t_d);
  const VecA effort = actuatorEffortLimits(model);
  const Mat34 Jb = baseWrenchMap(model.base);
  row.velocity_ratio = 0.0;
  row.torque_ratio = 0.0;
  for (int k = 0; k <= o.samples; ++k) {
    const double t = t_d * k / o.samples;
    const TimeBaseGenerator::Value h = tbg.evaluate(t);
    const VecN q = q0 + (1.0 - h.h1) * dq;
    const VecN qd = -h.dh1 * dq;
    const VecN qdd = -h.ddh1 * dq;
    for (int i = kNumBaseDof; i < kNv; ++i) {
      const double r = std::abs(qd[i]) / model.limits[i].velocity;
      if (r > row.velocity_ratio) {
        row.velocity_ratio = r;
        row.velocity_limiter = model.bodies[i].joint_name;
        row.peak_joint_speed = std::abs(qd[i]);
        row.joint_speed_limit = model.limits[i].velocity;
      }
    }
    const Vec4 wheel = wheelSpeeds(Jb, q[2], qd[0], qd[1], qd[2]);
    for (int w = 0; w < kNumWheels; ++w) {
      const double r = std::abs(wheel[w]) / model.base.wheel_velocity;
      if (r > row.velocity_ratio) {
        row.velocity_ratio = r;
        row.velocity_limiter = kActuatorNames[w];
        row.peak_joint_speed = std::abs(wheel[w]);
        row.joint_speed_limit = model.base.wheel_velocity;
      }
    }
    const VecN tau = rnea(model, data, q, qd, qdd);
    const VecA tau_a = distributeTorque(model.base, q[2], tau);
    for (int a = 0; a < kNumActuators; ++a) {
      const double r = std::abs(tau_a[a]) / effort[a];
      if (r > row.torque_ratio) {
        row.torque_ratio = r;
        row.torque_limiter = kActuatorNames[a];
        row.peak_torque = std::abs(tau_a[a]);
        row.torque_limit = effort[a];
      }
    }
  }
}

void staticTorque(const Model& model, const VecN& q, StateCheck& row) {
  Data data(model);
  const VecA effort = actuatorEffortLimits(model);
  const VecA tau_a = distributeTorque(model.base, q[2], computeGeneralizedGravity(model, data, q));
  for (int a = 0; a < kNumActuators; ++a) {
    const double r = std::abs(tau_a[a]) / effort[a];
    if (r > row.torque_ratio) {
      row.torque_ratio = r;
      row.torque_limiter = kActuatorNames[a];
      row.peak_torque = std::abs(tau_a[a]);
      row.torque_limit = effort[a];
    }
  }
}

void addReason(StateCheck& row, const std::string& reason) {
  row.feasible = false;
  row.reason += (row.reason.empty() ? "" : "; ") + reason;
}

}  // namespace

FeasibilityReport checkFeasibility(const Mission& mission, const std::vector<const Model*>& models,
                                   const CheckOptions& o) {
  if (models.size() != mission.robots.size()) throw Error("feasibility check: one model per robot expected");
  FeasibilityReport report;
  report.mission = mission.name;
  const TbgPeaks peaks = tbgPeaks(o.tbg_order);

  std::vector<PlanRobot> plan(mission.robots.size());
  std::vector<HeightRange> heights;
  std::vector<std::string> start_problems(mission.robots.size());
  for (std::size_t r = 0; r < mission.robots.size(); ++r) {
    const Model& model = *models[r];
    const RobotSpec& robot = mission.robots[r];
    plan[r].q = robot.start_q;
    Data data(model);
    forwardKinematics(model, data, robot.start_q);
    plan[r].ee = framePose(model, data, model.frameIndex("end_effector"));
    heights.push_back(reachableHeights(model));
    for (int i = kNumBaseDof; i < kNv; ++i) {
      const JointLimits& l = model.limits[i];
      if (robot.start_q[i] < l.lower || robot.start_q[i] > l.upper)
        start_problems[r] += (start_problems[r].empty() ? "" : "; ") + std::string("start q: ") + model.bodies[i].joint_name +
                             " = " + num(robot.start_q[i], 3) + " outside [" + num(l.lower, 3) + ", " + num(l.upper, 3) + "]";
    }
  }
  // Frames in the plan: tracked and fixed at their poses; an object taken by a gripper follows it.
  std::vector<Pose> frame_pose(mission.frames.size());
  std::vector<int> holder(mission.frames.size(), -1);
  std::vector<Pose> held_rel(mission.frames.size());
  for (std::size_t f = 0; f < mission.frames.size(); ++f) frame_pose[f] = mission.frames[f].pose;
  auto poseOf = [&](int f) -> Pose {
    const FrameSpec& spec = mission.frames[f];
    if (spec.kind == FrameKind::kGripper) return plan[spec.robot].ee;
    if (holder[f] >= 0) return plan[holder[f]].ee * held_rel[f];
    return frame_pose[f];
  };

  std::vector<Event> events;
  std::vector<std::vector<StateCheck>> rows(mission.robots.size());
  for (std::size_t r = 0; r < mission.robots.size(); ++r) {
    const RobotSpec& robot = mission.robots[r];
    rows[r].resize(robot.states.size());
    for (std::size_t s = 0; s < robot.states.size(); ++s) {
      const StateSpec& st = robot.states[s];
      events.push_back({st.t0, 1, static_cast<int>(r), static_cast<int>(s), -1});
      for (std::size_t a = 0; a < st.gripper.size(); ++a)
        events.push_back({st.t0 + st.gripper[a].at, 0, static_cast<int>(r), static_cast<int>(s), static_cast<int>(a)});
    }
  }
  std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) {
    if (a.time != b.time) return a.time < b.time;
    if (a.kind != b.kind) return a.kind < b.kind;
    if (a.robot != b.robot) return a.robot < b.robot;
    return a.state < b.state;
  });

  for (const Event& ev : events) {
    const RobotSpec& robot = mission.robots[ev.robot];
    const StateSpec& st = robot.states[ev.state];
    const Model& model = *models[ev.robot];
    PlanRobot& pr = plan[ev.robot];
    if (ev.kind == 0) {
      const GripperAction& a = st.gripper[ev.action];
      if (a.command == GripperCommand::kClose && a.object >= 0) {
        held_rel[a.object] = pr.ee.inverse() * poseOf(a.object);
        holder[a.object] = ev.robot;
      } else if (a.command == GripperCommand::kOpen) {
        for (std::size_t f = 0; f < holder.size(); ++f)
          if (holder[f] == ev.robot) {
            frame_pose[f] = poseOf(static_cast<int>(f));
            holder[f] = -1;
          }
      }
      continue;
    }
    StateCheck& row = rows[ev.robot][ev.state];
    row.robot = robot.id;
    row.state = st.id;
    row.t0 = toSeconds(st.t0);
    row.t_d = toSeconds(st.t_d);
    row.motion = st.has_target;
    if (ev.state == 0 && !start_problems[ev.robot].empty()) addReason(row, start_problems[ev.robot]);
    if (!st.has_target) {
      staticTorque(model, pr.q, row);
      if (row.torque_ratio > o.limit_fraction)
        addReason(row, "holding torque " + row.torque_limiter + " " + num(row.peak_torque) + " N m > limit " +
                           num(row.torque_limit) + " N m");
      continue;
    }
    const Pose target = applyOffset(poseOf(st.target.frame), st.target.offset);
    row.distance = (target.p - pr.ee.p).norm();
    row.rotation = st.regulates_orientation ? rotationError(pr.ee.R, target.R).norm() : 0.0;
    row.peak_speed = peaks.dh1 * row.distance / row.t_d;
    row.peak_accel = peaks.ddh1 * row.distance / (row.t_d * row.t_d);
    if (const std::string why = heightProblem(heights[ev.robot], target.p.z(), o.floor_height); !why.empty()) {
      addReason(row, why);
      row.out_of_reach = true;
      row.reach_problem = why;
    }
    const ReachResult ik = solveReach(model, pr.q, target, st.regulates_orientation, robot.start_q, o);
    if (!ik.converged) {
      addReason(row, "no configuration within the joint limits reaches the target (closest: " + num(ik.position_error, 3) +
                         " m" + (st.regulates_orientation ? ", " + num(ik.orientation_error, 3) + " rad" : std::string()) +
                         " away)");
    }
    profileLimits(model, pr.q, ik.q - pr.q, row.t_d, o, row);
    if (row.velocity_ratio > o.limit_fraction)
      addReason(row, row.velocity_limiter + " speed " + num(row.peak_joint_speed) + " rad/s > limit " +
                         num(row.joint_speed_limit) + " rad/s (t_d too short for this motion)");
    if (row.torque_ratio > o.limit_fraction)
      addReason(row, row.torque_limiter + " torque " + num(row.peak_torque) + " N m > limit " + num(row.torque_limit) +
                         " N m (t_d too short for this motion)");
    pr.q = ik.q;
    Data data(model);
    forwardKinematics(model, data, pr.q);
    pr.ee = framePose(model, data, model.frameIndex("end_effector"));
  }
  for (auto& r : rows)
    for (auto& s : r) report.states.push_back(s);
  return report;
}

Model loadNominalModel(const Mission& mission, std::size_t robot) {
  const RobotSpec& r = mission.robots.at(robot);
  // "nominal": the parameter file beside the URDF (youbot_nominal.json for youbot.urdf).
  try {
    return loadModel(r.urdf, "nominal");
  } catch (const Error& e) {
    throw Error(mission.file.string() + ": /robots/" + r.id +
                "/urdf: expected a robot model the check can load with the nominal parameters beside it; " + e.what());
  }
}

FeasibilityReport checkFeasibility(const Mission& mission, const CheckOptions& options) {
  std::vector<Model> models;
  models.reserve(mission.robots.size());
  for (std::size_t i = 0; i < mission.robots.size(); ++i) models.push_back(loadNominalModel(mission, i));
  std::vector<const Model*> ptrs;
  for (const Model& m : models) ptrs.push_back(&m);
  return checkFeasibility(mission, ptrs, options);
}

void printReport(std::ostream& out, const FeasibilityReport& report) {
  char line[512];
  std::snprintf(line, sizeof line, "%-8s %-6s %8s %7s %7s %8s %-22s %8s %-24s %-10s %s\n", "robot", "state", "t_0[s]",
                "t_d[s]", "d[m]", "v[m/s]", "speed/limit", "a[m/s2]", "torque/limit", "verdict", "reason");
  out << line;
  for (const StateCheck& s : report.states) {
    std::string speed = "-", torque = "-";
    if (s.motion) {
      speed = num(100.0 * s.velocity_ratio, 0) + "% " + s.velocity_limiter;
    }
    if (!s.torque_limiter.empty()) torque = num(100.0 * s.torque_ratio, 0) + "% " + s.torque_limiter + (s.motion ? "" : " (hold)");
    std::snprintf(line, sizeof line, "%-8s %-6s %8.3f %7.3f %7s %8s %-22s %8s %-24s %-10s ", s.robot.c_str(),
                  s.state.c_str(), s.t0, s.t_d, s.motion ? num(s.distance, 3).c_str() : "-",
                  s.motion ? num(s.peak_speed, 3).c_str() : "-", speed.c_str(), s.motion ? num(s.peak_accel, 3).c_str() : "-",
                  torque.c_str(), s.feasible ? "ok" : "INFEASIBLE");
    out << line << s.reason << "\n";
  }
  out << (report.feasible() ? "feasible: every state is within the limits\n" : "infeasible: see the reasons above\n");
}

}  // namespace rhid::mission
