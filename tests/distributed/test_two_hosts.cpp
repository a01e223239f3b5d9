// Two hosts, as two network namespaces this test creates (and removes): host 1 (192.168.77.1)
// runs sim_world and the hub, host 2 (192.168.77.2) the agent, joined by a veth pair and
// nothing else, each process with the shipped two-host DDS config of its host
// (configs/dds/two-hosts/). The distributed Exp. 1 passes across them in lockstep with every
// vendor pairing, with the same acceptance as on one host (<= 5 mm, <= 0.01 at t_f). A config
// made for the other host is refused at start by both vendors, naming the file.
// Needs root and iproute2 (`ip netns`); skipped, saying why, without them.

#include <unistd.h>

#include <fstream>
#include <regex>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process_harness.hpp"
#include "read_files.hpp"
#include "run_command.hpp"

namespace rhid::test {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
namespace fs = std::filesystem;

const fs::path kSource = RHID_SOURCE_DIR;
const fs::path kExp1 = kSource / "configs/distributed/exp1";
const fs::path kHostConfigs = kSource / "configs/dds/two-hosts";

std::string ipTool() {
  for (const char* p : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"})
    if (::access(p, X_OK) == 0) return p;
  return {};
}

std::string hostConfig(const std::string& vendor, int host) {
  return (kHostConfigs / ((vendor == "fast" ? "fastdds-host" : "cyclone-host") + std::to_string(host) + ".xml"))
      .string();
}

// Two namespaces rhid-<pid>-h1 / -h2 and a veth pair between them, the addresses of the shipped
// two-host configs. Namespaces a killed earlier run of this test left behind are removed first.
class TwoHosts {
 public:
  TwoHosts() {
    ip_ = ipTool();
    if (ip_.empty()) {
      why_not_ = "no ip command (iproute2)";
      return;
    }
    if (::geteuid() != 0) {
      why_not_ = "network namespaces need root";
      return;
    }
    removeStale();
    const std::string pid = std::to_string(::getpid());
    ns_[0] = "rhid-" + pid + "-h1";
    ns_[1] = "rhid-" + pid + "-h2";
    const std::string veth_a = "rh" + pid + "a", veth_b = "rh" + pid + "b";
    const std::string steps[] = {
        ip_ + " netns add " + ns_[0],
        ip_ + " netns add " + ns_[1],
        ip_ + " link add " + veth_a + " type veth peer name " + veth_b,
        ip_ + " link set " + veth_a + " netns " + ns_[0],
        ip_ + " link set " + veth_b + " netns " + ns_[1],
        ip_ + " -n " + ns_[0] + " addr add 192.168.77.1/24 dev " + veth_a,
        ip_ + " -n " + ns_[1] + " addr add 192.168.77.2/24 dev " + veth_b,
        ip_ + " -n " + ns_[0] + " link set " + veth_a + " up",
        ip_ + " -n " + ns_[1] + " link set " + veth_b + " up",
        ip_ + " -n " + ns_[0] + " link set lo up",
        ip_ + " -n " + ns_[1] + " link set lo up",
    };
    for (const std::string& s : steps) {
      const CommandResult r = runCommand(s);
      if (r.status != 0) {
        // A machine (a container) that does not let even root make namespaces: skipped, saying
        // so. Any other failure is the test's.
        const bool refused = r.out.find("Operation not permitted") != std::string::npos ||
                             r.out.find("Permission denied") != std::string::npos;
        (refused && &s == &steps[0] ? why_not_ : error_) =
            "\"" + s + "\" failed (" + std::to_string(r.status) + "): " + r.out;
        return;
      }
    }
  }
  ~TwoHosts() {
    for (const std::string& n : ns_)
      if (!n.empty()) runCommand(ip_ + " netns delete " + n);  // takes its end of the veth pair along
  }
  const std::string& whyNot() const { return why_not_; }
  const std::string& error() const { return error_; }
  // argv that runs `argv` on host 1 or 2.
  std::vector<std::string> on(int host, std::vector<std::string> argv) const {
    std::vector<std::string> v{ip_, "netns", "exec", ns_[host - 1]};
    v.insert(v.end(), argv.begin(), argv.end());
    return v;
  }
  std::vector<std::string> namespaces() const {
    const CommandResult r = runCommand(ip_ + " netns list");
    std::vector<std::string> out;
    std::istringstream in(r.out);
    for (std::string line; std::getline(in, line);) out.push_back(line.substr(0, line.find(' ')));
    return out;
  }

 private:
  void removeStale() {
    static const std::regex ours("rhid-([0-9]+)-h[12]");
    for (const std::string& n : namespaces()) {
      std::smatch m;
      if (std::regex_match(n, m, ours) && !fs::exists("/proc/" + m[1].str())) runCommand(ip_ + " netns delete " + n);
    }
  }
  std::string ip_, why_not_, error_;
  std::array<std::string, 2> ns_;
};

struct Pairing {
  const char* name;
  const char* sim_hub;
  const char* agent;
};
void PrintTo(const Pairing& p, std::ostream* os) { *os << "host 1 on " << p.sim_hub << ", host 2 on " << p.agent; }

class AcrossTwoHosts : public ::testing::TestWithParam<Pairing> {};

TEST_P(AcrossTwoHosts, DistributedExp1ReachesTheGoalAtTf) {
  TwoHosts hosts;
  if (!hosts.whyNot().empty()) GTEST_SKIP() << hosts.whyNot();
  ASSERT_TRUE(hosts.error().empty()) << hosts.error();
  const Pairing pr = GetParam();
  ProcessHarness h;
  const fs::path dir = h.dir() / pr.name, out = dir / "out";
  fs::create_directories(out);
  json agent_cfg = readJsonOrNull(kExp1 / "agent_robot1.json");
  for (const char* k : {"urdf", "parameters"})
    agent_cfg["robot"][k] = (kExp1 / agent_cfg["robot"][k].get<std::string>()).string();
  json hub_cfg = readJsonOrNull(kExp1 / "hub.json");
  hub_cfg["world"] = (kExp1 / "world.json").string();
  std::ofstream(dir / "agent.json") << agent_cfg.dump(2);
  std::ofstream(dir / "hub.json") << hub_cfg.dump(2);
  const std::string domain = std::to_string(h.domain());
  const auto common = [&](const std::string& vendor, int host) {
    return std::vector<std::string>{"--domain", domain, "--dds", vendor, "--dds-config", hostConfig(vendor, host),
                                    "--out", out.string()};
  };
  const auto cat = [](std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };
  Process& sim = h.start({"sim_world", hosts.on(1, cat({SIM_WORLD_EXE, "--config", (kExp1 / "world.json").string(),
                                                        "--clock", "lockstep", "--duration", "7"},
                                                       common(pr.sim_hub, 1)))});
  Process& hub = h.start({"hub", hosts.on(1, cat({HUB_EXE, "--config", (dir / "hub.json").string()}, common(pr.sim_hub, 1)))});
  Process& agent = h.start({"robot_agent", hosts.on(2, cat({ROBOT_AGENT_EXE, "--robot", "1", "--config",
                                                            (dir / "agent.json").string()},
                                                           common(pr.agent, 2)))});
  for (Process* p : {&sim, &hub, &agent}) {
    const auto e = p->waitExit(300s);
    ASSERT_TRUE(e.has_value()) << p->diagnostics();
    EXPECT_TRUE(e->exited && e->code == 0) << p->diagnostics();
  }
  const json r = readJsonOrNull(out / "robot_agent_1.result.json");
  ASSERT_TRUE(r.is_object()) << agent.diagnostics();
  const double ep = r["final_position_error_m"], eo = r["final_orientation_error"];
  std::printf("[ %s ] across two hosts: |e_p(t_f)| %.2e m, |e_xi(t_f)| %.2e\n", pr.name, ep, eo);
  EXPECT_TRUE(r["passed"].get<bool>()) << r.dump(2);
  EXPECT_LE(ep, 0.005);
  EXPECT_LE(eo, 0.01);
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

INSTANTIATE_TEST_SUITE_P(AllVendorPairings, AcrossTwoHosts,
                         ::testing::Values(Pairing{"cyclone", "cyclone", "cyclone"}, Pairing{"fast", "fast", "fast"},
                                           Pairing{"fast_to_cyclone", "fast", "cyclone"},
                                           Pairing{"cyclone_to_fast", "cyclone", "fast"}),
                         [](const ::testing::TestParamInfo<Pairing>& i) { return std::string(i.param.name); });

// Host 1's config on host 2: Cyclone refuses an interface the host lacks; Fast DDS 2.9 only
// logs it and makes a participant that cannot talk, so the DDS layer refuses it for it.
TEST(TwoHostConfigs, AnotherHostsConfigIsRefusedNamingTheFile) {
  TwoHosts hosts;
  if (!hosts.whyNot().empty()) GTEST_SKIP() << hosts.whyNot();
  ASSERT_TRUE(hosts.error().empty()) << hosts.error();
  ProcessHarness h;
  json agent_cfg = readJsonOrNull(kExp1 / "agent_robot1.json");
  for (const char* k : {"urdf", "parameters"})
    agent_cfg["robot"][k] = (kExp1 / agent_cfg["robot"][k].get<std::string>()).string();
  std::ofstream(h.dir() / "agent.json") << agent_cfg.dump(2);
  for (const std::string vendor : {"cyclone", "fast"}) {
    Process& agent = h.start({"robot_agent_" + vendor,
                              hosts.on(2, {ROBOT_AGENT_EXE, "--robot", "1", "--config", (h.dir() / "agent.json").string(),
                                           "--domain", std::to_string(h.domain()), "--dds", vendor, "--dds-config",
                                           hostConfig(vendor, 1), "--out", h.dir().string()})});
    const auto e = agent.waitExit(60s);
    ASSERT_TRUE(e.has_value()) << agent.diagnostics();
    EXPECT_TRUE(e->exited && e->code == 2) << agent.diagnostics();
    EXPECT_NE(agent.stderrText().find(hostConfig(vendor, 1)), std::string::npos) << agent.diagnostics();
    if (vendor == "fast") {
      EXPECT_NE(agent.stderrText().find("192.168.77.1 is not an address of this host (it has 127.0.0.1, 192.168.77.2)"),
                std::string::npos)
          << agent.diagnostics();
    }
  }
}

// Nothing of the namespaces outlives the test that made them.
TEST(TwoHostConfigs, TheTestsNamespacesAreRemoved) {
  std::string h1;
  {
    TwoHosts hosts;
    if (!hosts.whyNot().empty()) GTEST_SKIP() << hosts.whyNot();
    ASSERT_TRUE(hosts.error().empty()) << hosts.error();
    const auto names = hosts.namespaces();
    h1 = "rhid-" + std::to_string(::getpid()) + "-h1";
    ASSERT_NE(std::find(names.begin(), names.end(), h1), names.end());
  }
  const CommandResult r = runCommand(ipTool() + " netns list");
  EXPECT_EQ(r.out.find(h1), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("rhid-" + std::to_string(::getpid()) + "-h2"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace rhid::test
