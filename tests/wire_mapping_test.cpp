// The wire in one place (protocol/wire.h, protocol/messages.h): each message's mapping to and
// from its generated type, field by field, and the checks of what comes off the wire, with
// expectations written out by hand.
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "protocol/wire.h"
#include "sim_test_support.h"

namespace railsan::protocol {
namespace {
using test::drawn_map;

TEST(WireMapping, AResultPutsTheCleanedRectanglesRowAndColumnInTheirFields) {
  const AgentResult r{7, 99, 3, 12, {4, 9}, true, true, cv::Rect(8, 3, 3, 2), 1.25, -2.0, false, 17.5};
  const msg::AgentResult m = to_msg(r);
  EXPECT_EQ(m.agent_id(), 7u);
  EXPECT_EQ(m.run_id(), 99u);
  EXPECT_EQ(m.episode(), 3u);
  EXPECT_EQ(m.step(), 12u);
  EXPECT_EQ(m.row(), 4);
  EXPECT_EQ(m.col(), 9);
  EXPECT_EQ(m.cleaned_row(), 3);   // cv::Rect's y
  EXPECT_EQ(m.cleaned_col(), 8);   // its x
  EXPECT_EQ(m.cleaned_rows(), 2);  // its height
  EXPECT_EQ(m.cleaned_cols(), 3);  // its width
  EXPECT_EQ(m.cp(), 1.25);
  EXPECT_EQ(m.reward(), -2.0);
  EXPECT_EQ(m.episode_return(), 17.5);
  const AgentResult back = from_msg(m);
  EXPECT_EQ(back.episode_return, 17.5);
  EXPECT_EQ(back.position.row, 4);
  EXPECT_EQ(back.position.col, 9);
  EXPECT_EQ(back.cleaned, cv::Rect(8, 3, 3, 2));
  EXPECT_TRUE(back.moved && back.acted && !back.done);
}

TEST(WireMapping, AnActionTravelsAsOneOctet) {
  const msg::AgentAction m = to_msg(AgentAction{5, 1, 2, 30, 6});
  EXPECT_EQ(m.action(), 6);
  msg::AgentAction hostile = m;
  hostile.action(200);  // not one of the 8: the coordinator decides (bad_action), not the mapping
  const AgentAction a = from_msg(hostile);
  EXPECT_EQ(a.action, 200);
  EXPECT_EQ(a.agent_id, 5u);
  EXPECT_EQ(a.step, 30u);
}

TEST(WireMapping, AnEpisodeStartCarriesEveryMembersCellAndBody) {
  EpisodeControl c;
  c.run_id = 11;
  c.event = EpisodeEvent::kStart;
  c.episode = 4;
  c.seed = 0x1234567890ULL;
  c.max_steps = 400;
  c.footprint_radius_cells = 1;
  c.team = {{2, 0, {5, 6}, {1, 1}}, {8, 1, {7, 3}, {2, 3}}};
  const msg::EpisodeControl m = to_msg(c);
  EXPECT_EQ(m.event(), msg::EPISODE_START);
  ASSERT_EQ(m.team().size(), 2u);
  EXPECT_EQ(m.team()[1].agent_id(), 8u);
  EXPECT_EQ(m.team()[1].robot_index(), 1u);
  EXPECT_EQ(m.team()[1].row(), 7);
  EXPECT_EQ(m.team()[1].col(), 3);
  EXPECT_EQ(m.team()[1].footprint_radius_cells(), 2);
  EXPECT_EQ(m.team()[1].speed_cells(), 3);
  const EpisodeControl back = from_msg(m);
  EXPECT_EQ(back.event, EpisodeEvent::kStart);
  EXPECT_EQ(back.seed, 0x1234567890ULL);
  ASSERT_EQ(back.team.size(), 2u);
  EXPECT_EQ(back.team[0].start.row, 5);
  EXPECT_EQ(back.team[1].body, (sim::RobotBody{2, 3}));
}

TEST(WireMapping, AnEventOutsideTheEnumIsUnknownAndCannotBeWritten) {
  msg::EpisodeControl m;
  m.event(static_cast<msg::EpisodeEvent>(7));
  EXPECT_EQ(from_msg(m).event, EpisodeEvent::kUnknown);
  EXPECT_EQ(from_msg(m).event_value, 7);
  m.event(msg::RUN_END);
  EXPECT_EQ(from_msg(m).event, EpisodeEvent::kRunEnd);
  EpisodeControl c;
  c.event = EpisodeEvent::kUnknown;
  EXPECT_THROW(to_msg(c), std::invalid_argument);
}

TEST(WireMapping, AFrameKeepsItsValuesAndTheTeamsCells) {
  HeatmapFrame f;
  f.run_id = 1;
  f.episode = 2;
  f.step = 3;
  f.rows = 1;
  f.cols = 3;
  f.priority_q = {0, 32768, 65535};
  f.done = true;
  f.robots = {{0, 2}, {0, 0}};
  const msg::HeatmapFrame m = to_msg(f);
  EXPECT_EQ(m.priority_q(), (std::vector<std::uint16_t>{0, 32768, 65535}));
  ASSERT_EQ(m.robots().size(), 2u);
  EXPECT_EQ(m.robots()[0].col(), 2);
  msg::HeatmapFrame copy = m;
  const HeatmapFrame back = from_msg(std::move(copy));
  EXPECT_EQ(back.priority_q, f.priority_q);
  ASSERT_EQ(back.robots.size(), 2u);
  EXPECT_EQ(back.robots[0], (sim::Cell{0, 2}));
  EXPECT_TRUE(back.done);
}

TEST(WireMapping, HelloTelemetryAndClustersGoBothWays) {
  const AgentHello h{3, kProtocolVersion, 77, "greedy", 9, 10, 20, 0xabc, -1, 2};
  const AgentHello h2 = from_msg(to_msg(h));
  EXPECT_EQ(h2.policy, "greedy");
  EXPECT_EQ(h2.incarnation, 77u);
  EXPECT_EQ(h2.map_cols, 20u);
  EXPECT_EQ(h2.footprint_radius_cells, -1);
  EXPECT_EQ(h2.speed_cells, 2);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const AgentTelemetry t2 = from_msg(to_msg(AgentTelemetry{3, 9, 4, 180, nan, 0.5, 12.5, nan, 1000, 20}));
  EXPECT_TRUE(std::isnan(t2.loss));
  EXPECT_EQ(t2.epsilon, 0.5);
  EXPECT_EQ(t2.episode_return, 12.5);
  EXPECT_EQ(t2.train_steps, 20u);
  const ClusterObservation o2 = from_msg(to_msg(ClusterObservation{5, 60.0, "simulated", {{1.5, 2.5, 3.0, 4}}}));
  EXPECT_EQ(o2.seq, 5u);
  EXPECT_EQ(o2.source, "simulated");
  ASSERT_EQ(o2.clusters.size(), 1u);
  EXPECT_EQ(o2.clusters[0].people, 4u);
  const PeopleObservation p2 = from_msg(to_msg(PeopleObservation{5, 60.0, {{"ab12", 1.0, 2.0, 0.5}}}));
  ASSERT_EQ(p2.people.size(), 1u);
  EXPECT_EQ(p2.people[0].anon_id, "ab12");
  EXPECT_EQ(p2.people[0].accuracy_m, 0.5);
}

// What railsan-agent writes: every field in its own place (distinct values, so that two swapped
// fields would show, which a round trip alone would not).
TEST(WireMapping, AHelloAndATelemetryRowPutEachFieldInItsPlace) {
  const msg::AgentHello h = to_msg(AgentHello{3, kProtocolVersion, 77, "greedy", 9, 10, 20, 0xabc, -1, 2});
  EXPECT_EQ(h.agent_id(), 3u);
  EXPECT_EQ(h.protocol(), kProtocolVersion);
  EXPECT_EQ(h.incarnation(), 77u);
  EXPECT_EQ(h.policy(), "greedy");
  EXPECT_EQ(h.run_id(), 9u);
  EXPECT_EQ(h.map_rows(), 10u);
  EXPECT_EQ(h.map_cols(), 20u);
  EXPECT_EQ(h.map_hash(), 0xabcu);
  EXPECT_EQ(h.footprint_radius_cells(), -1);
  EXPECT_EQ(h.speed_cells(), 2);
  const msg::AgentTelemetry t = to_msg(AgentTelemetry{3, 9, 4, 180, 0.25, 0.5, 12.5, 1.75, 1000, 20});
  EXPECT_EQ(t.agent_id(), 3u);
  EXPECT_EQ(t.run_id(), 9u);
  EXPECT_EQ(t.episode(), 4u);
  EXPECT_EQ(t.step(), 180u);
  EXPECT_EQ(t.loss(), 0.25);
  EXPECT_EQ(t.epsilon(), 0.5);
  EXPECT_EQ(t.episode_return(), 12.5);
  EXPECT_EQ(t.mean_q(), 1.75);
  EXPECT_EQ(t.env_steps(), 1000u);
  EXPECT_EQ(t.train_steps(), 20u);
}

TEST(WireMapping, AStationMapKeepsItsNameAndGeometry) {
  auto drawn = drawn_map({"..#", "#.."});
  sim::StationMap map = *drawn;
  map.name = "termini";
  map.resolution_m = 0.25;
  map.origin_x_m = -3.5;
  map.origin_y_m = 2.0;
  map.origin_yaw_rad = 0.125;
  const msg::StationMap m = to_msg(map, 42);
  EXPECT_EQ(m.run_id(), 42u);
  EXPECT_EQ(m.rows(), 2u);
  EXPECT_EQ(m.cols(), 3u);
  const StationMapSample s = from_msg(m);
  EXPECT_EQ(s.protocol, kProtocolVersion);
  EXPECT_EQ(s.map->name, "termini");
  EXPECT_EQ(s.map->resolution_m, 0.25);
  EXPECT_EQ(s.map->origin_x_m, -3.5);
  EXPECT_EQ(s.map->origin_y_m, 2.0);
  EXPECT_EQ(s.map->origin_yaw_rad, 0.125);
  EXPECT_EQ(cv::countNonZero(s.map->free != map.free), 0);
}

TEST(WireMapping, AStationMapDecodesOnlyWhenItsProtocolSizeMaskAndHashHold) {
  auto map = drawn_map({"..#", "#.."});
  const msg::StationMap good = to_msg(*map, 42);
  EXPECT_EQ(good.protocol(), kProtocolVersion);
  EXPECT_EQ(good.free_bits(), (std::vector<std::uint8_t>{0b00110011}));  // cells 0, 1, 4, 5 free (bit i = cell i)
  const StationMapSample s = from_msg(good);
  EXPECT_EQ(s.run_id, 42u);
  EXPECT_EQ(s.map_hash, map_hash(*map));
  EXPECT_EQ(s.map->rows(), 2);
  EXPECT_FALSE(s.map->is_free({0, 2}));
  EXPECT_TRUE(s.map->is_free({1, 2}));

  msg::StationMap other = good;
  other.protocol(kProtocolVersion + 1);
  EXPECT_THROW(from_msg(other), DecodeError);
  msg::StationMap empty = good;
  empty.rows(0);
  EXPECT_THROW(from_msg(empty), DecodeError);
  msg::StationMap huge = good;
  huge.cols(sim::kMaxMapSide + 1);
  EXPECT_THROW(from_msg(huge), DecodeError);
  msg::StationMap short_mask = good;
  short_mask.free_bits({});
  EXPECT_THROW(from_msg(short_mask), DecodeError);
  msg::StationMap forged = good;
  forged.map_hash(good.map_hash() ^ 1);
  EXPECT_THROW(from_msg(forged), DecodeError);
}

TEST(WireChecks, AFrameMustFitTheMapAndNameTheTeamsCellsOnIt) {
  auto map = drawn_map({"...", "..."});
  HeatmapFrame f;
  f.rows = 2;
  f.cols = 3;
  f.priority_q.assign(6, 0);
  f.robots = {{0, 0}, {1, 2}};
  EXPECT_EQ(frame_size_error(f, *map), std::nullopt);
  EXPECT_EQ(frame_robots_error(f, *map, 2), std::nullopt);
  f.priority_q.pop_back();
  EXPECT_EQ(frame_size_error(f, *map), "a heatmap of 2 x 3 with 5 values (the map is 2 x 3)");
  f.priority_q.push_back(0);
  f.rows = 3;
  f.cols = 2;  // transposed: as many values, another map
  EXPECT_NE(frame_size_error(f, *map), std::nullopt);
  EXPECT_EQ(frame_robots_error(f, *map, 3), "a heatmap whose 2 robot cells do not match the team of 3 on the map");
  f.robots[1] = {2, 0};  // off the map
  EXPECT_NE(frame_robots_error(f, *map, 2), std::nullopt);
}

TEST(WireChecks, ATeamMembersBodyMustBeOneTheSimulationAllows) {
  EXPECT_EQ(member_error({1, 0, {0, 0}, {sim::kMaxFootprintRadius, sim::kMaxSpeedCells}}), std::nullopt);
  EXPECT_EQ(member_error({1, 0, {0, 0}, {-1, 1}}), "a body of footprint -1, speed 1");
  EXPECT_NE(member_error({1, 0, {0, 0}, {1, 0}}), std::nullopt);
  EXPECT_NE(member_error({1, 0, {0, 0}, {1, sim::kMaxSpeedCells + 1}}), std::nullopt);
}

TEST(WireChecks, AHelloCountsOnlyInItsOwnAgentsPartition) {
  EXPECT_EQ(agent_partition(12), "agent/12");
  EXPECT_TRUE(written_in_own_partition({"agent/discovery", "agent/12"}, 12));
  EXPECT_FALSE(written_in_own_partition({"agent/1"}, 12));
  EXPECT_FALSE(written_in_own_partition({"agent/*"}, 12));
  EXPECT_FALSE(written_in_own_partition({}, 12));
}

// The server's side of a hello: protocol 4's run 7 on a 10 x 20 map of hash 0xabc, whose robots
// have a footprint radius of 2 unless they say otherwise.
const HelloTerms kTerms{kProtocolVersion, 7, 10, 20, 0xabc, 2};

AgentHello good_hello() { return {3, kProtocolVersion, 77, "greedy", 7, 10, 20, 0xabc, -1, 1}; }

TEST(WireChecks, AHelloOfThisProtocolRunAndMapWithAPlainNameAndABodyInRangeMayJoin) {
  EXPECT_EQ(hello_error(good_hello(), kTerms), std::nullopt);
  AgentHello own_body = good_hello();
  own_body.footprint_radius_cells = sim::kMaxFootprintRadius;
  own_body.speed_cells = sim::kMaxSpeedCells;
  EXPECT_EQ(hello_error(own_body, kTerms), std::nullopt);
}

TEST(WireChecks, AHelloOfAnotherProtocolRunOrMapIsRefusedWithItsReason) {
  for (std::uint32_t protocol : {kProtocolVersion - 1, kProtocolVersion + 1, 0u}) {
    AgentHello h = good_hello();
    h.protocol = protocol;
    EXPECT_EQ(hello_error(h, kTerms), HelloFault::kWrongProtocol) << protocol;
  }
  for (std::uint32_t run : {6u, 8u}) {
    AgentHello h = good_hello();
    h.run_id = run;
    EXPECT_EQ(hello_error(h, kTerms), HelloFault::kWrongRun) << run;
  }
  AgentHello h = good_hello();
  h.map_rows = 11;
  EXPECT_EQ(hello_error(h, kTerms), HelloFault::kWrongMap);
  h = good_hello();
  h.map_cols = 21;
  EXPECT_EQ(hello_error(h, kTerms), HelloFault::kWrongMap);
  h = good_hello();
  h.map_hash = 0xabd;
  EXPECT_EQ(hello_error(h, kTerms), HelloFault::kWrongMap);
  h = good_hello();
  h.map_rows = 20;  // the map transposed: as many cells, another map
  h.map_cols = 10;
  EXPECT_EQ(hello_error(h, kTerms), HelloFault::kWrongMap);
}

// Issue 16: a policy name forged with commas and newlines became whole rows of episodes.csv.
TEST(WireChecks, AHelloWhosePolicyIsNotAPlainNameIsRefused) {
  for (const std::string& bad : {std::string("greedy,1,1,2,999,1,0.99,0,0\n2"), std::string("a\nb"), std::string(""),
                                std::string(65, 'x'), std::string("gr\"eedy"), std::string("dqn policy"),
                                std::string("\xc3\xa9t\xc3\xa9"), std::string("a\0b", 3)}) {
    AgentHello h = good_hello();
    h.policy = bad;
    EXPECT_EQ(hello_error(h, kTerms), HelloFault::kBadText) << bad;
  }
  for (const std::string& fine : {std::string(64, 'x'), std::string("dqn:fast+v1.2_a-b")}) {  // the limit; every kind
    AgentHello h = good_hello();
    h.policy = fine;
    EXPECT_EQ(hello_error(h, kTerms), std::nullopt) << fine;
  }
}

TEST(WireChecks, AHellosBodyIsItsOwnOrTheServersFootprintAndMustBeInRange) {
  AgentHello h = good_hello();  // footprint -1: the server's
  h.speed_cells = 3;
  EXPECT_EQ(hello_body(h, 2), (sim::RobotBody{2, 3}));
  h.footprint_radius_cells = 0;
  EXPECT_EQ(hello_body(h, 2), (sim::RobotBody{0, 3}));
  for (auto [footprint, speed] : {std::pair{11, 1}, {-2, 1}, {1, 0}, {1, 6}}) {
    h.footprint_radius_cells = footprint;
    h.speed_cells = speed;
    EXPECT_EQ(hello_error(h, kTerms), HelloFault::kBadBody) << footprint << " " << speed;
  }
  h = good_hello();  // the server's footprint stands for -1, and is checked like any other
  HelloTerms wide = kTerms;
  wide.default_footprint_radius_cells = sim::kMaxFootprintRadius + 1;
  EXPECT_EQ(hello_error(h, wide), HelloFault::kBadBody);
}

// The checks come in a fixed order: each fault shows once the ones before it are mended.
TEST(WireChecks, AHelloWithEveryFieldWrongIsRefusedForTheFirstInOrder) {
  AgentHello h{3, kProtocolVersion + 1, 77, "a b", 8, 11, 20, 0xabc, 0, 0};
  EXPECT_EQ(hello_error(h, kTerms), HelloFault::kWrongProtocol);
  h.protocol = kProtocolVersion;
  EXPECT_EQ(hello_error(h, kTerms), HelloFault::kWrongRun);
  h.run_id = 7;
  EXPECT_EQ(hello_error(h, kTerms), HelloFault::kWrongMap);
  h.map_rows = 10;
  EXPECT_EQ(hello_error(h, kTerms), HelloFault::kBadText);
  h.policy = "ab";
  EXPECT_EQ(hello_error(h, kTerms), HelloFault::kBadBody);
  h.speed_cells = 1;
  EXPECT_EQ(hello_error(h, kTerms), std::nullopt);
}

TEST(WireChecks, AClusterIsFoldedOnAFreeCellOrDroppedWithItsReason) {
  // Resolution 1 m, origin (0, 0): x = col + 0.5, y = (rows - 1 - row) + 0.5 is the centre of a cell.
  auto map = drawn_map({"..#", "..."});
  const char* why = nullptr;
  EXPECT_EQ(observed_cluster_cell(*map, {0.5, 0.5, 1.0, 3}, &why), (sim::Cell{1, 0}));
  EXPECT_EQ(observed_cluster_cell(*map, {2.5, 1.5, 1.0, 3}, &why), std::nullopt);  // the obstacle at (0, 2)
  EXPECT_STREQ(why, "off_the_floor");
  EXPECT_EQ(observed_cluster_cell(*map, {10.5, 0.5, 1.0, 3}, &why), std::nullopt);
  EXPECT_STREQ(why, "off_the_floor");
  EXPECT_EQ(observed_cluster_cell(*map, {0.5, 0.5, 1.0, 0}, &why), std::nullopt);
  EXPECT_STREQ(why, "bad_cluster");
  EXPECT_EQ(observed_cluster_cell(*map, {std::nan(""), 0.5, 1.0, 2}, &why), std::nullopt);
  EXPECT_STREQ(why, "bad_cluster");
}

// Round trips of 0.3 ms, 0.3 ms, 4 ms and 3 s: bucket "le 0.0005" holds the two short ones, "le
// 0.005" three, "le 2.5" still three (3 s is above every bound: only the count has it).
TEST(ServerStatus, TheRoundTripHistogramIsCumulativeAndCountsWhatIsAboveEveryBound) {
  RoundTripHistogram h;
  for (double s : {0.0003, 0.0003, 0.004, 3.0}) h.add(s);
  auto bucket = [&](double le) {
    for (std::size_t i = 0; i < h.bounds_s.size(); ++i) {
      if (h.bounds_s[i] == le) return h.buckets[i];
    }
    ADD_FAILURE() << "no bound " << le;
    return std::uint64_t{0};
  };
  EXPECT_EQ(bucket(0.00025), 0u);
  EXPECT_EQ(bucket(0.0005), 2u);
  EXPECT_EQ(bucket(0.0025), 2u);
  EXPECT_EQ(bucket(0.005), 3u);
  EXPECT_EQ(bucket(2.5), 3u);
  EXPECT_EQ(h.count, 4u);
  EXPECT_DOUBLE_EQ(h.sum_s, 3.0046);
  EXPECT_EQ(status_error(ServerStatus{}), std::nullopt);
}

TEST(ServerStatus, GoesBothWaysFieldByField) {
  ServerStatus s;
  s.run_id = 0xabcd;
  s.episode = 3;
  s.step = 41;
  s.agents_alive = 2;
  s.agents_lost = 1;
  s.steps_played = 200;
  s.steps_with_missing_actions = 4;
  s.rejected = {{"wrong_run", 5}, {"bad_action", 0}};
  s.round_trip.add(0.001);
  const msg::ServerStatus m = to_msg(s);
  EXPECT_EQ(m.rejected().size(), 2u);
  EXPECT_EQ(m.rejected()[0].reason(), "wrong_run");
  EXPECT_EQ(m.round_trip_count(), 1u);
  const ServerStatus back = from_msg(m);
  EXPECT_EQ(back.run_id, 0xabcdu);
  EXPECT_EQ(back.episode, 3u);
  EXPECT_EQ(back.step, 41u);
  EXPECT_EQ(back.agents_alive, 2u);
  EXPECT_EQ(back.agents_lost, 1u);
  EXPECT_EQ(back.steps_played, 200u);
  EXPECT_EQ(back.steps_with_missing_actions, 4u);
  EXPECT_EQ(back.rejected, s.rejected);
  EXPECT_EQ(back.round_trip.bounds_s, s.round_trip.bounds_s);
  EXPECT_EQ(back.round_trip.buckets, s.round_trip.buckets);
  EXPECT_DOUBLE_EQ(back.round_trip.sum_s, 0.001);
}

TEST(ServerStatus, AStatusAnObserverCannotShowIsRefusedWithItsReason) {
  ServerStatus ok;
  ok.round_trip.add(0.01);
  ASSERT_EQ(status_error(ok), std::nullopt);
  auto with = [&](auto change) {
    ServerStatus s = ok;
    change(s);
    return status_error(s).value_or("");
  };
  EXPECT_NE(with([](ServerStatus& s) { s.rejected.assign(65, {"x", 1}); }).find("65 rejection reasons"), std::string::npos);
  EXPECT_NE(with([](ServerStatus& s) { s.rejected = {{"bad\nline", 1}}; }).find("not a name"), std::string::npos);
  EXPECT_NE(with([](ServerStatus& s) { s.round_trip.buckets.pop_back(); }).find("bounds but"), std::string::npos);
  EXPECT_NE(with([](ServerStatus& s) { std::swap(s.round_trip.bounds_s[0], s.round_trip.bounds_s[1]); }).find("bound 1"),
            std::string::npos);
  EXPECT_NE(with([](ServerStatus& s) { s.round_trip.buckets[0] = 5; }).find("not cumulative"), std::string::npos);
  EXPECT_NE(with([](ServerStatus& s) { s.round_trip.count = 0; }).find("not cumulative"), std::string::npos);
}

}  // namespace
}  // namespace railsan::protocol
