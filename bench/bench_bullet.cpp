// Step time of the Bullet plant (rhid::sim::World), dt = 1 ms:
//   - one robot on the floor;
//   - two robots, floor, eight static boxes, one graspable object, at 10, 40 and 50 solver
//     iterations (the world's default is 50);
// each with the solver's warm start (the default) and without it (second argument 0).
// Each iteration sets a joint-space PD + gravity-compensation command per robot (about 1 us of
// model work each, as a controller's torque would arrive) and advances one step. Robots track a
// slow sine so the solver sees moving joints, Coulomb friction rows and rotor gears.
//   build-sim/bench/bench_bullet --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "rhid/model/algorithms.hpp"
#include "rhid/model/base_kinematics.hpp"
#include "rhid/sim/world.hpp"

using namespace rhid;

namespace {

std::string urdf() { return std::string(RHID_SOURCE_DIR) + "/configs/robots/youbot.urdf"; }

VecN candle(double x, double y) {
  VecN q;
  q << x, y, 0.0, 2.9496, 1.1345, -2.5482, 1.7890, 2.9234;
  return q;
}

struct Scene {
  std::unique_ptr<sim::World> world;
  std::vector<int> robots;
  std::vector<VecN> home;
  std::vector<std::unique_ptr<Data>> data;

  Scene(int robots_n, bool obstacles, int iterations, bool warm_start) {
    sim::WorldConfig cfg;
    cfg.solver_iterations = iterations;
    cfg.solver_warm_start = warm_start;
    world = std::make_unique<sim::World>(cfg);
    const RobotParameters params = loadParameters(resolveParameterFile(urdf(), "true"));
    for (int i = 0; i < robots_n; ++i) {
      sim::RobotSpec spec;
      char name[16];
      std::snprintf(name, sizeof name, "r%d", i);
      spec.name = name;
      spec.urdf = urdf();
      spec.parameters = params;
      spec.q0 = candle(0.0, 1.5 * i);
      robots.push_back(world->addRobot(spec));
      home.push_back(spec.q0);
      data.push_back(std::make_unique<Data>(world->plantModel(robots.back())));
    }
    if (obstacles) {
      for (int k = 0; k < 8; ++k) {
        Pose p;
        const double a = 2.0 * M_PI * k / 8.0;
        p.p = Vec3(0.75 + 1.6 * std::cos(a), 0.75 + 1.6 * std::sin(a), 0.3);
        char name[16];
        std::snprintf(name, sizeof name, "box%d", k);
        world->addStaticBox(name, Vec3(0.1, 0.1, 0.3), p);
      }
      sim::ObjectSpec obj;
      obj.name = "block";
      obj.shape = sim::Shape::box(Vec3(0.01, 0.01, 0.02));
      obj.pose.p = Vec3(0.75, 0.75, 0.02);
      world->addObject(obj);
    }
  }

  void step() {
    const double t = world->time();
    for (std::size_t i = 0; i < robots.size(); ++i) {
      const int r = robots[i];
      const Model& model = world->plantModel(r);
      const sim::RobotState s = world->robotState(r);
      VecN ref = home[i];
      ref.tail<5>() += 0.2 * std::sin(2.0 * t) * VecN::Ones().tail<5>();
      ref[0] += 0.1 * std::sin(t);
      VecN kp, kd;
      kp << 600, 600, 300, 100, 100, 60, 20, 10;
      kd << 250, 250, 60, 10, 10, 6, 1, 0.5;
      const VecN tau = computeGeneralizedGravity(model, *data[i], s.q) + kp.cwiseProduct(ref - s.q) - kd.cwiseProduct(s.qd);
      world->setActuatorTorques(r, distributeTorque(model.base, s.q[2], tau));
    }
    world->step();
  }
};

void run(benchmark::State& st, int robots, bool obstacles) {
  Scene scene(robots, obstacles, static_cast<int>(st.range(0)), st.range(1) != 0);
  for (int i = 0; i < 200; ++i) scene.step();  // warm-up: contacts, caches
  for (auto _ : st) scene.step();
  st.counters["realtime_factor"] = benchmark::Counter(1e-3 * static_cast<double>(st.iterations()),
                                                      benchmark::Counter::kIsRate);
}

void BM_Step_OneRobotFloor(benchmark::State& st) { run(st, 1, false); }
void BM_Step_TwoRobotsEightBoxes(benchmark::State& st) { run(st, 2, true); }

}  // namespace

BENCHMARK(BM_Step_OneRobotFloor)
    ->ArgNames({"iterations", "warm"})
    ->Args({50, 1})
    ->Args({50, 0})
    ->Args({40, 1})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Step_TwoRobotsEightBoxes)
    ->ArgNames({"iterations", "warm"})
    ->Args({10, 1})
    ->Args({50, 1})
    ->Args({50, 0})
    ->Args({40, 1})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
