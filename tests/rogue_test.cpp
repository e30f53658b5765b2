// The rogue suite: a hostile participant (tests/rogue/rogue.cpp, built only from idl/ and Fast
// DDS's own API) against a real railsan-server and real railsan-agent processes. Every case
// asserts that the run's results equal a clean run's for the same seed, or that the run fails
// loudly. RAILSAN_ROGUE_FULL=1 runs the larger set (tests/rogue/run.sh).
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process_support.h"

namespace railsan::test {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

const std::string kProfile = "FASTRTPS_DEFAULT_PROFILES_FILE=" + std::string(RAILSAN_SOURCE_DATA_DIR) + "/deploy/fastdds/shm.xml";

bool full_set() {
  const char* v = std::getenv("RAILSAN_ROGUE_FULL");
  return v && std::string(v) == "1";
}

struct Attack {
  std::string name;
  std::vector<std::string> args;  // railsan-rogue's
  // Where the refusals show: the server's summary, an agent's log (results go to agents), or
  // nowhere (samples in a partition nobody of the run reads never arrive).
  enum class Counted { kByServer, kByAgent0, kNowhere } counted = Counted::kByServer;
};

class Rogue : public ::testing::Test {
 protected:
  // FASTRTPS_DEFAULT_PROFILES_FILE=… for the one-host profile with a participant lease of 60 s.
  std::string long_lease_profile() const {
    std::string xml = read_file(std::string(RAILSAN_SOURCE_DATA_DIR) + "/deploy/fastdds/shm.xml");
    const std::string lease = "<leaseDuration><sec>1</sec><nanosec>500000000</nanosec></leaseDuration>";
    const auto at = xml.find(lease);
    if (at == std::string::npos) throw std::runtime_error("deploy/fastdds/shm.xml no longer has a 1.5 s lease");
    xml.replace(at, lease.size(), "<leaseDuration><sec>60</sec></leaseDuration>");
    const fs::path file = dir_ / "long_lease.xml";
    std::ofstream(file) << xml;
    return "FASTRTPS_DEFAULT_PROFILES_FILE=" + file.string();
  }

  void SetUp() override {
    scratch_ = std::make_unique<ScratchDir>("railsan_rogue");
    dir_ = scratch_->path();
  }

  std::unique_ptr<Process> server(int domain, const fs::path& out, std::vector<std::string> extra = {},
                                  const std::string& profile = kProfile) {
    // The defaults, unless `extra` gives the option (CLI11 refuses an option given twice).
    std::vector<std::pair<std::string, std::string>> defaults{
        {"--frame-every", "0"}, {"--agents", "2"}, {"--episodes", "2"}, {"--seed", "7"},
        {"--set", "episode.max_steps=40"}, {"--action-timeout-ms", "2000"}, {"--join-timeout", "40"}};
    std::vector<std::string> argv{bin("railsan-server"), "--domain", std::to_string(domain), "--map", default_map(),
                                  "--out", out.string()};
    for (const auto& [option, value] : defaults) {
      if (std::find(extra.begin(), extra.end(), option) == extra.end()) argv.insert(argv.end(), {option, value});
    }
    argv.insert(argv.end(), extra.begin(), extra.end());
    if (!pki_.empty()) argv.insert(argv.end(), {"--security", pki_});
    return std::make_unique<Process>(argv, out.string() + ".out", out.string() + ".log", std::vector<std::string>{profile});
  }
  std::unique_ptr<Process> agent(int domain, int id, const fs::path& out, std::vector<std::string> extra = {},
                                 const std::string& profile = kProfile) {
    std::vector<std::string> argv{bin("railsan-agent"), "--id", std::to_string(id), "--domain", std::to_string(domain),
                                  "--policy", "greedy"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    if (!pki_.empty()) argv.insert(argv.end(), {"--security", pki_});
    return std::make_unique<Process>(argv, fmt::format("{}.agent{}.out", out.string(), id),
                                     fmt::format("{}.agent{}.log", out.string(), id), std::vector<std::string>{profile});
  }
  std::unique_ptr<Process> rogue(int domain, const std::string& name, std::vector<std::string> args) {
    std::vector<std::string> argv{bin("railsan-rogue"), "--domain", std::to_string(domain)};
    argv.insert(argv.end(), args.begin(), args.end());
    return std::make_unique<Process>(argv, dir_ / (name + ".rogue.out"), dir_ / (name + ".rogue.log"),
                                     std::vector<std::string>{kProfile});
  }

  // A run of two greedy agents; with `attack`, the rogue writes once the map is out and before
  // the agents start, and stays up (its instances alive) through the run.
  struct Outcome {
    int status = -1;
    std::string episodes;
    nlohmann::json summary;
    std::string log;
  };
  Outcome run(const std::string& name, const std::optional<Attack>& attack, std::vector<std::string> server_extra = {}) {
    if (!fs::exists(bin("railsan-rogue"))) ADD_FAILURE() << bin("railsan-rogue") << " is not built";
    const int domain = test_domain(static_cast<int>(std::hash<std::string>{}(name) % 50));
    const fs::path out = dir_ / name;
    // The agents start only once the rogue has written (3000 secured samples can take a minute on
    // a loaded host): the server waits for them long enough.
    if (attack && std::find(server_extra.begin(), server_extra.end(), "--join-timeout") == server_extra.end()) {
      server_extra.insert(server_extra.end(), {"--join-timeout", "180"});
    }
    auto s = server(domain, out, server_extra);
    std::unique_ptr<Process> r;
    if (attack) {
      std::vector<std::string> args = attack->args;
      args.insert(args.end(), {"--hold", "60"});
      r = rogue(domain, name, args);
      // The rogue has written everything when it prints its line. Fast DDS 2.9.1 itself can abort
      // the rogue mid-flood (an assertion in add_statistics_submessage, seen once on a loaded
      // host); the attack then still reached the server, which each test checks by the server's
      // rejection counts, so that is said here but is not the server's failure.
      const fs::path said = dir_ / (name + ".rogue.out");
      EXPECT_TRUE(eventually([&] { return contains(said, "written") || r->wait_for(0ms); }, 120s))
          << "the rogue neither wrote everything nor ended: " << read_file(dir_ / (name + ".rogue.log"));
      if (!contains(said, "written")) {
        std::cerr << name << ": the rogue ended (status " << r->status() << ") before writing everything: "
                  << read_file(dir_ / (name + ".rogue.log")) << "\n";
      }
    }
    auto a0 = agent(domain, 0, out), a1 = agent(domain, 1, out);
    Outcome o;
    EXPECT_TRUE(s->wait_for(200s)) << name << ": the server did not finish";
    o.status = s->status();
    o.log = read_file(out.string() + ".log");
    o.episodes = read_file(out / "episodes.csv");
    const std::string summary = read_file(out / "summary.json");
    if (!summary.empty()) o.summary = nlohmann::json::parse(summary);
    for (auto* a : {a0.get(), a1.get()}) EXPECT_TRUE(a->wait_for(15s)) << name;
    if (r) r->signal(SIGTERM), r->wait_for(10s);
    return o;
  }

  // A PKI for a secured fleet (deploy/security/make-pki.sh); from then on every process of the
  // fixture runs with --security.
  void secure() {
    pki_ = (dir_ / "pki").string();
    const std::string cmd = fmt::format("'{}/deploy/security/make-pki.sh' '{}' --agents 2 > '{}.log' 2>&1",
                                        RAILSAN_SOURCE_DATA_DIR, pki_, pki_);
    ASSERT_EQ(std::system(cmd.c_str()), 0) << read_file(pki_ + ".log");
  }

  std::unique_ptr<ScratchDir> scratch_;
  fs::path dir_;
  std::string pki_;

  // The clean run every attack is compared with (the same seed, no rogue), made once.
  const Outcome& clean() {
    static std::optional<Outcome> c;
    if (!c) {
      c = run("clean", std::nullopt);
      EXPECT_EQ(c->status, 0) << c->log;
      EXPECT_EQ(c->summary["steps_with_missing_actions"], 0);
      EXPECT_EQ(split_lines(c->episodes).size(), 3u);  // the header and 2 episodes
    }
    return *c;
  }
  void expect_clean_results(const Outcome& o, const std::string& name) {
    EXPECT_EQ(o.status, 0) << name << "\n" << o.log;
    EXPECT_EQ(o.episodes, clean().episodes) << name << ": the results differ from the clean run's";
    ASSERT_TRUE(o.summary.is_object()) << name;
    EXPECT_EQ(o.summary["steps_with_missing_actions"], 0) << name;
  }
  std::uint64_t rejected(const Outcome& o, const char* kind) { return o.summary["rejected"][kind].get<std::uint64_t>(); }
};

// Every keyed topic the server reads, filled with hundreds of distinct agent ids from one
// participant, in the ids' own partitions or in one: the real robots still play every step.
// (Before the fix, actions: 30 of 80 steps without actions, other results, exit 0; hellos: no
// agent joined, exit 1 after the join timeout.)
TEST_F(Rogue, InstanceExhaustionOfTheServersReadersDoesNotStopTheFleet) {
  ShmGuard shm;
  clean();
  std::vector<Attack> attacks{
      {"actions_own_partitions", {"--attack", "instances", "--topic", "action", "--ids", "600", "--partition", "own"}},
      {"hellos_own_partitions", {"--attack", "instances", "--topic", "hello", "--ids", "600", "--partition", "own"}},
      {"actions_in_a_robots_partition", {"--attack", "instances", "--topic", "action", "--first-id", "2", "--ids",
                                         "700", "--partition", "agent/0"}},
  };
  if (full_set()) {
    attacks.push_back({"hellos_in_a_robots_partition", {"--attack", "instances", "--topic", "hello", "--first-id", "2",
                                                        "--ids", "700", "--partition", "agent/1"}});
    attacks.push_back({"actions_star", {"--attack", "instances", "--topic", "action", "--ids", "700", "--partition", "*"}});
    attacks.push_back({"actions_default_partition", {"--attack", "instances", "--topic", "action", "--ids", "700",
                                                     "--partition", "none"}, Attack::Counted::kNowhere});
    attacks.push_back({"telemetry_own", {"--attack", "instances", "--topic", "telemetry", "--ids", "600"}});
    attacks.push_back({"results_to_a_robot", {"--attack", "instances", "--topic", "result", "--first-id", "2", "--ids",
                                              "700", "--partition", "agent/0"}, Attack::Counted::kByAgent0});
    attacks.push_back({"hellos_many_participants", {"--attack", "instances", "--topic", "hello", "--ids", "40",
                                                    "--participants", "8"}});
  }
  for (const Attack& a : attacks) {
    const Outcome o = run(a.name, a);
    expect_clean_results(o, a.name);
    // What the rogue wrote was refused or rejected, and counted.
    std::uint64_t counted = 0;
    for (const auto& [kind, n] : o.summary["rejected"].items()) counted += n.get<std::uint64_t>();
    counted += o.summary["telemetry_rejected"].get<std::uint64_t>();
    if (a.counted == Attack::Counted::kByServer) {
      EXPECT_GE(counted, 1u) << a.name;
    }
    if (a.counted == Attack::Counted::kByAgent0) {
      EXPECT_TRUE(contains(dir_ / (a.name + ".agent0.log"), "refused a result naming agent")) << a.name;
    }
  }
}

// Valid hellos for new ids, from a participant that then never acts: on an unsecured domain
// nothing tells them from real robots (docs/security.md), so they take the team's places, but the
// run does not pass for a result: it fails loudly (exit 3, the missing actions named).
TEST_F(Rogue, ForgedRobotsThatNeverActMakeTheRunFailLoudly) {
  ShmGuard shm;
  const Outcome o = run("forged_robots", Attack{"", {"--attack", "instances", "--topic", "hello", "--ids", "2",
                                                     "--valid"}},
                        {"--action-timeout-ms", "100"});
  EXPECT_EQ(o.status, 3) << o.log;
  EXPECT_NE(o.log.find("went without an action from every robot of the team"), std::string::npos) << o.log;
  EXPECT_GT(o.summary["steps_with_missing_actions"].get<std::uint64_t>(), 4u);  // over 5% of 80
}

// A secured fleet, and a participant holding a real robot's certificate (agent-1), writing only
// where that certificate may write, in agent/1: 3000 other ids there, hellos and actions. Before
// the fix this filled the server's readers of every robot (measured: 30 of 80 steps without
// actions, other results, exit 0); now agent 1's readers refuse them.
TEST_F(Rogue, ARobotsOwnCertificateCannotExhaustTheOtherRobotsReaders) {
  ShmGuard shm;
  const Outcome& plain = clean();
  secure();
  for (const char* topic : {"action", "hello"}) {
    const std::string name = std::string("secure_") + topic;
    const Outcome o = run(name, Attack{name, {"--attack", "instances", "--topic", topic, "--first-id", "2", "--ids",
                                              "3000", "--partition", "agent/1", "--security", pki_, "--identity",
                                              "agent-1"}});
    EXPECT_EQ(o.status, 0) << name << "\n" << o.log;
    EXPECT_EQ(o.episodes, plain.episodes) << name << ": the secured run differs from the clean one";
    ASSERT_TRUE(o.summary.is_object()) << name;
    EXPECT_EQ(o.summary["steps_with_missing_actions"], 0) << name;
    EXPECT_GE(rejected(o, "wrong_partition"), 2u) << name;  // refused in agent 1's readers
    EXPECT_EQ(o.summary["dds"]["agent_reader_sets"], 2) << name;  // no reader opened for the 3000
  }
}

// One participant opens readers for at most 16 agent partitions; the rest is refused, counted.
TEST_F(Rogue, AParticipantOpensAtMostSixteenAgentPartitions) {
  ShmGuard shm;
  const Outcome o = run("open_limit", Attack{"", {"--attack", "instances", "--topic", "action", "--ids", "600"}});
  expect_clean_results(o, "open_limit");
  EXPECT_EQ(o.summary["dds"]["agent_reader_sets"], 2 + 16);  // the two robots' and the rogue's 16
  EXPECT_EQ(rejected(o, "participant_limit"), 600u - 16u);
}

// Commas, quotes and newlines in a hello's policy: refused at the boundary (bad_text), never in
// episodes.csv. (Before the fix the forged robot joined the second episode and its policy string
// wrote a fake row of 999 steps.)
TEST_F(Rogue, FreeTextInAHelloIsRefusedAndNeverReachesTheRunFolder) {
  ShmGuard shm;
  std::vector<std::string> texts{"greedy,1,1,2,999,1,0.99,0,0\n9,9,9,forged,999,1,1,0,0"};
  if (full_set()) {
    for (const std::string& t : {std::string("\"quoted\""), std::string("a\rb"), std::string(70, 'x'),
                                 std::string("\xc3\xa9t\xc3\xa9"), std::string("tab\there"), std::string("\x1b[2J"),
                                 std::string("")}) {
      texts.push_back(t);
    }
  }
  int n = 0;
  for (const std::string& text : texts) {
    const std::string name = fmt::format("text{}", n++);
    const Outcome o = run(name, Attack{name, {"--attack", "text", "--topic", "hello", "--first-id", "1000", "--ids",
                                              "1", "--valid", "--text", text}});
    expect_clean_results(o, name);
    EXPECT_EQ(rejected(o, "bad_text"), 1u) << name;
    EXPECT_EQ(o.episodes.find("999"), std::string::npos) << name;
    EXPECT_EQ(o.log.find("forged"), std::string::npos) << name;
  }
}

// 10 000 actions from one writer as fast as it can: every one is accounted for, exactly.
TEST_F(Rogue, AFloodOfActionsIsAccountedForSampleBySample) {
  ShmGuard shm;
  // The rogue's writer repeats what the server's 16-sample history could not take yet at its own
  // heartbeat period (Fast DDS's 3 s), so the flood arrives at the pace of DDS's reliability, not
  // the server's: 10 000 take about 8 s, 50 000 about 40 s (the join timeout waits for that).
  const int count = full_set() ? 50000 : 10000;
  const Outcome o = run("flood", Attack{"flood", {"--attack", "flood", "--topic", "action", "--first-id", "900", "--ids",
                                                  "1", "--count", std::to_string(count)}},
                        {"--join-timeout", "150"});
  expect_clean_results(o, "flood");
  const auto rogue = nlohmann::json::parse(read_file(dir_ / "flood.rogue.out"));
  ASSERT_EQ(rogue["written"], count);
  ASSERT_EQ(rogue["acknowledged"], true);  // every sample reached the server before it wrote its summary
  const auto& a = o.summary["dds"]["agent_action"];
  const std::uint64_t real = 2u * 80u;  // two robots, 2 episodes of 40 steps
  // Every sample the rogue wrote was acknowledged, so the server took each one (DDS lost none and
  // refused none: its id is that of its partition) and rejected each one under a reason (it is no
  // agent: unknown_agent, or wrong_run before the first step opened). Before, 509 to ~8 000 of
  // 10 000 were counted.
  EXPECT_EQ(a["lost"], 0);
  EXPECT_EQ(a["taken"].get<std::uint64_t>(), real + static_cast<std::uint64_t>(count));
  std::uint64_t rejected_total = 0;
  for (const auto& [kind, n] : o.summary["rejected"].items()) rejected_total += n.get<std::uint64_t>();
  EXPECT_EQ(rejected_total, static_cast<std::uint64_t>(count));
  EXPECT_GE(a["evaluated"].get<std::uint64_t>(), real + static_cast<std::uint64_t>(count));
}

// A run in which the robots cannot act fails loudly: the server writes its run folder, then exits
// 3 and says why. Robot 1 freezes (SIGSTOP) once it has joined: every 200 ms step goes without its
// action, well over 5% of the 40.
TEST_F(Rogue, ARunWhoseRobotsDidNotPlayFailsInsteadOfExitingZero) {
  ShmGuard shm;
  const int domain = test_domain(45);
  const fs::path out = dir_ / "frozen";
  auto s = server(domain, out, {"--episodes", "1", "--action-timeout-ms", "200"});
  // Robot 1 announces a 60 s lease: stopped, it stays in the team for the whole episode (40 steps
  // of at most 200 ms each) instead of being dropped as lost after the usual 1.5 s, which a loaded
  // machine can reach within the first step or two (then the run rightly goes on without it).
  // It is stopped once it has joined and before robot 0 starts (the server waits for both): stopped
  // only once the episode had started, it could act in most of the 40 steps before the signal
  // came on a loaded host.
  auto a1 = agent(domain, 1, out, {}, long_lease_profile());
  ASSERT_TRUE(eventually([&] { return contains(out.string() + ".log", "agent 1 joined"); }, 30s))
      << read_file(out.string() + ".log") << read_file(out.string() + ".out");
  a1->signal(SIGSTOP);
  auto a0 = agent(domain, 0, out);
  ASSERT_TRUE(eventually([&] { return contains(out.string() + ".log", "starts with agents [0,1]"); }, 30s))
      << read_file(out.string() + ".log") << read_file(out.string() + ".out");
  ASSERT_TRUE(s->wait_for(120s));
  a1->signal(SIGCONT);
  const std::string log = read_file(out.string() + ".log");
  const auto summary = nlohmann::json::parse(read_file(out / "summary.json"));
  EXPECT_EQ(log.find("agent 1 lost"), std::string::npos) << log;
  // More than --max-missing-fraction (5%) of the 40 steps, so that the run fails.
  EXPECT_GE(summary["steps_with_missing_actions"].get<std::uint64_t>(), 3u) << log;
  EXPECT_EQ(summary["steps_played"], 40);
  EXPECT_EQ(s->status(), 3) << log;
  EXPECT_NE(log.find("went without an action from every robot of the team"), std::string::npos) << log;
  EXPECT_EQ(split_lines(read_file(out / "episodes.csv")).size(), 2u);  // the episode is still written
  // Robot 0 heard the end of the run; robot 1, woken after its server left, waits for another one
  // (as agents do) until it is told to stop. Both leave their segments behind them.
  EXPECT_TRUE(a0->wait_for(20s));
  a1->signal(SIGINT);
  EXPECT_TRUE(a1->wait_for(20s));
}

// The server drops a robot whose lease expired (its process was stopped for 3 s), while the robot,
// woken, still hears the server (whose lease is long): it never notices and never says hello again.
// Discovery seeing its writers again brings it back into the team.
TEST_F(Rogue, ARobotDroppedByAnExpiredLeaseRejoinsTheTeamWhenItIsHeardAgain) {
  ShmGuard shm;
  const int domain = test_domain(46);
  const fs::path out = dir_ / "revived";
  auto s = server(domain, out, {"--episodes", "100000", "--set", "episode.max_steps=100", "--action-timeout-ms", "100"},
                  long_lease_profile());
  auto a0 = agent(domain, 0, out), a1 = agent(domain, 1, out);
  ASSERT_TRUE(eventually([&] { return contains(out.string() + ".log", "starts with agents [0,1]"); }, 30s))
      << read_file(out.string() + ".log");
  a1->signal(SIGSTOP);
  const bool dropped = eventually([&] { return contains(out.string() + ".log", "agent 1 lost"); }, 20s);
  std::this_thread::sleep_for(500ms);
  a1->signal(SIGCONT);
  ASSERT_TRUE(dropped) << read_file(out.string() + ".log");
  ASSERT_TRUE(eventually([&] { return contains(out.string() + ".log", "agent 1 is back"); }, 30s))
      << read_file(out.string() + ".log");
  // An episode after its return has both robots again.
  const auto back_then_both = [&] {
    const std::string log = read_file(out.string() + ".log");
    const auto back = log.find("agent 1 is back");
    return back != std::string::npos && log.find("starts with agents [0,1]", back) != std::string::npos;
  };
  EXPECT_TRUE(eventually(back_then_both, 30s)) << read_file(out.string() + ".log");
  s->signal(SIGINT);
  EXPECT_TRUE(s->wait_for(30s));
  EXPECT_EQ(s->status(), 130);
  // Robot 1 did not need a new participant: it was never told it had been dropped.
  EXPECT_FALSE(contains(fmt::format("{}.agent1.log", out.string()), "rejoining the domain"))
      << read_file(fmt::format("{}.agent1.log", out.string()));
  EXPECT_TRUE(a0->wait_for(20s));
  if (!a1->wait_for(20s)) {
    a1->signal(SIGINT);
    EXPECT_TRUE(a1->wait_for(20s));
  }
}

}  // namespace
}  // namespace railsan::test
