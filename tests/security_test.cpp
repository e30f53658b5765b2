// DDS-Security with real railsan-server and railsan-agent processes (docs/security.md): a PKI made
// by deploy/security/make-pki.sh, participants of the test's own as outsiders and as a robot that
// tries to pass for another, and tampered files refused at start.
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "dds/node.h"
#include "dds/security.h"
#include "process_support.h"
#include "protocol/codec.h"

namespace railsan::test {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

const std::string kProfile =
    "FASTRTPS_DEFAULT_PROFILES_FILE=" + std::string(RAILSAN_SOURCE_DATA_DIR) + "/deploy/fastdds/shm.xml";

// Runs make-pki.sh into `dir` (its own CAs) for agents 0 .. agents-1.
void make_pki(const fs::path& dir, int agents) {
  const std::string cmd = fmt::format("'{}/deploy/security/make-pki.sh' '{}' --agents {} > '{}.log' 2>&1",
                                      RAILSAN_SOURCE_DATA_DIR, dir.string(), agents, dir.string());
  ASSERT_EQ(std::system(cmd.c_str()), 0) << read_file(dir.string() + ".log");
}

// Replaces the first `from` in a file by `to`.
void edit_file(const fs::path& file, const std::string& from, const std::string& to) {
  std::string text = read_file(file);
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from << " not in " << file;
  text.replace(at, from.size(), to);
  std::ofstream(file, std::ios::trunc) << text;
}

class Security : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = std::make_unique<ScratchDir>("railsan_sec");
    dir_ = scratch_->path();
    setenv("FASTRTPS_DEFAULT_PROFILES_FILE", (std::string(RAILSAN_SOURCE_DATA_DIR) + "/deploy/fastdds/shm.xml").c_str(), 1);
    make_pki(dir_ / "pki", 3);
  }
  void TearDown() override { scratch_.reset(); }

  std::string pki() const { return (dir_ / "pki").string(); }
  std::unique_ptr<Process> server(int domain, const std::string& security, std::vector<std::string> extra) {
    std::vector<std::string> argv{bin("railsan-server"), "--domain", std::to_string(domain), "--map", default_map(),
                                  "--out", (dir_ / "run").string(), "--frame-every", "0", "--join-timeout", join_timeout()};
    if (!security.empty()) argv.insert(argv.end(), {"--security", security});
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(argv, dir_ / "server.out", dir_ / "server.log", std::vector<std::string>{kProfile});
  }
  std::unique_ptr<Process> agent(int domain, int id, const std::string& security, std::vector<std::string> extra = {}) {
    std::vector<std::string> argv{bin("railsan-agent"), "--id", std::to_string(id), "--domain", std::to_string(domain)};
    if (!security.empty()) argv.insert(argv.end(), {"--security", security});
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(argv, dir_ / fmt::format("agent{}.out", id), dir_ / fmt::format("agent{}.log", id),
                                     std::vector<std::string>{kProfile});
  }
  nlohmann::json summary() const { return nlohmann::json::parse(read_file(dir_ / "run" / "summary.json")); }

  std::unique_ptr<ScratchDir> scratch_;
  fs::path dir_;
};

// A participant of the test's own on the fleet's domain: it counts the heatmap frames and station
// maps it receives and writes hellos and actions under any agent id, from the partition of
// `as_agent` (what its permissions allow, if it has any).
class Probe {
 public:
  Probe(int domain, const dds::Security& security, std::uint32_t as_agent)
      : node_(domain, "probe", {}, security),
        hello_(node_, dds::agent_partition(as_agent)),
        action_(node_, dds::agent_partition(as_agent)),
        maps_(node_,
              [this](msg::StationMap&& m, const auto&) {
                std::lock_guard<std::mutex> lock(mutex_);
                map_ = m;
              }),
        frames_(node_, [this](msg::HeatmapFrame&&, const auto&) { ++frames_seen_; }) {}

  std::optional<msg::StationMap> map() {
    std::lock_guard<std::mutex> lock(mutex_);
    return map_;
  }
  int frames() const { return frames_seen_.load(); }
  // Its hello writer has matched a reader (the server's, in its partition).
  bool hello_matched() const { return hello_.matched() > 0; }
  // A hello the server accepts if it reaches it from the right partition (the map's run, size and hash).
  void hello(std::uint32_t id, const msg::StationMap& m) {
    msg::AgentHello h;
    h.agent_id(id);
    h.protocol(protocol::kProtocolVersion);
    h.incarnation(7);
    h.policy("probe");
    h.run_id(m.run_id());
    h.map_rows(m.rows());
    h.map_cols(m.cols());
    h.map_hash(m.map_hash());
    h.footprint_radius_cells(-1);
    h.speed_cells(1);
    hello_.write(h);
  }
  void act(std::uint32_t id, std::uint32_t run_id, std::uint32_t episode) {
    for (std::uint32_t step = 0; step < 200; ++step) {
      msg::AgentAction a;
      a.agent_id(id);
      a.run_id(run_id);
      a.episode(episode);
      a.step(step);
      a.action(2);
      action_.write(a);
    }
  }

 private:
  std::mutex mutex_;
  std::optional<msg::StationMap> map_;
  std::atomic<int> frames_seen_{0};
  dds::Node node_;
  dds::Writer<dds::topics::AgentHello> hello_;
  dds::Writer<dds::topics::AgentAction> action_;
  dds::Reader<dds::topics::StationMap> maps_;
  dds::Reader<dds::topics::Heatmap> frames_;
};

// A secured fleet plays; next to it, a participant without certificates and one whose certificate
// comes from another CA see nothing and inject nothing, while a participant with a valid identity
// (agent-2) sees the heatmap (so the probes do work), joins as itself, and cannot join or act as
// another robot.
TEST_F(Security, OutsidersNeitherReadNorInjectAndAnAgentCannotPassForAnother) {
  ShmGuard shm;
  const int domain = test_domain(31);
  make_pki(dir_ / "other-pki", 3);  // a CA the fleet does not trust
  // 50 ms keeps the outsiders' attempts short; scaled, so that slow sanitized agents still make
  // the steps (more than 5% of them without actions fails the run with exit 3).
  const std::string timeout_ms = std::to_string(scaled(std::chrono::milliseconds(50)).count());
  auto s = server(domain, pki(), {"--agents", "2", "--episodes", "3", "--action-timeout-ms", timeout_ms, "--set",
                                  "episode.max_steps=150", "--set", "episode.goal_clean_fraction=1"});
  std::unique_ptr<Process> a0, a1;
  {
    Probe insider(domain, {pki(), "agent-2"}, 2);
    Probe no_certificate(domain, {}, 0);
    Probe other_ca(domain, {(dir_ / "other-pki").string(), "agent-0"}, 0);
    // The robots start once the server has matched the insider's hello writer (the server waits
    // for them): secure discovery and its handshakes can take longer on a loaded host than the
    // 450 steps, and the insider's hellos must reach the server while the run plays.
    ASSERT_TRUE(eventually([&] { return insider.hello_matched(); }, 30s)) << read_file(dir_ / "server.log");
    a0 = agent(domain, 0, pki());
    a1 = agent(domain, 1, pki());
    ASSERT_TRUE(eventually([&] { return insider.map().has_value() && insider.frames() > 0; }, 30s))
        << read_file(dir_ / "server.log");
    const msg::StationMap m = *insider.map();
    // The outsiders try everything an agent does, with the run's real numbers.
    for (Probe* outsider : {&no_certificate, &other_ca}) {
      outsider->hello(0, m);
      outsider->hello(5, m);
      outsider->act(5, m.run_id(), 1);
      outsider->act(5, m.run_id(), 2);
    }
    insider.hello(1, m);           // another robot's id, from agent-2's partition: wrong_partition
    insider.act(0, m.run_id(), 2);  // agent 0's actions in agent-2's partition: refused by its guard
    insider.hello(2, m);           // itself: joins
    ASSERT_TRUE(eventually([&] { return contains(dir_ / "server.log", "agent 2 joined"); }, 20s))
        << read_file(dir_ / "server.log");
    std::this_thread::sleep_for(1s);
    EXPECT_GT(insider.frames(), 0);
    EXPECT_EQ(no_certificate.frames(), 0);
    EXPECT_FALSE(no_certificate.map().has_value());
    EXPECT_EQ(other_ca.frames(), 0);
    EXPECT_FALSE(other_ca.map().has_value());
  }
  ASSERT_TRUE(s->wait_for(90s)) << read_file(dir_ / "server.log");
  EXPECT_EQ(s->status(), 0) << read_file(dir_ / "server.log");
  const std::string log = read_file(dir_ / "server.log");
  EXPECT_EQ(log.find("agent 5 joined"), std::string::npos) << log;
  const auto r = summary()["rejected"];
  // The insider's hello as agent 1, and its 200 actions for agent 0 (those its writer, keeping
  // one sample, sent), each refused in agent 2's readers before it took an instance; nothing of
  // it reached agent 0's or agent 1's.
  EXPECT_GE(r["wrong_partition"], 2);
  EXPECT_LE(r["wrong_partition"], 201);
  EXPECT_EQ(r["not_owner"], 0);
  EXPECT_EQ(r["duplicate_agent"], 0);           // no outsider's hello as agent 0 arrived
  EXPECT_EQ(r["unknown_agent"], 0);             // nor an outsider's action as agent 5
  for (auto* a : {a0.get(), a1.get()}) {
    ASSERT_TRUE(a->wait_for(15s));
    EXPECT_EQ(a->status(), 0);
  }
}

// The control for the test above: the same fleet without security, and the same participant
// without certificates reads the heatmap and joins as any robot it likes.
TEST_F(Security, WithoutSecurityTheSameOutsiderReadsAndJoins) {
  ShmGuard shm;
  const int domain = test_domain(34);
  auto s = server(domain, "", {"--agents", "1", "--episodes", "2", "--action-timeout-ms", "50", "--set",
                               "episode.max_steps=150", "--set", "episode.goal_clean_fraction=1"});
  std::unique_ptr<Process> a0;
  {
    Probe outsider(domain, {}, 5);
    // The robot starts once the server has matched the outsider's hello writer (the server waits
    // for it): the 300 steps last well under a second, and CI saw the run end before the server
    // had discovered that writer.
    ASSERT_TRUE(eventually([&] { return outsider.hello_matched(); }, 30s)) << read_file(dir_ / "server.log");
    a0 = agent(domain, 0, "");
    ASSERT_TRUE(eventually([&] { return outsider.map().has_value() && outsider.frames() > 0; }, 30s))
        << read_file(dir_ / "server.log");
    outsider.hello(5, *outsider.map());
    EXPECT_TRUE(eventually([&] { return contains(dir_ / "server.log", "agent 5 joined"); }, 20s))
        << read_file(dir_ / "server.log");
  }
  ASSERT_TRUE(s->wait_for(90s)) << read_file(dir_ / "server.log");
  EXPECT_EQ(s->status(), 0);
  ASSERT_TRUE(a0->wait_for(15s));
}

// Agent 0's certificate and permissions cannot write in agent 1's partition: a robot started as
// agent 1 with that identity stops at start and says why; in-process, the same identity may write
// its own actions but neither another robot's nor anything only the server writes.
TEST_F(Security, AnAgentsPermissionsAllowOnlyItsOwnPartitionAndTopics) {
  ShmGuard shm;
  const int domain = test_domain(32);
  auto impostor = agent(domain, 1, pki(), {"--identity", "agent-0"});
  ASSERT_TRUE(impostor->wait_for(20s));
  EXPECT_EQ(impostor->status(), 1);
  EXPECT_TRUE(contains(dir_ / "agent1.log",
                       "cannot create a DDS writer for railsan/agent_hello in partition agent/1: the permissions of "
                       "identity agent-0"))
      << read_file(dir_ / "agent1.log");

  dds::Node node(domain, "agent-0-probe", {}, dds::Security{pki(), "agent-0"});
  EXPECT_NO_THROW(dds::Writer<dds::topics::AgentAction>(node, dds::agent_partition(0)));
  EXPECT_THROW(dds::Writer<dds::topics::AgentAction>(node, dds::agent_partition(1)), std::runtime_error);
  EXPECT_THROW(dds::Writer<dds::topics::AgentAction>{node}, std::runtime_error);
  EXPECT_THROW(dds::Writer<dds::topics::Heatmap>{node}, std::runtime_error);
  EXPECT_THROW(dds::Writer<dds::topics::StationMap>{node}, std::runtime_error);
  EXPECT_THROW(dds::Writer<dds::topics::AgentResult>(node, dds::agent_partition(0)), std::runtime_error);
  // ... nor read another robot's results.
  EXPECT_THROW(dds::Reader<dds::topics::AgentResult>(node, [](msg::AgentResult&&, const auto&) {},
                                             dds::agent_partition(1)),
               std::runtime_error);
}

// A file edited after signing, a key that is not the certificate's, a permissions file of another
// CA, a missing identity: each process refuses to start and names the file.
TEST_F(Security, BrokenOrTamperedFilesAreRefusedAtStartWithTheFileNamed) {
  ShmGuard shm;
  const int domain = test_domain(33);
  make_pki(dir_ / "other-pki", 1);
  struct Case {
    std::string what;
    std::function<void(const fs::path&)> damage;
    std::string expected;
  };
  const std::vector<Case> cases{
      {"permissions widened after signing",
       [](const fs::path& p) { edit_file(p / "agent-0" / "permissions.p7s", "<partition>agent/0</partition>", "<partition>agent/*</partition>"); },
       "agent-0/permissions.p7s: its signature does not verify"},
      {"governance relaxed after signing",
       [](const fs::path& p) {
         edit_file(p / "governance.p7s", "<allow_unauthenticated_participants>false", "<allow_unauthenticated_participants>true");
       },
       "governance.p7s: its signature does not verify"},
      {"another identity's key",
       [](const fs::path& p) { fs::copy_file(p / "agent-1" / "key.pem", p / "agent-0" / "key.pem", fs::copy_options::overwrite_existing); },
       "agent-0/key.pem: not the key of"},
      {"permissions signed by another CA",
       [this](const fs::path& p) {
         fs::copy_file(dir_ / "other-pki" / "agent-0" / "permissions.p7s", p / "agent-0" / "permissions.p7s",
                       fs::copy_options::overwrite_existing);
       },
       "agent-0/permissions.p7s: its signature does not verify against"},
      {"a certificate of another CA",
       [this](const fs::path& p) {
         fs::copy_file(dir_ / "other-pki" / "agent-0" / "cert.pem", p / "agent-0" / "cert.pem", fs::copy_options::overwrite_existing);
       },
       "agent-0/cert.pem: not a valid certificate of"},
      {"a truncated certificate",
       [](const fs::path& p) { fs::resize_file(p / "agent-0" / "cert.pem", 100); },
       "agent-0/cert.pem: not a PEM certificate"},
      {"no identity for this robot",
       [](const fs::path& p) { fs::remove_all(p / "agent-0"); },
       "has no identity 'agent-0'"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const fs::path copy = dir_ / "damaged";
    fs::remove_all(copy);
    fs::copy(dir_ / "pki", copy, fs::copy_options::recursive);
    c.damage(copy);
    auto a = agent(domain, 0, copy.string());
    ASSERT_TRUE(a->wait_for(20s));
    EXPECT_EQ(a->status(), 1);
    EXPECT_TRUE(contains(dir_ / "agent0.log", c.expected)) << read_file(dir_ / "agent0.log");
  }
  // The server checks its own files the same way.
  edit_file(dir_ / "pki" / "server" / "permissions.p7s", "<topic>railsan/heatmap</topic>", "<topic>railsan/*</topic>");
  auto s = server(domain, pki(), {"--agents", "1", "--episodes", "1"});
  ASSERT_TRUE(s->wait_for(20s));
  EXPECT_EQ(s->status(), 1);
  EXPECT_TRUE(contains(dir_ / "server.log", "server/permissions.p7s: its signature does not verify"))
      << read_file(dir_ / "server.log");
}

}  // namespace
}  // namespace railsan::test
