#pragma once
// Ranges shared by every file and option of the system.

namespace rhid {

// Robot ids: world files' "id", missions' "robot_id", launch configs' "robot", robot_agent --robot.
inline constexpr int kMinRobotId = 1;
inline constexpr int kMaxRobotId = 999;

// The longest time, in seconds, any file or option takes (a run, a goal's t_f, a timeout):
// 11.6 days. A longer one is a typo, and at 1 kHz its step count would not fit a long.
inline constexpr double kMaxSeconds = 1e6;
// The shortest positive time (a duration, a timeout): one control step at 1 kHz. A shorter one
// means nothing to the 1 kHz loop (1e-300 s timeouts once passed as valid).
inline constexpr double kMinSeconds = 1e-3;

// The farthest a position in any file may be from the world origin, per coordinate [m]: the
// work cell of a mobile manipulator with a wide margin. Beyond it a goal is a typo (1e308 was
// once simulated, ending in inf errors), and Bullet's precision degrades.
inline constexpr double kMaxDistance = 1e3;
// The smallest positive length (a shape's size, a radius, a tolerance) [m]: a micrometre, far
// below any part of a work cell and far above where Bullet's collision arithmetic breaks down.
inline constexpr double kMinLength = 1e-6;

// The largest magnitude of an angle written in a file (rpy) [rad]: one turn either way.
inline constexpr double kMaxAngle = 6.283185307179586;

// The largest control gain (k1, k2, k3, kp, kd) a file may give: far above any stable gain at
// 1 kHz, below what would overflow a torque.
inline constexpr double kMaxGain = 1e6;

// An acceptance threshold on the orientation error |e_xi| = sin(angle / 2), which is at most 1.
inline constexpr const char* kOrientationThresholdExpected =
    "a threshold > 0 and at most 1 (the orientation error |e_xi| = sin(angle / 2) is at most 1)";

// The latest settle time a scenario's acceptance may ask for, as a fraction of t_f.
inline constexpr double kMaxSettleFraction = 1e3;

// The heaviest loose object of a world file [kg], and its largest friction coefficient.
inline constexpr double kMaxObjectMass = 1e3;
// The lightest body (a robot link, a payload, a loose object) [kg]: 0.1 g. Below it the
// inverse masses the dynamics divide by reach 1e4 and more (1e-300 kg once passed as valid).
inline constexpr double kMinMass = 1e-4;
inline constexpr double kMaxFrictionCoefficient = 10.0;

}  // namespace rhid
