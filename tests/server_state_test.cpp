// The server's state file: a saved state loads back field for field (the heatmap bit for bit), an
// episode restored from it continues exactly as the original, every kind of broken file is refused
// with a CheckpointError naming the file, a resume of another run is named field by field, and a
// failed save leaves the previous state whole.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "checkpoint/framing.h"
#include "checkpoint/server_state.h"
#include "episode_snapshot_support.h"
#include "protocol/codec.h"
#include "scratch_dir.h"
#include "server_state.pb.h"

namespace railsan::checkpoint {
namespace {
using test::ScratchDir;

constexpr std::uint64_t kSeed = 11;

sim::Episode episode_after(int steps) {
  sim::Episode ep(test::snapshot_station(), test::moving_crowd_world(), test::mixed_team(), kSeed);
  test::ActionScript script(300);
  test::play(ep, script, steps);
  EXPECT_EQ(ep.steps_taken(), steps);
  return ep;
}

Fingerprint fingerprint() {
  return {protocol::map_hash(*test::snapshot_station()), 7, config_digest(test::moving_crowd_world()), 20, 3, "sim", 4};
}

// Every field away from its default.
ServerState full_state(const sim::Episode& ep) {
  ServerState s;
  s.fingerprint = fingerprint();
  s.next_episode = 5;
  s.in_episode = true;
  s.team = {42, 7, 1000, 3};
  s.episode = ep.snapshot();
  s.total_reward = -123.456789012345;
  s.robot_returns = {-61.25, 0.1, -2.0 / 3.0, std::numeric_limits<double>::denorm_min()};
  s.episodes_done = 2;
  s.episodes_csv_bytes = 345;
  s.steps_csv_bytes = std::uint64_t{5} << 33;  // past 32 bits
  s.timeline_csv_bytes = 6789;
  s.finished = true;
  s.counters = {{"agents_lost", 2}, {"rejected.bad_hash", 17}, {"big", std::numeric_limits<std::uint64_t>::max()}};
  return s;
}

void write_bytes(const std::filesystem::path& file, const std::string& bytes) {
  std::ofstream(file, std::ios::binary | std::ios::trunc).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

TEST(ServerState, RoundTripKeepsEveryField) {
  ScratchDir dir("srvstate");
  const sim::Episode ep = episode_after(29);
  const ServerState saved = full_state(ep);
  save_server_state(dir / "state", saved);
  const ServerState loaded = load_server_state(dir / "state", *test::snapshot_station());
  EXPECT_EQ(loaded.fingerprint, saved.fingerprint);
  EXPECT_EQ(loaded.next_episode, 5);
  EXPECT_TRUE(loaded.in_episode);
  EXPECT_EQ(loaded.team, saved.team);
  test::expect_same_snapshot(loaded.episode, saved.episode);
  EXPECT_EQ(test::bits(loaded.total_reward), test::bits(saved.total_reward));
  ASSERT_EQ(loaded.robot_returns.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_EQ(test::bits(loaded.robot_returns[k]), test::bits(saved.robot_returns[k]));
  EXPECT_EQ(loaded.episodes_done, 2);
  EXPECT_EQ(loaded.episodes_csv_bytes, 345u);
  EXPECT_EQ(loaded.steps_csv_bytes, std::uint64_t{5} << 33);
  EXPECT_EQ(loaded.timeline_csv_bytes, 6789u);
  EXPECT_TRUE(loaded.finished);
  EXPECT_EQ(loaded.counters, saved.counters);
}

TEST(ServerState, TheHeatmapComesBackBitForBitEvenInItsLowestBits) {
  ScratchDir dir("srvstate");
  const sim::Episode ep = episode_after(3);
  ServerState s = full_state(ep);
  // Values a decimal or quantised encoding would not keep: the smallest subnormal, the float just
  // below 1, a value with all mantissa bits set.
  s.episode.priority(0, 0) = std::numeric_limits<float>::denorm_min();
  s.episode.priority(0, 1) = std::nextafter(1.0f, 0.0f);
  s.episode.priority(0, 2) = std::bit_cast<float>(0x3effffffu);
  save_server_state(dir / "state", s);
  const ServerState loaded = load_server_state(dir / "state", *test::snapshot_station());
  EXPECT_TRUE(test::same_bits(loaded.episode.priority, s.episode.priority));
  EXPECT_EQ(std::bit_cast<std::uint32_t>(loaded.episode.priority(0, 2)), 0x3effffffu);
}

TEST(ServerState, BetweenEpisodesNoEpisodeIsStored) {
  ScratchDir dir("srvstate");
  ServerState s = full_state(episode_after(2));
  s.in_episode = false;
  save_server_state(dir / "state", s);
  const ServerState loaded = load_server_state(dir / "state", *test::snapshot_station());
  EXPECT_FALSE(loaded.in_episode);
  EXPECT_TRUE(loaded.episode.priority.empty());
  EXPECT_TRUE(loaded.episode.robots.empty());
  EXPECT_EQ(loaded.team, s.team);
  // Far smaller than with the 16 x 24 heatmap and wake (5 bytes a cell).
  EXPECT_LT(std::filesystem::file_size(dir / "state"), 300u);
}

TEST(ServerState, AnEpisodeRestoredFromALoadedStateContinuesBitForBit) {
  ScratchDir dir("srvstate");
  // Step 29: the first step after the resume both spreads and is a WiFi update.
  sim::Episode original = episode_after(29);
  save_server_state(dir / "state", full_state(original));
  const ServerState loaded = load_server_state(dir / "state", *test::snapshot_station());
  sim::Episode resumed = sim::Episode::restore(test::snapshot_station(), test::moving_crowd_world(), loaded.episode);
  EXPECT_EQ(test::expect_same_continuation(original, resumed, 400, 60), 60);
}

TEST(ServerState, ASuccessfulSaveLeavesNoTemporaryFile) {
  ScratchDir dir("srvstate");
  const ServerState s = full_state(episode_after(2));
  save_server_state(dir / "run" / "state", s);  // creates the folder
  save_server_state(dir / "run" / "state", s);  // and replaces the file
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir / "run")) names.push_back(e.path().filename().string());
  EXPECT_EQ(names, std::vector<std::string>{"state"});
}

TEST(ServerState, AFailedSaveLeavesThePreviousStateWhole) {
  ScratchDir dir("srvstate");
  ServerState s = full_state(episode_after(2));
  save_server_state(dir / "state", s);
  const std::string before = test::read_file(dir / "state");
  // The temporary name is taken by a folder that cannot be removed: the write fails.
  std::filesystem::create_directories(dir / "state.tmp" / "occupied");
  s.next_episode = 6;
  try {
    save_server_state(dir / "state", s);
    ADD_FAILURE() << "saved over a blocked temporary file";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("state.tmp"), std::string::npos) << e.what();
  }
  EXPECT_EQ(test::read_file(dir / "state"), before);
  EXPECT_EQ(load_server_state(dir / "state", *test::snapshot_station()).next_episode, 5);
}

TEST(ServerState, AHeatmapAndWakeOfDifferentSizesAreNotSaved) {
  ScratchDir dir("srvstate");
  ServerState s = full_state(episode_after(2));
  s.episode.wake = cv::Mat1b(3, 3, uchar{0});
  EXPECT_THROW(save_server_state(dir / "state", s), CheckpointError);
  EXPECT_FALSE(std::filesystem::exists(dir / "state"));
}

// Loads `file` and expects a CheckpointError naming the file and holding `expected`.
void expect_refused(const std::filesystem::path& file, const std::string& expected,
                    const sim::StationMap& map = *test::snapshot_station()) {
  try {
    load_server_state(file, map);
    ADD_FAILURE() << "loaded " << file << " without an error";
  } catch (const CheckpointError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(expected), std::string::npos) << what;
    EXPECT_NE(what.find(file.string()), std::string::npos) << "the error names the file: " << what;
  }
}

class BrokenServerState : public ::testing::Test {
 protected:
  void SetUp() override {
    save_server_state(dir_ / "good.state", full_state(episode_after(29)));
    good_ = test::read_file(dir_ / "good.state");
    ASSERT_GT(good_.size(), 16u * 24u * 5u);
  }
  std::filesystem::path with(const std::string& name, const std::string& bytes) {
    write_bytes(dir_ / name, bytes);
    return dir_ / name;
  }
  // A well-framed file around `message`.
  std::filesystem::path framed(const std::string& name, const pb::ServerState& message) {
    framing::write_framed(dir_ / name, framing::kServerStateFile, kServerStateSchemaVersion, message);
    return dir_ / name;
  }
  pb::ServerState good_message() const {
    pb::ServerState m;
    EXPECT_TRUE(m.ParseFromString(good_.substr(24, good_.size() - 32)));
    return m;
  }
  ScratchDir dir_{"srvstate"};
  std::string good_;
};

// The moving crowd's group sizes (case study 2's deposit) are saved; a state written before groups
// had a size holds one person in each.
TEST_F(BrokenServerState, GroupSizesAreKeptAndAStateWithoutThemHoldsOnePersonEach) {
  pb::ServerState m = good_message();
  ASSERT_GE(m.episode().crowd().clusters_size(), 2);
  m.mutable_episode()->mutable_crowd()->mutable_clusters(0)->set_people(7);
  m.mutable_episode()->mutable_crowd()->mutable_clusters(1)->set_people(2);
  const ServerState sized = load_server_state(framed("sized.state", m), *test::snapshot_station());
  EXPECT_EQ(sized.episode.crowd.clusters[0].people, 7);
  EXPECT_EQ(sized.episode.crowd.clusters[1].people, 2);
  for (pb::Cluster& k : *m.mutable_episode()->mutable_crowd()->mutable_clusters()) k.clear_people();
  const ServerState older = load_server_state(framed("older.state", m), *test::snapshot_station());
  for (const sim::Cluster& k : older.episode.crowd.clusters) EXPECT_EQ(k.people, 1);
}

// The robots' returns: a state written before they were kept holds none; a forged one holds too
// many, or a number that is not one.
TEST_F(BrokenServerState, RobotReturnsAreAsManyAsTheTeamAndFiniteOrAbsent) {
  pb::ServerState m = good_message();
  m.clear_robot_returns();
  EXPECT_TRUE(load_server_state(framed("older.state", m), *test::snapshot_station()).robot_returns.empty());
  m = good_message();
  m.add_robot_returns(1.0);
  expect_refused(framed("five.state", m), "5 robots' returns for a team of 4");
  m = good_message();
  m.set_robot_returns(2, std::nan(""));
  expect_refused(framed("nan.state", m), "a robot's return is nan");
  m = good_message();
  m.set_total_reward(-std::numeric_limits<double>::infinity());
  expect_refused(framed("inf.state", m), "the episode's total reward is -inf");
}

TEST_F(BrokenServerState, MissingFile) { expect_refused(dir_ / "absent.state", "cannot read the server state"); }

TEST_F(BrokenServerState, TruncatedAtAnyLength) {
  expect_refused(with("t0.state", ""), "not a railsan server state (only 0 bytes)");
  expect_refused(with("t5.state", good_.substr(0, 5)), "not a railsan server state (only 5 bytes)");
  for (std::size_t n : {std::size_t{8}, std::size_t{12}, std::size_t{24}, std::size_t{31}, std::size_t{40},
                        good_.size() / 2, good_.size() - 8, good_.size() - 1}) {
    expect_refused(with("cut" + std::to_string(n), good_.substr(0, n)), "truncated");
  }
  expect_refused(with("long.state", good_ + "x"), "extra bytes");
}

TEST_F(BrokenServerState, AFlippedPayloadByteFailsTheChecksum) {
  for (std::size_t at : {std::size_t{24}, good_.size() / 2, good_.size() - 9}) {
    std::string bad = good_;
    bad[at] = static_cast<char>(bad[at] ^ 0x01);
    expect_refused(with("flip" + std::to_string(at), bad), "does not match its checksum");
  }
}

TEST_F(BrokenServerState, AnotherMagic) {
  std::string bad = good_;
  bad.replace(0, 8, "RSCKPT\r\n");
  expect_refused(with("ckpt.state", bad), "is not a railsan server state (it is a checkpoint)");
  bad.replace(0, 8, "RSNSTATX");
  expect_refused(with("other.state", bad), "is not a railsan server state");
}

TEST_F(BrokenServerState, AnotherSchemaVersion) {
  std::string bad = good_;
  bad[8] = 2;
  expect_refused(with("v2.state", bad), "schema version 2; this railsan reads version 1");
}

TEST_F(BrokenServerState, APayloadThatDoesNotParse) {
  const std::string payload = "\x0a\xff\xff";  // field 1, a length that never ends
  std::string data = "RSSTAT\r\n";
  framing::put_le(data, kServerStateSchemaVersion, 4);
  framing::put_le(data, 0, 4);
  framing::put_le(data, payload.size(), 8);
  data += payload;
  framing::put_le(data, framing::fnv1a(payload), 8);
  expect_refused(with("garbage.state", data), "the server state payload does not parse");
}

TEST_F(BrokenServerState, AGridForAnotherMapSize) {
  expect_refused(dir_ / "good.state", "the saved episode's heatmap is 16 x 24, the map drawn is 16 x 25",
                 *test::open_map(16, 25));
  expect_refused(dir_ / "good.state", "the saved episode's heatmap is 16 x 24, the map drawn is 24 x 16",
                 *test::open_map(24, 16));
}

TEST_F(BrokenServerState, GridBytesThatDoNotFitTheirSize) {
  pb::ServerState m = good_message();
  m.mutable_episode()->mutable_priority()->pop_back();
  expect_refused(framed("short.state", m), "the saved heatmap holds 1535 bytes and the wake 384");
  m = good_message();
  m.mutable_episode()->mutable_wake()->push_back('\0');
  expect_refused(framed("wake.state", m), "the saved heatmap holds 1536 bytes and the wake 385");
}

TEST_F(BrokenServerState, InconsistentEpisodeParts) {
  pb::ServerState m = good_message();
  m.mutable_episode()->mutable_crowd()->mutable_rng_state()->RemoveLast();
  expect_refused(framed("rng.state", m), "the crowd's random state has 3 words, not 4");
  m = good_message();
  m.clear_episode();
  expect_refused(framed("none.state", m), "in an episode but holds none");
  m = good_message();
  m.set_in_episode(false);
  expect_refused(framed("extra.state", m), "holds an episode but is not in one");
  m = good_message();
  m.set_schema_version(3);
  expect_refused(framed("payload.state", m), "payload schema version 3 does not match its header");
}

TEST(Fingerprint, TheSameRunMatches) { EXPECT_EQ(fingerprint_mismatch(fingerprint(), fingerprint()), std::nullopt); }

TEST(Fingerprint, EachFieldIsNamed) {
  const Fingerprint saved = fingerprint();
  auto expect_named = [&](Fingerprint now, const std::string& expected) {
    const auto message = fingerprint_mismatch(saved, now);
    ASSERT_TRUE(message.has_value()) << expected;
    EXPECT_NE(message->find(expected), std::string::npos) << *message;
  };
  Fingerprint now = saved;
  now.run_seed = 8;
  expect_named(now, "the run seed is 7 in the saved state, 8 now");
  now = saved;
  now.map_hash ^= 1;
  expect_named(now, "the map hash is 0x");
  now = saved;
  now.config_digest = 0x12;
  expect_named(now, "the simulation config digest is 0x");
  expect_named(now, ", 0x0000000000000012 now");
  now = saved;
  now.episodes = 21;
  expect_named(now, "the number of episodes is 20 in the saved state, 21 now");
  now = saved;
  now.first_episode = 0;
  expect_named(now, "the first episode is 3 in the saved state, 0 now");
  now = saved;
  now.crowd_mode = "wifi";
  expect_named(now, "the crowd mode is \"sim\" in the saved state, \"wifi\" now");
  now = saved;
  now.team_size = 8;
  expect_named(now, "the team size is 4 in the saved state, 8 now");
  // Two differences: the first in the declaration order is named.
  now = saved;
  now.team_size = 8;
  now.run_seed = 9;
  expect_named(now, "the run seed");
}

TEST(ConfigDigest, EqualConfigsAgreeAndEveryFieldCounts) {
  const sim::SimConfig base = test::moving_crowd_world();
  EXPECT_EQ(config_digest(base), config_digest(test::moving_crowd_world()));
  sim::SimConfig copy = base;
  for (const sim::ConfigField& f : sim::config_fields(copy)) {
    sim::SimConfig changed = base;
    for (const sim::ConfigField& g : sim::config_fields(changed)) {
      if (g.key != f.key) continue;
      if (auto* d = std::get_if<double*>(&g.value)) **d = std::nextafter(**d, 2.0);  // one ulp
      if (auto* i = std::get_if<int*>(&g.value)) **i += 1;
      if (auto* b = std::get_if<bool*>(&g.value)) **b = !**b;
    }
    EXPECT_NE(config_digest(changed), config_digest(base)) << f.key;
  }
}

}  // namespace
}  // namespace railsan::checkpoint
