#pragma once
// Ranges shared by every file and option of the system.

namespace rhid {

// Robot ids: world files' "id", missions' "robot_id", launch configs' "robot", robot_agent --robot.
inline constexpr int kMinRobotId = 1;
inline constexpr int kMaxRobotId = 999;

// The longest time, in seconds, any file or option takes (a run, a goal's t_f, a timeout):
// 11.6 days. A longer one is a typo, and at 1 kHz its step count would not fit a long.
inline constexpr double kMaxSeconds = 1e6;

}  // namespace rhid
