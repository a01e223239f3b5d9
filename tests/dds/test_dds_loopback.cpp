// The shipped default keeps every packet on this host: UDP on 127.0.0.1, no multicast, no
// shared memory. Checked on the sockets the processes really hold (`ss -uanp`) and on their
// memory maps and file descriptors, for the probe (a child) and for this process.
//
// Cyclone DDS 0.10.2 binds its unicast *receive* sockets to INADDR_ANY whatever the
// configuration (ddsi_udp.c creates DDSI_TRAN_QOS_RECV_UC sockets with bind_to_any); it sends
// only through its transmit socket, which the loopback config binds to 127.0.0.1, so the
// kernel cannot send from it to another host. The test holds Cyclone to exactly that: the
// only 0.0.0.0 sockets are this domain's unicast RTPS ports.

#include <gtest/gtest.h>

#include <dirent.h>

#include <array>
#include <cstdio>
#include <set>
#include <sstream>

#include "dds_test_support.hpp"
#include "rhid/launch/process.hpp"

using namespace rhid;
using namespace rhid::dds;
using namespace rhid::test;

namespace {

struct Socket {
  std::string address;
  int port;
  std::string line;
};

// UDP sockets of a process according to `ss -uanp`.
std::vector<Socket> udpSockets(pid_t pid) {
  std::vector<Socket> out;
  FILE* p = popen("ss -uanp 2>/dev/null", "r");
  if (!p) return out;
  std::array<char, 1024> buf{};
  const std::string tag = "pid=" + std::to_string(pid) + ",";
  while (std::fgets(buf.data(), buf.size(), p)) {
    const std::string line = buf.data();
    if (line.find(tag) == std::string::npos) continue;
    std::istringstream in(line);
    std::string state, recvq, sendq, local;
    in >> state >> recvq >> sendq >> local;
    const auto colon = local.rfind(':');
    if (colon == std::string::npos) continue;
    out.push_back({local.substr(0, colon), std::stoi(local.substr(colon + 1)), line});
  }
  pclose(p);
  return out;
}

// Files under /dev/shm the process maps or holds open (the shared-memory transports use them).
std::vector<std::string> sharedMemoryUse(pid_t pid) {
  std::vector<std::string> out;
  const auto maps = rhid::launch::readProcFile("/proc/" + std::to_string(pid) + "/maps");
  if (!maps) {
    ADD_FAILURE() << "cannot read the memory map of pid " << pid;
    return out;
  }
  std::istringstream lines(*maps);
  for (std::string line; std::getline(lines, line);)
    if (line.find("/dev/shm") != std::string::npos) out.push_back(line);
  const std::string fd_dir = "/proc/" + std::to_string(pid) + "/fd";
  if (DIR* d = opendir(fd_dir.c_str())) {
    while (dirent* e = readdir(d)) {
      std::array<char, 512> target{};
      const std::string link = fd_dir + "/" + e->d_name;
      const ssize_t n = readlink(link.c_str(), target.data(), target.size() - 1);
      if (n > 0 && std::string(target.data(), static_cast<std::size_t>(n)).find("/dev/shm") != std::string::npos)
        out.push_back(target.data());
    }
    closedir(d);
  }
  return out;
}

// RTPS ports of a domain: 7400 + 250 d (+1 user multicast) and unicast 7410/7411 + 2 i.
std::set<int> unicastPorts(int domain) {
  std::set<int> ports;
  for (int i = 0; i <= 20; ++i) {
    ports.insert(7400 + 250 * domain + 10 + 2 * i);
    ports.insert(7400 + 250 * domain + 11 + 2 * i);
  }
  return ports;
}

void expectLoopbackOnly(pid_t pid, Vendor vendor, int domain, const std::string& who) {
  const auto sockets = udpSockets(pid);
  ASSERT_FALSE(sockets.empty()) << who << ": no UDP socket found for pid " << pid << " (is `ss` installed?)";
  const std::set<int> unicast = unicastPorts(domain);
  int loopback = 0;
  for (const Socket& s : sockets) {
    EXPECT_NE(s.port, 7400 + 250 * domain) << who << " listens on the multicast discovery port: " << s.line;
    EXPECT_NE(s.port, 7401 + 250 * domain) << who << " listens on the multicast user-data port: " << s.line;
    if (s.address == "127.0.0.1") {
      ++loopback;
      continue;
    }
    if (vendor == Vendor::Cyclone && s.address == "0.0.0.0" && unicast.count(s.port)) continue;
    ADD_FAILURE() << who << " has a socket off loopback: " << s.line;
  }
  EXPECT_GE(loopback, 1) << who << ": no socket bound to 127.0.0.1 (the transmit socket)";
  const auto shm = sharedMemoryUse(pid);
  EXPECT_TRUE(shm.empty()) << who << " uses shared memory: " << shm.front();
}

class LoopbackOnly : public ::testing::TestWithParam<Vendor> {};

TEST_P(LoopbackOnly, EverySocketIsOnLoopbackAndNoSharedMemory) {
  const Vendor vendor = GetParam();
  const int domain = domains::kSockets + (vendor == Vendor::Cyclone ? 0 : 1);
  ChildProcess pub(probe({"pub", "JointState,TargetFrame", "--dds", std::string(vendorName(vendor)), "--domain",
                          std::to_string(domain), "--count", "0", "--rate", "100", "--quiet"}));
  // Talk to it, so discovery and data sockets are all in use when we look.
  Signal data;
  Participant p(vendor, domain);
  Reader<msg::JointState> joints = p.createReader<msg::JointState>();
  Reader<msg::TargetFrame> targets = p.createReader<msg::TargetFrame>();
  joints.onDataAvailable([&] { data.notify(); });
  targets.onDataAvailable([&] { data.notify(); });
  std::vector<msg::JointState> j;
  std::vector<msg::TargetFrame> t;
  ASSERT_TRUE(data.waitFor(
      [&] {
        joints.take(j);
        targets.take(t);
        return !j.empty() && !t.empty();
      },
      15s))
      << pub.diagnostics();
  expectLoopbackOnly(pub.pid(), vendor, domain, "rhid_dds_probe (" + std::string(vendorName(vendor)) + ")");
  expectLoopbackOnly(getpid(), vendor, domain, "the test process (" + std::string(vendorName(vendor)) + ")");
}

INSTANTIATE_TEST_SUITE_P(BothVendors, LoopbackOnly, ::testing::Values(Vendor::Cyclone, Vendor::Fast),
                         [](const ::testing::TestParamInfo<Vendor>& i) {
                           return i.param == Vendor::Cyclone ? std::string("Cyclone") : std::string("Fast");
                         });

}  // namespace
