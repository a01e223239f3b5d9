#pragma once
// Torque distribution of the mecanum base, eqs. (79)-(80) and Appendix B (104)-(117).
//
// Conventions (shared by the controller and the simulated plant):
// - Actuator vector tau_a (eq. 79) = [tau_b; tau_m]: four wheel torques in the paper's order
//   FL, FR, BR, BL (as in (80) and Modern Robotics' youBot), then arm joints 1..5.
// - A positive wheel torque turns the wheel positively about its URDF axis (+y of base_link),
//   which rolls it forward (+x of the base) for all four wheels (no mirrored motors here).
// - F_b = [f_x, f_y, n_z] is the planar wrench on the base expressed in the BASE frame
//   (eq. 104: F_b = J_b tau_b). The generalized base coordinates q = [x, y, yaw] are world
//   coordinates, so the generalized base torque is [R(yaw) [f_x; f_y]; n_z].
// - J_b^+ (80), rows FL, FR, BR, BL, columns f_x, f_y, n_z:
//     r/4 [ 1, -1, -1/(l+d) ]   FL
//     r/4 [ 1,  1,  1/(l+d) ]   FR
//     r/4 [ 1, -1,  1/(l+d) ]   BR
//     r/4 [ 1,  1, -1/(l+d) ]   BL
//   J_b = pinv(J_b^+) = (1/r) [[1, 1, 1, 1], [-1, 1, -1, 1], [-(l+d), (l+d), (l+d), -(l+d)]].
//   This is a consistent X-pattern base with 45 deg rollers: all wheels forward push +x; the
//   diagonal pairs (FL, BR) and (FR, BL) share a roller orientation, so they share the sign
//   of f_y; the right wheels (FR, BR) forward and the left ones (FL, BL) backward turn the
//   base counter-clockwise (+yaw). (1, 1, -1, -1) is the internal null space: front and rear
//   pairs working against each other produce no wrench.

#include <Eigen/Core>
#include <cmath>

#include "rhid/model/model.hpp"

namespace rhid {

enum WheelIndex : int { kWheelFL = 0, kWheelFR = 1, kWheelBR = 2, kWheelBL = 3 };

using Mat43 = Eigen::Matrix<double, kNumWheels, 3>;
using Mat34 = Eigen::Matrix<double, 3, kNumWheels>;
using Vec4 = Eigen::Matrix<double, kNumWheels, 1>;

// Names of the actuators in tau_a order (for logs and telemetry).
inline constexpr const char* kActuatorNames[kNumActuators] = {
    "wheel_fl", "wheel_fr", "wheel_br", "wheel_bl", "arm_joint_1", "arm_joint_2", "arm_joint_3", "arm_joint_4", "arm_joint_5"};

// (80) J_b^+: base-frame wrench [f_x, f_y, n_z] -> wheel torques.
Mat43 wheelTorqueMap(const BaseGeometry& base);
// (104) J_b = pinv(J_b^+): wheel torques -> base-frame wrench [f_x, f_y, n_z].
Mat34 baseWrenchMap(const BaseGeometry& base);

// Wheel speeds [rad/s] of a base moving at qd = (x', y', yaw') (world frame) at heading yaw:
// omega = J_b^T [R(yaw)^T (x', y'); yaw'], the dual of (104) (power: tau_w . omega = wrench . twist).
// Jb from baseWrenchMap().
inline Vec4 wheelSpeeds(const Mat34& Jb, double yaw, double xd, double yd, double yawd) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return Jb.transpose() * Eigen::Vector3d(c * xd + s * yd, -s * xd + c * yd, yawd);
}

// (79) tau_a = [J_b^+ [R(yaw)^T tau_xy; tau_yaw]; tau_arm]: generalized torque -> actuators.
VecA distributeTorque(const BaseGeometry& base, double yaw, const VecN& tau);
// Inverse of (79): tau = [R(yaw) J_b tau_b (x, y rows); (J_b tau_b)_z; tau_arm]. Exact left
// inverse of distributeTorque (J_b J_b^+ = I_3); wheel torques in the null space of J_b are lost.
VecN generalizedTorque(const BaseGeometry& base, double yaw, const VecA& tau_a);

// Actuator effort limits in tau_a order (wheel limit from the base, arm limits from the model).
VecA actuatorEffortLimits(const Model& model);

}  // namespace rhid
