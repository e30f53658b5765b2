// The server's core without DDS (server/server_core.h): a fake port plays the agents, answering
// every frame as scripted, and delivers hellos, losses and stray samples at chosen moments. The
// episodes are 4 steps long (a station that cannot be cleaned in 4 steps: 100% clean at threshold
// 0 is the goal), so that every count below follows from the script.
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <deque>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "protocol/codec.h"
#include "scratch_dir.h"
#include "server_core.h"

namespace railsan::server {
namespace {
using test::read_file;
using test::ScratchDir;
using test::split_lines;

constexpr int kSteps = 4;

// A 12 x 16 station, all free (binary PGM, 254 = free).
std::string write_map(const ScratchDir& dir) {
  {
    std::ofstream pgm(dir / "station.pgm", std::ios::binary);
    pgm << "P5\n16 12\n255\n" << std::string(12 * 16, static_cast<char>(254));
  }
  std::ofstream yaml(dir / "station.yaml");
  yaml << "image: station.pgm\nresolution: 1.0\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\n"
          "free_thresh: 0.196\nmode: trinary\n";
  return (dir / "station.yaml").string();
}

ServerOptions options(const ScratchDir& dir, int agents, int episodes = 1) {
  ServerOptions o;
  o.map_path = write_map(dir);
  o.overrides = {"episode.max_steps=4", "episode.goal_clean_fraction=1", "cleaning.clean_threshold=0",
                 "clusters.count=3"};
  o.min_agents = agents;
  o.episodes = episodes;
  o.out = (dir / "run").string();
  o.frame_every_steps = 0;
  o.action_timeout_ms = 40;
  o.join_timeout_s = 1;
  return o;
}

// The agents and the transport, scripted.
class FakePort : public ServerPort {
 public:
  explicit FakePort(ServerCore& core) : core_(core) {}

  // Agent `id` of participant `owner` answers every frame with action 2 (E), unless `silent_at`
  // holds for the frame's step.
  void add_agent(std::uint32_t id, std::function<bool(std::uint32_t step)> silent_at = {}) {
    agents_[id] = std::move(silent_at);
  }
  void remove_agent(std::uint32_t id) { agents_.erase(id); }
  // "p<id>" (not `"p" + std::to_string(id)`: GCC 12 raises a false -Wrestrict on that at -O3).
  static std::string owner_of(std::uint32_t id) {
    std::string s = "p";
    s += std::to_string(id);
    return s;
  }

  Hello hello(std::uint32_t id, const std::string& owner) const {
    Hello h;
    h.agent_id = id;
    h.protocol = protocol::kProtocolVersion;
    h.run_id = core_.run_id();
    h.map_rows = static_cast<std::uint32_t>(core_.map().rows());
    h.map_cols = static_cast<std::uint32_t>(core_.map().cols());
    h.map_hash = protocol::map_hash(core_.map());
    h.policy = "greedy";
    h.owner = owner;
    return h;
  }
  ActionSample action(std::uint32_t id, std::uint32_t episode, std::uint32_t step, int a = 2) const {
    ActionSample s;
    s.agent_id = id;
    s.run_id = core_.run_id();
    s.episode = episode;
    s.step = step;
    s.action = a;
    s.owner = owner_of(id);
    return s;
  }

  std::deque<std::function<void()>> events;                  // one per handle_next_event
  std::function<void(const protocol::HeatmapFrame&)> after_frame;  // runs after the agents answered
  std::function<void(const protocol::EpisodeControl&)> on_control;
  std::vector<protocol::HeatmapFrame> frames;  // without their priorities
  std::vector<protocol::AgentResult> results;
  std::vector<protocol::EpisodeControl> controls;
  std::vector<std::uint32_t> joined;

  void handle_next_event(Clock::time_point until) override {
    if (events.empty()) {
      std::this_thread::sleep_until(std::min(until, Clock::now() + std::chrono::milliseconds(1)));
      return;
    }
    auto e = std::move(events.front());
    events.pop_front();
    e();
  }
  void publish_map(const sim::StationMap&, std::uint32_t) override { ++maps; }
  void publish_frame(protocol::HeatmapFrame f) override {
    f.priority_q.clear();
    frames.push_back(f);
    if (!f.done) {
      for (const auto& [id, silent_at] : agents_) {
        if (silent_at && silent_at(f.step)) continue;
        core_.on_action(action(id, f.episode, f.step));
      }
    }
    if (after_frame) after_frame(f);
  }
  void publish_result(const protocol::AgentResult& r) override { results.push_back(r); }
  // At an episode's end each agent sends its telemetry (unless the test sends its own).
  void publish_control(const protocol::EpisodeControl& c) override {
    controls.push_back(c);
    if (send_telemetry && c.event == protocol::EpisodeEvent::kEnd) {
      for (const auto& [id, silent_at] : agents_) {
        const protocol::AgentTelemetry t{id, core_.run_id(), c.episode, c.steps, 0.0, 0.0, 0.0, 0.0, 0, 0};
        events.push_back([this, t] { core_.on_telemetry(t, owner_of(t.agent_id)); });
      }
    }
    if (on_control) on_control(c);
  }
  void agent_joined(std::uint32_t id) override { joined.push_back(id); }
  void flush_writes(int) override {}
  nlohmann::json transport_counts() const override { return {{"fake", true}}; }

  int maps = 0;
  bool send_telemetry = true;

 private:
  ServerCore& core_;
  std::map<std::uint32_t, std::function<bool(std::uint32_t)>> agents_;
};

// Agents that say hello before the run (in the order given) and act every step.
void join(FakePort& port, ServerCore& core, std::vector<std::uint32_t> ids) {
  for (std::uint32_t id : ids) {
    port.add_agent(id);
    port.events.push_back([&core, &port, id] {
      core.on_hello(port.hello(id, FakePort::owner_of(id)), {protocol::agent_partition(id)});
    });
  }
}

nlohmann::json summary_of(const ServerOptions& o) {
  return nlohmann::json::parse(read_file(std::filesystem::path(o.out) / "summary.json"));
}

TEST(ServerCore, TheTeamIsTheLiveAgentsInAscendingIdWhateverOrderTheyJoinedIn) {
  ScratchDir dir("server_core");
  const ServerOptions o = options(dir, 2);
  std::atomic<bool> stop{false};
  ServerCore core(o, stop, 0x1234);
  FakePort port(core);
  join(port, core, {5, 2});
  ASSERT_EQ(core.run(port), 0);
  EXPECT_EQ(port.maps, 1);
  EXPECT_EQ(port.joined, (std::vector<std::uint32_t>{5, 2}));
  ASSERT_EQ(port.controls.size(), 3u);  // start, end, end of run
  EXPECT_EQ(port.controls[0].event, protocol::EpisodeEvent::kStart);
  ASSERT_EQ(port.controls[0].team.size(), 2u);
  EXPECT_EQ(port.controls[0].team[0].agent_id, 2u);
  EXPECT_EQ(port.controls[0].team[0].robot_index, 0u);
  EXPECT_EQ(port.controls[0].team[1].agent_id, 5u);
  EXPECT_EQ(port.controls[1].event, protocol::EpisodeEvent::kEnd);
  EXPECT_EQ(port.controls[1].steps, static_cast<std::uint32_t>(kSteps));
  EXPECT_EQ(port.controls[2].event, protocol::EpisodeEvent::kRunEnd);
  EXPECT_EQ(port.controls[2].episode, 1u);  // episodes played
  // Frames of steps 0..4, the last one done; 2 results per step, each acted, in robot order.
  ASSERT_EQ(port.frames.size(), static_cast<std::size_t>(kSteps + 1));
  EXPECT_TRUE(port.frames.back().done);
  ASSERT_EQ(port.results.size(), static_cast<std::size_t>(2 * kSteps));
  EXPECT_EQ(port.results[0].agent_id, 2u);
  EXPECT_EQ(port.results[1].agent_id, 5u);
  for (const auto& r : port.results) EXPECT_TRUE(r.acted);
  EXPECT_TRUE(port.results.back().done);
  EXPECT_EQ(core.steps_played(), static_cast<std::uint64_t>(kSteps));
  EXPECT_EQ(core.steps_with_missing_actions(), 0u);
  const auto rows = split_lines(read_file(std::filesystem::path(o.out) / "episodes.csv"));
  ASSERT_EQ(rows.size(), 2u);  // header + 1 episode
  EXPECT_EQ(rows[1].substr(0, rows[1].find(',')), "1");
}

TEST(ServerCore, HellosFromTheWrongPartitionMapOrASecondOwnerAreRejectedAndCounted) {
  ScratchDir dir("server_core");
  ServerOptions o = options(dir, 1);
  o.max_agents = 2;
  o.overrides.push_back("cleaning.footprint_radius_cells=2");  // the body of a robot that says -1
  std::atomic<bool> stop{false};
  ServerCore core(o, stop, 0x1234);
  FakePort port(core);
  port.events.push_back([&] { core.on_hello(port.hello(7, "p7"), {"agent/5"}); });  // wrong partition
  port.events.push_back([&] {
    Hello h = port.hello(8, "p8");
    h.map_hash ^= 1;
    core.on_hello(h, {"agent/8"});  // wrong map
  });
  port.events.push_back([&] {
    Hello h = port.hello(9, "p9");
    h.speed_cells = 0;
    core.on_hello(h, {"agent/9"});  // bad body
  });
  port.events.push_back([&] {
    Hello h = port.hello(10, "p10");
    h.policy = "greedy,1";
    core.on_hello(h, {"agent/10"});  // bad text
  });
  join(port, core, {3});
  port.add_agent(4);  // it joins below and plays too, in a body of its own
  Hello own_body = port.hello(4, "p4");
  own_body.footprint_radius_cells = 0;
  own_body.speed_cells = 3;
  port.events.push_back([&] { core.on_hello(port.hello(3, "intruder"), {"agent/3"}); });  // duplicate
  port.events.push_back([&] { core.on_hello(port.hello(3, "p3"), {"agent/3"}); });         // its own repeat: fine
  port.events.push_back([&] { core.on_hello(own_body, {"agent/4"}); });                    // the second of 2
  port.events.push_back([&] { core.on_hello(port.hello(6, "p6"), {"agent/6"}); });         // a third: fleet full
  // min_agents 1: the run may start as soon as agent 3 is in, so the rest is delivered up front.
  std::deque<std::function<void()>> all;
  all.swap(port.events);
  port.events.push_back([&all] {
    for (auto& e : all) e();
  });
  ASSERT_EQ(core.run(port), 0);
  EXPECT_EQ(core.rejections(Rejection::kWrongPartition), 1u);
  EXPECT_EQ(core.rejections(Rejection::kWrongMap), 1u);
  EXPECT_EQ(core.rejections(Rejection::kDuplicateAgent), 1u);
  EXPECT_EQ(core.rejections(Rejection::kFleetFull), 1u);
  EXPECT_EQ(core.rejections(Rejection::kBadBody), 1u);
  EXPECT_EQ(core.rejections(Rejection::kBadText), 1u);
  EXPECT_EQ(port.joined, (std::vector<std::uint32_t>{3, 4}));  // a repeat is no second join
  ASSERT_FALSE(port.controls.empty());
  const std::vector<protocol::TeamMember>& team = port.controls[0].team;
  ASSERT_EQ(team.size(), 2u);
  EXPECT_EQ(team[0].body, (sim::RobotBody{2, 1}));  // agent 3: the server's footprint
  EXPECT_EQ(team[1].body, (sim::RobotBody{0, 3}));  // agent 4: its own
  const nlohmann::json s = summary_of(o);
  EXPECT_EQ(s["rejected"]["wrong_partition"], 1);
  EXPECT_EQ(s["rejected"]["fleet_full"], 1);
  EXPECT_EQ(s["rejected"]["bad_body"], 1);
  EXPECT_EQ(s["rejected"]["bad_text"], 1);
  EXPECT_EQ(s["dds"]["fake"], true);
}

TEST(ServerCore, DuplicateLateAndForeignActionsChangeNothingAndAreCounted) {
  ScratchDir dir("server_core");
  const ServerOptions o = options(dir, 2);
  std::atomic<bool> stop{false};
  ServerCore core(o, stop, 0x1234);
  FakePort port(core);
  join(port, core, {1, 2});
  port.after_frame = [&](const protocol::HeatmapFrame& f) {
    if (f.done) return;
    core.on_action(port.action(1, f.episode, f.step, 5));  // a second one: the first (2) counts
    if (f.step > 0) core.on_action(port.action(2, f.episode, f.step - 1));  // late
    ActionSample forged = port.action(2, f.episode, f.step);
    forged.owner = "p1";
    core.on_action(forged);  // agent 1's participant acting for agent 2
  };
  ASSERT_EQ(core.run(port), 0);
  EXPECT_EQ(core.rejections(Rejection::kDuplicateAction), static_cast<std::uint64_t>(kSteps));
  EXPECT_EQ(core.rejections(Rejection::kWrongStep), static_cast<std::uint64_t>(kSteps - 1));
  EXPECT_EQ(core.rejections(Rejection::kNotOwner), static_cast<std::uint64_t>(kSteps));
  EXPECT_EQ(core.steps_with_missing_actions(), 0u);
  // The first action counted: action 2 (E) keeps a robot in its row (5, SW, would not), and it
  // moves one column east unless blocked, from its start as the EPISODE_START said.
  const auto& start = port.controls[0].team;
  for (std::size_t i = 0; i < 2; ++i) {
    const protocol::AgentResult& first = port.results[i];
    EXPECT_TRUE(first.acted);
    EXPECT_EQ(first.position.row, start[i].start.row);
    EXPECT_EQ(first.position.col, first.moved ? start[i].start.col + 1 : start[i].start.col);
  }
}

TEST(ServerCore, ASilentRobotIdlesAfterTheTimeoutAndTooManySuchStepsFailTheRun) {
  ScratchDir dir("server_core");
  ServerOptions o = options(dir, 2);
  o.max_missing_fraction = 0.3;  // 1 of 4 steps (0.25) is within, 2 of 4 (0.5) is not
  {
    std::atomic<bool> stop{false};
    ServerCore core(o, stop, 0x1234);
    FakePort port(core);
    join(port, core, {1, 2});
    port.add_agent(2, [](std::uint32_t step) { return step == 1; });
    ASSERT_EQ(core.run(port), 0);
    EXPECT_EQ(core.steps_with_missing_actions(), 1u);
    EXPECT_FALSE(port.results[3].acted);  // step 2's result (of step 1's action) for agent 2
    EXPECT_FALSE(port.results[3].moved);
    EXPECT_TRUE(port.results[2].acted);
  }
  o.force = true;
  std::atomic<bool> stop{false};
  ServerCore core(o, stop, 0x1234);
  FakePort port(core);
  join(port, core, {1, 2});
  port.add_agent(2, [](std::uint32_t step) { return step == 1 || step == 3; });
  EXPECT_EQ(core.run(port), kStatusMissingActions);
  EXPECT_EQ(core.steps_with_missing_actions(), 2u);
  EXPECT_EQ(summary_of(o)["steps_with_missing_actions"], 2);
  EXPECT_EQ(summary_of(o)["steps_played"], kSteps);
}

TEST(ServerCore, AnAgentLostMidStepIsNotWaitedForAndStaysOutOfTheEpisode) {
  ScratchDir dir("server_core");
  ServerOptions o = options(dir, 2);
  o.action_timeout_ms = 5000;  // a step that waited for the dead agent would take 5 s
  std::atomic<bool> stop{false};
  ServerCore core(o, stop, 0x1234);
  FakePort port(core);
  join(port, core, {1, 2});
  port.add_agent(2, [](std::uint32_t step) { return step >= 1; });  // silent from step 1 on ...
  std::set<std::uint32_t> fleet;
  port.after_frame = [&](const protocol::HeatmapFrame& f) {
    if (f.step == 1) port.events.push_back([&] { fleet = core.on_participant_lost("p2"); });  // ... and then gone
  };
  const auto started = Clock::now();
  ASSERT_EQ(core.run(port), 0);
  EXPECT_LT(Clock::now() - started, std::chrono::seconds(4));
  EXPECT_EQ(core.agents_lost(), 1u);
  EXPECT_EQ(fleet, (std::set<std::uint32_t>{1, 2}));  // the fleet keeps its reader sets
  EXPECT_EQ(core.live_agents(), (std::vector<std::uint32_t>{1}));
  // Steps 1..3 went on without it: it idled, and no step counts as missing an action.
  for (std::size_t step = 1; step < static_cast<std::size_t>(kSteps); ++step) EXPECT_FALSE(port.results[2 * step + 1].acted) << step;
  EXPECT_EQ(core.steps_with_missing_actions(), 0u);
  // Its late action for step 2 (its process came back) is refused: it stays out until the next
  // episode.
  EXPECT_EQ(core.rejections(Rejection::kNotInTeam), 0u);
  core.on_action(port.action(2, 1, 2));
  EXPECT_EQ(core.rejections(Rejection::kNotInTeam), 1u);
}

// A participant dropped when its lease expired, whose process went on (it never noticed, so it
// never says hello again): discovery seeing its writers again brings its agents back for the next
// episode. An id another participant took meanwhile stays that participant's.
TEST(ServerCore, AnAgentDroppedByAnExpiredLeaseIsBackWhenItsParticipantIsSeenAgain) {
  ScratchDir dir("server_core");
  ServerOptions o = options(dir, 2, 2);
  std::atomic<bool> stop{false};
  ServerCore core(o, stop, 0x1234);
  FakePort port(core);
  join(port, core, {1, 2});
  port.after_frame = [&](const protocol::HeatmapFrame& f) {
    if (f.episode != 1) return;
    if (f.step == 1) port.events.push_back([&] { core.on_participant_lost("p2"); });
    if (f.step == 2) {
      port.events.push_back([&] {
        core.on_participant_seen("p9");  // nobody's: nothing happens
        EXPECT_EQ(core.live_agents(), (std::vector<std::uint32_t>{1}));
        core.on_participant_seen("p2");
        EXPECT_EQ(core.live_agents(), (std::vector<std::uint32_t>{1, 2}));
        core.on_participant_seen("p2");  // a second writer of the same participant: no change
      });
    }
  };
  ASSERT_EQ(core.run(port), 0);
  EXPECT_EQ(core.agents_lost(), 1u);
  // Its readers' way out was set up again (agent_joined), once for the join and once for the return.
  EXPECT_EQ(std::count(port.joined.begin(), port.joined.end(), 2u), 2);
  std::vector<std::vector<std::uint32_t>> teams;
  for (const auto& c : port.controls) {
    if (c.event != protocol::EpisodeEvent::kStart) continue;
    teams.emplace_back();
    for (const auto& m : c.team) teams.back().push_back(m.agent_id);
  }
  EXPECT_EQ(teams, (std::vector<std::vector<std::uint32_t>>{{1, 2}, {1, 2}}));
  // Episode 1 went on without it after step 1; episode 2 has its actions again.
  const protocol::AgentResult& last = port.results.back();
  EXPECT_EQ(last.agent_id, 2u);
  EXPECT_EQ(last.episode, 2u);
  EXPECT_TRUE(last.acted);
}

TEST(AgentRegistry, ReviveBringsBackOnlyTheSameParticipantsAgentsWithinTheFleetLimit) {
  AgentRegistry r(2);
  auto hello = [](std::uint32_t id, std::string owner) {
    Hello h;
    h.agent_id = id;
    h.owner = std::move(owner);
    h.policy = "greedy";
    return h;
  };
  ASSERT_FALSE(r.offer(hello(1, "a"), {}));
  ASSERT_FALSE(r.offer(hello(2, "b"), {}));
  EXPECT_EQ(r.lose("a"), (std::vector<std::uint32_t>{1}));
  EXPECT_TRUE(r.revive("b").empty());  // alive already
  EXPECT_EQ(r.revive("a"), (std::vector<std::uint32_t>{1}));
  EXPECT_EQ(r.live_agents(), (std::vector<std::uint32_t>{1, 2}));
  // Id 1 restarted as another participant while "a" was away: "a" has no agent left to revive.
  EXPECT_EQ(r.lose("a"), (std::vector<std::uint32_t>{1}));
  ASSERT_FALSE(r.offer(hello(1, "c"), {}));
  EXPECT_TRUE(r.revive("a").empty());
  EXPECT_EQ(r.find(1)->owner, "c");
  // A full fleet: agent 3 of "d" took the free place, so 2 of "b" cannot come back.
  EXPECT_EQ(r.lose("b"), (std::vector<std::uint32_t>{2}));
  ASSERT_FALSE(r.offer(hello(3, "d"), {}));
  EXPECT_TRUE(r.revive("b").empty());
  EXPECT_EQ(r.live_agents(), (std::vector<std::uint32_t>{1, 3}));
}

// A run of agent 4 stopped (Ctrl-C) right after its first episode: a folder to resume.
void interrupt_after_episode_1(const ServerOptions& o) {
  std::atomic<bool> stop{false};
  ServerCore core(o, stop, 0x1234);
  FakePort port(core);
  join(port, core, {4});
  port.on_control = [&](const protocol::EpisodeControl& c) {
    if (c.event == protocol::EpisodeEvent::kEnd) stop = true;
  };
  EXPECT_EQ(core.run(port), 130);
}

TEST(ServerCore, AResumedRunGoesOnAtTheNextEpisodeAndItsSummaryCoversBoth) {
  ScratchDir dir("server_core");
  ServerOptions o = options(dir, 1, 2);
  interrupt_after_episode_1(o);
  o.resume = true;
  std::atomic<bool> stop{false};
  ServerCore core(o, stop, 0x5678);
  FakePort port(core);
  join(port, core, {4});
  ASSERT_EQ(core.run(port), 0);
  ASSERT_FALSE(port.controls.empty());
  EXPECT_EQ(port.controls[0].event, protocol::EpisodeEvent::kStart);
  EXPECT_EQ(port.controls[0].episode, 2u);  // not episode 1 again
  const auto rows = split_lines(read_file(std::filesystem::path(o.out) / "episodes.csv"));
  ASSERT_EQ(rows.size(), 3u);  // header + episodes 1 and 2
  EXPECT_EQ(rows[2].substr(0, rows[2].find(',')), "2");
  const nlohmann::json s = summary_of(o);
  EXPECT_EQ(s["resumes"], 1);
  EXPECT_EQ(s["steps_played"], 2 * kSteps);  // the first run's steps too
  EXPECT_EQ(s["episodes_completed"], 2);
}

TEST(ServerCore, TelemetryCountsOnceFromTheAgentItselfForAnEpisodePlayed) {
  ScratchDir dir("server_core");
  const ServerOptions o = options(dir, 1);
  std::atomic<bool> stop{false};
  ServerCore core(o, stop, 0x1234);
  FakePort port(core);
  join(port, core, {3});
  port.send_telemetry = false;
  port.on_control = [&](const protocol::EpisodeControl& c) {
    if (c.event != protocol::EpisodeEvent::kEnd) return;
    const protocol::AgentTelemetry t{3, core.run_id(), 1, kSteps, 0.5, 0.1, -4.0, 1.5, 100, 10};
    // Delivered at once (the server stops listening for telemetry once every agent's row is in).
    core.on_telemetry(t, "p1");  // forged: not agent 3's participant
    core.on_telemetry(t, "p3");
    core.on_telemetry(t, "p3");  // a repeat
    protocol::AgentTelemetry other = t;
    other.episode = 9;  // not played
    core.on_telemetry(other, "p3");
  };
  ASSERT_EQ(core.run(port), 0);
  const auto rows = split_lines(read_file(std::filesystem::path(o.out) / "telemetry.csv"));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1], "1,3,4,-4,0.1,0.5,1.5,100,10");
  const nlohmann::json s = summary_of(o);
  EXPECT_EQ(s["telemetry_rows"], 1);
  EXPECT_EQ(s["telemetry_rejected"], 3);
}

// A resumed run reads back the episodes its folder kept (for the summary); a row that does not
// parse stops the resume with the file, line and column instead of a summary missing an episode.
TEST(ServerCore, AResumeRefusesAnEpisodesFileWithARowThatDoesNotParse) {
  ScratchDir dir("server_core");
  ServerOptions o = options(dir, 1, 2);
  interrupt_after_episode_1(o);
  const std::filesystem::path file = std::filesystem::path(o.out) / "episodes.csv";
  std::string text = read_file(file);
  const std::size_t row = text.find('\n') + 1;
  ASSERT_EQ(text.substr(row, 2), "1,");
  text[row] = 'x';  // same length, so the saved sizes still fit the file
  std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
  o.resume = true;
  std::atomic<bool> stop{false};
  ServerCore core(o, stop, 0x5678);
  FakePort port(core);
  join(port, core, {4});
  try {
    core.run(port);
    ADD_FAILURE() << "resumed with an episodes.csv row that does not parse";
  } catch (const std::exception& e) {
    EXPECT_EQ(std::string(e.what()), file.string() + ":2: column 'episode' is 'x', not an integer");
  }
}

}  // namespace
}  // namespace railsan::server
