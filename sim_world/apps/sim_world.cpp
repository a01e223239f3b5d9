// sim_world: the Bullet world of the RHID system.
//   sim_world --scenario FILE --out DIR     one closed-loop scenario in this process (no DDS)
//             [--disturbance-observer K]    ... with the joint disturbance observer at K 1/s
//   sim_world --config WORLD.json ...        the world of a distributed run, on DDS

#include <iostream>
#include <limits>

#include "rhid/common/error.hpp"
#include "rhid/dds/participant.hpp"
#include "rhid/sim/dds_sim.hpp"
#include "rhid/sim/scenario.hpp"

int main(int argc, char** argv) {
  CLI::App app{"sim_world: the Bullet world of the RHID system.\n"
               "  sim_world --scenario FILE --out DIR [--disturbance-observer K]\n"
               "                                        run one closed-loop scenario in this process (no DDS)\n"
               "  sim_world --config WORLD.json [--domain N --dds cyclone|fast --clock lockstep|real_time\n"
               "            --duration S --out DIR --ready-fd FD]   simulate the world of a distributed run"};
  rhid::sim::DdsSimOptions dds;
  std::string scenario_file;
  CLI::Option* scenario = app.add_option("--scenario", scenario_file, "scenario file (JSON): single-process mode");
  double observer_gain = 0.0;
  CLI::Option* observer =
      app.add_option("--disturbance-observer", observer_gain,
                     "run the scenario's controller with the joint disturbance observer at this bandwidth (1/s); "
                     "the scenario must not set one itself")
          ->needs(scenario);
  CLI::Option* config = rhid::process::addCommonOptions(app, dds.common, false);
  app.add_option("--clock", dds.clock, "lockstep or real_time")->check(CLI::IsMember({"lockstep", "real_time"}))->capture_default_str();
  CLI::Option* clock = app.get_option("--clock");
  CLI::Option* duration = app.add_option("--duration", dds.duration_s, "simulated seconds")
                              ->check(rhid::process::positiveSeconds())
                              ->capture_default_str();
  CLI::Option* seed = app.add_option("--seed", dds.seed, "mocap noise seed (default: the world file's)")
                          ->check(CLI::Range(0L, static_cast<long>(std::numeric_limits<int>::max())));
  // A scenario file says all of these itself: an option beside it would be ignored.
  for (CLI::Option* o : {config, clock, duration, seed, app.get_option("--domain"), app.get_option("--dds"),
                         app.get_option("--dds-config"), app.get_option("--ready-fd")})
    scenario->excludes(o);
  if (const int rc = rhid::process::parse(app, argc, argv, "sim_world"); rc >= 0) return rc;
  try {
    if (!scenario_file.empty()) {
      rhid::sim::Scenario s = rhid::sim::loadScenario(scenario_file);
      if (observer->count() > 0) rhid::sim::setDisturbanceObserver(s, observer_gain);
      const rhid::sim::ScenarioResult r = rhid::sim::runScenario(s, dds.common.out);
      std::cout << rhid::sim::summaryLine(r) << std::endl;
      return r.passed ? 0 : 1;
    }
    if (dds.common.config.empty()) {
      std::cerr << "sim_world: give --scenario FILE or --config WORLD.json (see --help)\n";
      return 2;
    }
    return rhid::sim::runDdsSim(dds);
  } catch (const rhid::Error& e) {
    std::cerr << "sim_world: " << e.what() << "\n";
    return 2;
  } catch (const rhid::dds::Error& e) {
    std::cerr << "sim_world: DDS: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "sim_world: internal error: " << e.what() << "\n";
    return 2;
  }
}
