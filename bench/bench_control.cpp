// One full control step (model terms + every level of the hierarchy + torque distribution)
// for RHID, the PD baseline and the HQP baseline, in one run, in closed loop with the model
// plant so that the states are realistic: the shoulder is inside its joint-limit buffer and an
// obstacle is inside the end effector's shell, so all four levels (joint limits, obstacles,
// orientation, position) and the posture level have rows. Prints median and p99 of the step
// time and the heap allocations per step; then the hierarchy alone, replayed on the RHID run's
// recorded inputs (A, A^-1, b and the levels' rows of every step), each step solved 5 times in
// a row and the fastest kept (warm caches, as in the loop), with the conflict test on and off.
// Besides the default RHID step: the same without the conflict test, and with the paper's
// intermediate value (61)/(69) for partly active rows (rhid-paper-iv: one solve a step), and
// with the joint disturbance observer at 20 1/s (rhid+observer).
//   build/bench/bench_control [steps]

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "counting_allocator.hpp"
#include "model_plant.hpp"
#include "rhid/control/controller_config.hpp"
#include "rhid/control/rhid_controller.hpp"

using namespace rhid;

namespace {

struct Figures {
  double median_us, p99_us, allocations_per_step;
  int levels_with_rows;
};

// One step's hierarchy inputs.
struct HierarchyInput {
  MatN A, Ainv;
  VecN b;
  std::array<LevelRows, kMaxLevels> levels;
  int count = 0;
};

Figures run(const Model& nominal, const Model& truth, const ControllerConfig& cfg, int steps,
            std::vector<HierarchyInput>* record = nullptr) {
  auto controller = makeController(nominal, cfg);
  VecN q0;
  q0 << 0, 0, 0, 2.96706, 2.52, -1.3, 0.85, 2.923426;  // shoulder near its buffer (Exp. 4 start)
  test::ModelPlant plant(truth, q0);
  controller->setPostureReference(q0);
  Obstacle ob;
  ob.shape = ObstacleShape::kSphere;
  ob.size = Vec3(0.05, 0, 0);
  ob.center = Vec3(0.75, 0.12, 0.1);
  controller->setObstacles(&ob, 1);
  EndEffectorGoal goal;
  goal.p = Vec3(0.81, 0.0, 0.04);
  goal.R = Quat(Eigen::AngleAxisd(M_PI / 2 + 0.35, Vec3::UnitY()));
  goal.t_f = 6.0;
  controller->setGoal(goal);
  std::vector<double> times;
  times.reserve(steps);
  long allocations = 0;
  int max_levels = 0;
  for (int k = 0; k < steps; ++k) {
    const double t = 1e-3 * k;
    const long a0 = test::allocationCount();
    const auto t0 = std::chrono::steady_clock::now();
    const ControlOutput& out = controller->step(t, plant.q(), plant.qd(), nullptr);
    const auto t1 = std::chrono::steady_clock::now();
    allocations += test::allocationCount() - a0;
    times.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    if (const auto* r = dynamic_cast<const RhidController*>(controller.get()); r && record) {
      HierarchyInput& in = record->emplace_back();
      in.A = r->data().A;
      in.Ainv = r->inverseInertia();
      in.b = r->data().b;
      in.count = out.num_levels;
      for (int i = 0; i < in.count; ++i) in.levels[i] = r->levelRows()[i];
    }
    int with_rows = 0;
    for (int i = 0; i < out.num_levels; ++i) with_rows += out.levels[i].rows > 0;
    max_levels = std::max(max_levels, with_rows);
    plant.step(out.tau_a);
  }
  std::sort(times.begin(), times.end());
  return {times[times.size() / 2], times[static_cast<std::size_t>(0.99 * (times.size() - 1))],
          static_cast<double>(allocations) / steps, max_levels};
}

// Median over the steps of the fastest of `repeats` back-to-back solves of each step.
double replayMedian(const std::vector<HierarchyInput>& inputs, const RhidControllerConfig& cfg, double conflict,
                    int repeats) {
  Hierarchy h(cfg.rank_threshold, cfg.intermediate_value, conflict);
  std::vector<double> best;
  best.reserve(inputs.size());
  VecN tau;
  for (const HierarchyInput& in : inputs) {
    double fastest = 1e30;
    for (int r = 0; r < repeats; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      h.solve(in.A, in.Ainv, in.b, in.levels.data(), in.count, tau);
      const auto t1 = std::chrono::steady_clock::now();
      fastest = std::min(fastest, std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
    best.push_back(fastest);
  }
  std::sort(best.begin(), best.end());
  return best[best.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const int steps = argc > 1 ? std::atoi(argv[1]) : 6000;
  const std::string urdf = std::string(RHID_SOURCE_DIR) + "/configs/robots/youbot.urdf";
  const Model nominal = loadModel(urdf, "nominal");
  const Model truth = loadModel(urdf, "true");
  ControllerConfig rhid;
  rhid.rhid.position.gains.stc = {8, 4, 30};
  rhid.rhid.orientation.gains.stc = {8, 4, 35};
  rhid.rhid.joint_limits.gains.stc = {1, 0.1, 25};
  ControlPointConfig ee{"ee", "end_effector", Vec3::Zero(), 0.05, {{5, 0.5, 15}, 0, 0}};
  ControlPointConfig base{"base", "base_link", Vec3::Zero(), 0.3, {{3, 0.2, 10}, 0, 0}};
  rhid.rhid.obstacles.points = {ee, base};
  rhid.rhid.obstacles.d_m = 0.05;
  rhid.rhid.obstacles.d_M = 0.25;
  // The same without the hierarchy's conflict test: what the test costs.
  ControllerConfig rhid_no_conflict = rhid;
  rhid_no_conflict.rhid.conflict_threshold = 0.0;
  // The paper's intermediate value (61)/(69) for the partly active rows: one solve a step
  // instead of two (the default, "full", solves again without those rows; hierarchy.hpp).
  ControllerConfig rhid_paper = rhid;
  rhid_paper.rhid.intermediate_value = IntermediateValue::kPaper;
  // The paper's law with the joint disturbance observer (20 1/s, as the observer scenarios).
  ControllerConfig rhid_observer = rhid;
  rhid_observer.rhid.disturbance_observer.gain = 20.0;
  ControllerConfig pd = rhid;
  pd.type = "pd";
  pd.rhid.law = ControlLaw::kPd;
  for (TaskGains* g : {&pd.rhid.position.gains, &pd.rhid.orientation.gains, &pd.rhid.joint_limits.gains,
                       &pd.rhid.obstacles.points[0].gains, &pd.rhid.obstacles.points[1].gains}) {
    g->kp = 25;
    g->kd = 10;
  }
  ControllerConfig hqp;
  hqp.type = "hqp";
  hqp.hqp.kp_position = hqp.hqp.kd_position = 4.0;
  std::printf("one control step, %d closed-loop steps each (model plant, true parameters)\n", steps);
  std::printf("%-16s %12s %12s %18s %8s\n", "law", "median (us)", "p99 (us)", "allocations/step", "levels");
  for (auto [name, cfg, n] : {std::tuple{"rhid", &rhid, steps}, std::tuple{"rhid-no-conflict", &rhid_no_conflict, steps},
                              std::tuple{"rhid-paper-iv", &rhid_paper, steps},
                              std::tuple{"rhid+observer", &rhid_observer, steps},
                              std::tuple{"pd", &pd, steps},
                              std::tuple{"hqp", &hqp, std::max(200, steps / 20)}}) {
    const Figures f = run(nominal, truth, *cfg, n);
    std::printf("%-16s %12.2f %12.2f %18.2f %8d\n", name, f.median_us, f.p99_us, f.allocations_per_step,
                f.levels_with_rows);
  }
  // Recorded in a run of its own: copying the inputs inside the timed run would evict what the
  // next step finds in cache.
  std::vector<HierarchyInput> recorded;
  recorded.reserve(steps);
  run(nominal, truth, rhid, steps, &recorded);
  std::printf("hierarchy alone, the rhid run's %zu steps replayed (fastest of 5 solves each): median %.2f us, "
              "without the conflict test %.2f us\n",
              recorded.size(), replayMedian(recorded, rhid.rhid, rhid.rhid.conflict_threshold, 5),
              replayMedian(recorded, rhid.rhid, 0.0, 5));
  return 0;
}
