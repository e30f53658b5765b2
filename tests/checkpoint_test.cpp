// Checkpoints: a saved learner loads back bit for bit and continues exactly as the original would;
// weights-only checkpoints act the same; every kind of broken file is refused with a clear error
// and leaves the learner untouched.
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "checkpoint.pb.h"
#include "checkpoint/checkpoint.h"
#include "checkpoint/framing.h"
#include "protocol/codec.h"
#include "scratch_dir.h"
#include "base/rng.h"
#include "sim_test_support.h"

namespace railsan::checkpoint {
namespace {
using dqn::DqnLearner;
using test::ScratchDir;

constexpr int kRows = 12, kCols = 14, kFootprint = 1;

std::shared_ptr<const sim::StationMap> station() {
  static const auto map = test::drawn_map({
      "..............",
      "..............",
      "...##.........",
      "...##.........",
      "..............",
      "........###...",
      "..............",
      "..............",
      ".....#........",
      ".....#........",
      "..............",
      "..............",
  });
  return map;
}

dqn::DqnConfig config() {
  dqn::DqnConfig c = dqn::small_preset();
  c.learn_start = 40;
  c.replay_capacity = 64;  // small enough to wrap around in the test
  c.target_sync_every = 7;
  return c;
}

std::unique_ptr<DqnLearner> learner(std::uint64_t seed, dqn::DqnConfig c = config()) {
  return std::make_unique<DqnLearner>(c, dqn::build_encoder(c, station(), kFootprint), seed);
}

// A reproducible stream of observations: random priority maps, random free cells (and as many
// teammates' cells as asked for).
class World {
 public:
  explicit World(std::uint64_t seed, int mates = 0) : rng_(seed), mates_(mates) {}
  dqn::RawObservation next() {
    cv::Mat1f p(kRows, kCols);
    for (int r = 0; r < kRows; ++r)
      for (int c = 0; c < kCols; ++c) p(r, c) = static_cast<float>(rng_.uniform01());
    dqn::RawObservation o{std::make_shared<const std::vector<std::uint16_t>>(protocol::quantize_priority(p)), free_cell()};
    for (int k = 0; k < mates_; ++k) o.mates.push_back(free_cell());
    return o;
  }
  float reward() { return rng_.uniform01() < 0.3 ? static_cast<float>(rng_.uniform01()) : -2.0f; }

 private:
  sim::Cell free_cell() {
    sim::Cell cell;
    do {
      cell = {static_cast<int>(rng_.below(kRows)), static_cast<int>(rng_.below(kCols))};
    } while (!station()->free(cell.row, cell.col));
    return cell;
  }
  base::Rng rng_;
  int mates_;
};

// Plays n steps: act (exploring), observe a transition. Returns the actions taken and the losses.
struct Trace {
  std::vector<int> actions;
  std::vector<double> losses;
};
Trace play(DqnLearner& l, World& w, int n) {
  Trace t;
  dqn::RawObservation s = w.next();
  for (int i = 0; i < n; ++i) {
    const int a = l.act(s, true);
    dqn::RawObservation s2 = w.next();
    const bool done = i % 25 == 24;
    if (l.observe({s, a, w.reward(), s2, done})) t.losses.push_back(l.last_loss());
    t.actions.push_back(a);
    s = std::move(s2);
  }
  return t;
}

std::vector<float> flat(nn::Network& net) {
  std::vector<float> v;
  for (nn::Param* p : net.params()) v.insert(v.end(), p->value.data(), p->value.data() + p->value.size());
  return v;
}

Provenance provenance() { return {3, "drawn", kRows, kCols, 0x1234, 17, ""}; }

void write_bytes(const std::filesystem::path& f, const std::string& bytes) {
  std::ofstream(f, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

TEST(Checkpoint, FullRoundTripRestoresEveryPartOfTheLearner) {
  ScratchDir dir("ckpt");
  auto a = learner(1);
  World w(9);
  play(*a, w, 146);  // past learn_start, several target syncs, the replay wrapped
  ASSERT_GT(a->train_steps(), 10);
  ASSERT_NE(a->train_steps() % 7, 0);  // between two syncs: the target lags the main network
  save(dir / "a.ckpt", *a, kFootprint, provenance());

  auto b = learner(2);  // other seed: other weights, other random state
  ASSERT_NE(flat(a->main_network()), flat(b->main_network()));
  const Provenance p = load(dir / "a.ckpt", *b, kFootprint);
  EXPECT_EQ(p.agent_id, 3u);
  EXPECT_EQ(p.station, "drawn");
  EXPECT_EQ(p.episodes, 17u);
  EXPECT_EQ(p.map_hash, 0x1234u);
  EXPECT_FALSE(p.created_at.empty());
  EXPECT_EQ(flat(b->main_network()), flat(a->main_network()));
  EXPECT_EQ(flat(b->target_network()), flat(a->target_network()));
  EXPECT_NE(flat(a->target_network()), flat(a->main_network()));  // the target lags: both really stored
  const auto sa = a->snapshot(true), sb = b->snapshot(true);
  EXPECT_GT(sa.adam_steps, 0);
  EXPECT_EQ(sb.adam_steps, sa.adam_steps);
  ASSERT_EQ(sb.adam_m.size(), sa.adam_m.size());
  for (std::size_t i = 0; i < sa.adam_m.size(); ++i) {
    EXPECT_EQ(sb.adam_m[i], sa.adam_m[i]);
    EXPECT_EQ(sb.adam_v[i], sa.adam_v[i]);
  }
  EXPECT_EQ(sb.rng, sa.rng);
  EXPECT_EQ(b->env_steps(), a->env_steps());
  EXPECT_EQ(b->train_steps(), a->train_steps());
  EXPECT_EQ(b->last_loss(), a->last_loss());
}

// The learner owns its state: snapshot() gives every part, restore() takes it back whole or not at all.
TEST(LearnerState, RestoreOfASnapshotContinuesExactlyAndABadOneChangesNothing) {
  auto a = learner(1);
  World wa(9);
  play(*a, wa, 90);
  const DqnLearner::State saved = a->snapshot(true);
  ASSERT_EQ(saved.main.size(), a->main_network().params().size());
  EXPECT_EQ(saved.env_steps, 90);
  EXPECT_EQ(saved.train_steps, a->train_steps());
  EXPECT_NE(saved.rng, (std::array<std::uint64_t, 4>{}));

  // Another learner given the snapshot acts exactly as the first: the same weights and the same
  // exploration stream (its replay is not part of the state: checkpoint::save_replay keeps that).
  auto b = learner(2);
  b->restore(saved);
  World w(4);
  std::vector<int> acts_a, acts_b;
  for (int i = 0; i < 60; ++i) {
    const dqn::RawObservation o = w.next();
    acts_a.push_back(a->act(o, true));
    acts_b.push_back(b->act(o, true));
  }
  EXPECT_EQ(acts_b, acts_a);
  EXPECT_EQ(b->snapshot(true).rng, a->snapshot(true).rng);

  // A tensor of another shape, a missing tensor, an all-zero random state, negative counters:
  // refused, naming the part, and the learner keeps what it had.
  auto c = learner(3);
  const std::vector<float> before = flat(c->main_network());
  auto refused = [&](DqnLearner::State s, const std::string& what) {
    try {
      c->restore(std::move(s));
      ADD_FAILURE() << "restored a state with " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
    EXPECT_EQ(flat(c->main_network()), before);
    EXPECT_EQ(c->env_steps(), 0);
  };
  DqnLearner::State s = saved;
  s.main[0] = nn::Matrix(s.main[0].rows() + 1, s.main[0].cols());
  refused(s, "main tensor 0");
  s = saved;
  s.adam_v.pop_back();
  refused(s, "adam_v holds");
  s = saved;
  s.rng = {};
  refused(s, "random state");
  s = saved;
  s.env_steps = -1;
  refused(s, "negative step counters");

  // Weights only: the target becomes a copy of main and Adam starts afresh.
  DqnLearner::State weights = a->snapshot(false);
  EXPECT_TRUE(weights.target.empty());
  EXPECT_TRUE(weights.adam_m.empty());
  c->restore(weights);
  EXPECT_EQ(flat(c->main_network()), flat(a->main_network()));
  EXPECT_EQ(flat(c->target_network()), flat(a->main_network()));
  EXPECT_EQ(c->snapshot(true).adam_steps, 0);
  EXPECT_EQ(c->env_steps(), a->env_steps());
}

TEST(Checkpoint, ResumedLearnerTakesTheSameNextActionsAndLossesAsTheOriginal) {
  ScratchDir dir("ckpt");
  auto a = learner(1);
  World w(9);
  play(*a, w, 150);
  save(dir / "a.ckpt", *a, kFootprint, provenance());
  save_replay(dir / "a.replay", a->replay(), kRows, kCols);

  auto b = learner(5);
  load(dir / "a.ckpt", *b, kFootprint);
  load_replay(dir / "a.replay", b->replay(), kRows, kCols);
  ASSERT_EQ(b->replay().slots(), a->replay().slots());
  ASSERT_EQ(b->replay().next_slot(), a->replay().next_slot());

  World wa(33), wb(33);
  const Trace ta = play(*a, wa, 200);
  const Trace tb = play(*b, wb, 200);
  EXPECT_EQ(tb.actions, ta.actions);
  EXPECT_EQ(tb.losses, ta.losses);
  ASSERT_GT(ta.losses.size(), 40u);
  EXPECT_EQ(flat(b->main_network()), flat(a->main_network()));
}

TEST(Checkpoint, WithoutTheReplayTheResumeDiffersOnlyInWhatItSamples) {
  // The replay is a separate file: a checkpoint alone resumes weights, optimiser and counters, and
  // the learner refills an empty buffer. (Shows the replay file is what makes the resume exact.)
  ScratchDir dir("ckpt");
  auto a = learner(1);
  World w(9);
  play(*a, w, 150);
  save(dir / "a.ckpt", *a, kFootprint, provenance());
  auto b = learner(5);
  load(dir / "a.ckpt", *b, kFootprint);
  EXPECT_EQ(b->replay().size(), 0u);
  World wa(33), wb(33);
  EXPECT_NE(play(*b, wb, 200).losses, play(*a, wa, 200).losses);
}

TEST(Checkpoint, WeightsOnlyIsSmallerAndActsTheSameGreedily) {
  ScratchDir dir("ckpt");
  auto a = learner(1);
  World w(9);
  play(*a, w, 150);
  save(dir / "full.ckpt", *a, kFootprint, provenance());
  save(dir / "weights.ckpt", *a, kFootprint, provenance(), Content::weights_only);
  const auto full = std::filesystem::file_size(dir / "full.ckpt");
  const auto weights = std::filesystem::file_size(dir / "weights.ckpt");
  // Main, target and two Adam moments against main alone: about a quarter.
  EXPECT_LT(weights * 3, full);
  EXPECT_GT(weights * 5, full);

  auto b = learner(5);
  load(dir / "weights.ckpt", *b, kFootprint);
  EXPECT_EQ(flat(b->main_network()), flat(a->main_network()));
  EXPECT_EQ(flat(b->target_network()), flat(a->main_network()));  // the target starts as main
  EXPECT_EQ(b->snapshot(true).adam_steps, 0);
  EXPECT_EQ(b->env_steps(), a->env_steps());  // so exploration goes on where it was
  World wa(4), wb(4);
  for (int i = 0; i < 50; ++i) {
    const auto o = wa.next();
    wb.next();
    EXPECT_EQ(b->act(o, false), a->act(o, false));
  }

  const Info info = inspect(dir / "weights.ckpt");
  EXPECT_TRUE(info.weights_only);
  EXPECT_EQ(info.preset, "small");
  EXPECT_EQ(info.parameters, a->main_network().parameter_count());
  EXPECT_EQ(info.env_steps, a->env_steps());
  EXPECT_FALSE(inspect(dir / "full.ckpt").weights_only);
}

// Loads `file` into a fresh learner and expects an error mentioning `expected`; the learner must
// be exactly as it was before.
void expect_refused(const std::filesystem::path& file, const std::string& expected, dqn::DqnConfig c = config(),
                    int footprint = kFootprint) {
  auto b = learner(5, c);
  const auto before = flat(b->main_network());
  const auto rng_before = b->snapshot(true).rng;
  try {
    load(file, *b, footprint);
    ADD_FAILURE() << "loaded " << file << " without an error";
  } catch (const CheckpointError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(expected), std::string::npos) << what;
    EXPECT_NE(what.find(file.filename().string()), std::string::npos) << "the error names the file: " << what;
  }
  EXPECT_EQ(flat(b->main_network()), before);
  EXPECT_EQ(b->snapshot(true).rng, rng_before);
  EXPECT_EQ(b->env_steps(), 0);
}

class BrokenCheckpoint : public ::testing::Test {
 protected:
  void SetUp() override {
    auto a = learner(1);
    World w(9);
    play(*a, w, 60);
    save(dir_ / "good.ckpt", *a, kFootprint, provenance());
    good_ = test::read_file(dir_ / "good.ckpt");
    ASSERT_GT(good_.size(), 1000u);
  }
  std::filesystem::path with(const std::string& name, const std::string& bytes) {
    write_bytes(dir_ / name, bytes);
    return dir_ / name;
  }
  ScratchDir dir_{"ckpt"};
  std::string good_;
};

TEST_F(BrokenCheckpoint, MissingFile) { expect_refused(dir_ / "absent.ckpt", "cannot read"); }

TEST_F(BrokenCheckpoint, EmptyAndForeignFiles) {
  expect_refused(with("empty.ckpt", ""), "not a railsan checkpoint (only 0 bytes)");
  expect_refused(with("text.ckpt", "weights: [1, 2, 3]\n"), "not a railsan checkpoint");
}

TEST_F(BrokenCheckpoint, TruncatedAnywhere) {
  expect_refused(with("t1.ckpt", good_.substr(0, 12)), "truncated");
  expect_refused(with("t2.ckpt", good_.substr(0, 30)), "truncated");
  expect_refused(with("t3.ckpt", good_.substr(0, good_.size() / 2)), "truncated");
  expect_refused(with("t4.ckpt", good_.substr(0, good_.size() - 1)), "truncated");
  expect_refused(with("long.ckpt", good_ + "x"), "extra bytes");
}

TEST_F(BrokenCheckpoint, FlippedBytesFailTheChecksum) {
  for (std::size_t at : {std::size_t{24}, good_.size() / 3, good_.size() - 9}) {
    std::string bad = good_;
    bad[at] = static_cast<char>(bad[at] ^ 0x10);
    expect_refused(with("flip" + std::to_string(at) + ".ckpt", bad), "checksum");
  }
}

TEST_F(BrokenCheckpoint, AFileOverTwoGibibytesIsRefusedUnread) {
  const auto f = with("huge.ckpt", good_);
  std::filesystem::resize_file(f, (std::uintmax_t{1} << 31) + 4096);  // sparse: no disk space used
  expect_refused(f, "holds at most 2 GiB");
}

TEST_F(BrokenCheckpoint, AnotherSchemaVersion) {
  std::string bad = good_;
  bad[8] = 2;
  expect_refused(with("v2.ckpt", bad), "schema version 2; this railsan reads version 1");
}

TEST_F(BrokenCheckpoint, AReplaySnapshotIsNotACheckpoint) {
  auto a = learner(1);
  World w(9);
  play(*a, w, 10);
  save_replay(dir_ / "a.replay", a->replay(), kRows, kCols);
  expect_refused(dir_ / "a.replay", "it is a replay snapshot");
  dqn::ReplayBuffer r(config().replay_capacity);
  EXPECT_THROW(load_replay(dir_ / "good.ckpt", r, kRows, kCols), CheckpointError);
}

TEST_F(BrokenCheckpoint, AnotherConfigurationIsNamedField_by_Field) {
  dqn::DqnConfig other = config();
  other.gamma = 0.5;
  expect_refused(dir_ / "good.ckpt", "gamma", other);
  expect_refused(dir_ / "good.ckpt", "footprint_radius_cells", config(), 2);
  dqn::DqnConfig wider = config();
  wider.window_half = 6;  // another input shape and network
  expect_refused(dir_ / "good.ckpt", "input_shape", wider);
}

TEST_F(BrokenCheckpoint, NonFiniteWeightsAreRefused) {
  auto a = learner(1);
  a->main_network().params()[0]->value(0, 0) = std::numeric_limits<float>::quiet_NaN();
  save(dir_ / "nan.ckpt", *a, kFootprint, provenance());
  expect_refused(dir_ / "nan.ckpt", "non-finite");
}

TEST(ReplaySnapshot, RefusesAnotherCapacityOrStationAndCellsOutside) {
  ScratchDir dir("ckpt");
  auto a = learner(1);
  World w(9);
  play(*a, w, 30);
  save_replay(dir / "a.replay", a->replay(), kRows, kCols);
  dqn::ReplayBuffer other(32);
  EXPECT_THROW(load_replay(dir / "a.replay", other, kRows, kCols), CheckpointError);
  dqn::ReplayBuffer same(config().replay_capacity);
  EXPECT_THROW(load_replay(dir / "a.replay", same, kRows + 1, kCols), CheckpointError);
  EXPECT_EQ(same.size(), 0u);  // nothing half-loaded
  // Cells must lie inside the station: a buffer of a 12 x 14 map loaded as 4 x 14 (same cell
  // count, so only the cells can tell) is refused.
  const std::string text = [&] {
    try {
      load_replay(dir / "a.replay", same, 42, 4);
    } catch (const CheckpointError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  }();
  EXPECT_NE(text.find("outside"), std::string::npos) << text;
  load_replay(dir / "a.replay", same, kRows, kCols);
  EXPECT_EQ(same.size(), 30u);
}

// The stronger learners' options (dqn::DqnConfig): each, and all together, on the test's config.
std::vector<std::pair<std::string, dqn::DqnConfig>> option_configs() {
  dqn::DqnConfig nstep = config(), per = config(), dueling = config(), dirt = config(), mates = config(), all = config();
  nstep.n_step = all.n_step = 3;
  per.per_alpha = all.per_alpha = 0.6;
  dueling.dueling = all.dueling = true;
  dirt.dirt_threshold = 0.05;
  mates.teammates = true;  // small is egocentric, as fast is
  dqn::DqnConfig count = config();
  count.clean_bonus = 0.05;  // in the learner's rewards only; play() feeds the learner directly
  dqn::DqnConfig global = config(), global_mates = config();
  global.global_view = "max";
  global_mates.global_view = "mean";
  global_mates.teammates = true;
  return {{"n-step", nstep},       {"prioritized", per},  {"dueling", dueling},
          {"dirt channels", dirt}, {"teammates", mates}, {"count bonus", count},
          {"global view", global}, {"global view and teammates", global_mates}, {"all three", all}};
}

TEST(CheckpointOptions, EachOptionRoundTripsWithItsReplayAndResumesExactly) {
  for (const auto& [name, c] : option_configs()) {
    SCOPED_TRACE(name);
    ScratchDir dir("ckpt");
    auto a = learner(1, c);
    const int mates = c.teammates ? 3 : 0;
    World w(9, mates);
    play(*a, w, 150);  // ends with a done step: no n-step steps pending
    save(dir / "a.ckpt", *a, kFootprint, provenance());
    save_replay(dir / "a.replay", a->replay(), kRows, kCols);
    // Version 2 when the buffer holds priorities or horizons beyond 1 (the dueling one has neither),
    // 3 when its observations hold teammates' cells.
    EXPECT_EQ(test::read_file(dir / "a.replay")[8], c.teammates ? 3 : c.n_step > 1 || c.per_alpha > 0 ? 2 : 1);

    auto b = learner(5, c);
    load(dir / "a.ckpt", *b, kFootprint);
    load_replay(dir / "a.replay", b->replay(), kRows, kCols);
    ASSERT_EQ(b->replay().slots(), a->replay().slots());
    for (std::size_t i = 0; i < a->replay().slots(); ++i) {
      EXPECT_EQ(b->replay().slot(i).horizon, a->replay().slot(i).horizon);
      EXPECT_EQ(b->replay().slot(i).reward, a->replay().slot(i).reward);
      EXPECT_EQ(b->replay().slot(i).state.mates.size(), static_cast<std::size_t>(mates));
      EXPECT_EQ(b->replay().slot(i).state.mates, a->replay().slot(i).state.mates);
      EXPECT_EQ(b->replay().slot(i).next.mates, a->replay().slot(i).next.mates);
      if (c.per_alpha > 0) {
        EXPECT_EQ(b->replay().priority(i), a->replay().priority(i));
      }
    }
    if (c.per_alpha > 0) {
      EXPECT_EQ(b->replay().max_priority(), a->replay().max_priority());
    }
    if (c.n_step > 1) {
      int longer = 0;
      for (std::size_t i = 0; i < a->replay().slots(); ++i) longer += a->replay().slot(i).horizon > 1 ? 1 : 0;
      EXPECT_GT(longer, 0);
    }
    World wa(33, mates), wb(33, mates);
    const Trace ta = play(*a, wa, 200);
    const Trace tb = play(*b, wb, 200);
    EXPECT_EQ(tb.actions, ta.actions);
    EXPECT_EQ(tb.losses, ta.losses);
    EXPECT_EQ(flat(b->main_network()), flat(a->main_network()));
  }
}

TEST(CheckpointOptions, ADuelingCheckpointAndAPlainOneRefuseEachOtherNamingBoth) {
  ScratchDir dir("ckpt");
  dqn::DqnConfig dueling = config();
  dueling.dueling = true;
  auto d = learner(1, dueling);
  auto p = learner(1);
  save(dir / "dueling.ckpt", *d, kFootprint, provenance());
  save(dir / "plain.ckpt", *p, kFootprint, provenance());
  expect_refused(dir / "dueling.ckpt", "holds a dueling network and this agent's is plain");
  expect_refused(dir / "dueling.ckpt", "Dueling(V: 800 -> 128 -> 1");  // the checkpoint's architecture
  expect_refused(dir / "plain.ckpt", "holds a plain network and this agent's is dueling", dueling);
  expect_refused(dir / "plain.ckpt", "Linear(800 -> 128) | ReLU | Linear(128 -> 8)", dueling);
  // The other options differ field by field.
  dqn::DqnConfig nstep = config(), per = config();
  nstep.n_step = 3;
  per.per_alpha = 0.6;
  expect_refused(dir / "plain.ckpt", "n_step", nstep);
  expect_refused(dir / "plain.ckpt", "per_alpha", per);
  // The dirt channels: another hyperparameter and another input shape (6 channels, not 4).
  dqn::DqnConfig dirt = config();
  dirt.dirt_threshold = 0.05;
  expect_refused(dir / "plain.ckpt", "dirt_threshold", dirt);
  auto with_dirt = learner(1, dirt);
  save(dir / "dirt.ckpt", *with_dirt, kFootprint, provenance());
  expect_refused(dir / "dirt.ckpt", "dirt_threshold");
  // The teammate channels, likewise (6 channels, not 4).
  dqn::DqnConfig ego = config(), mates = config();
  mates.teammates = true;
  auto plain_ego = learner(1, ego);
  save(dir / "ego.ckpt", *plain_ego, kFootprint, provenance());
  expect_refused(dir / "ego.ckpt", "teammates", mates);
  auto with_mates = learner(1, mates);
  save(dir / "mates.ckpt", *with_mates, kFootprint, provenance());
  expect_refused(dir / "mates.ckpt", "teammates", ego);
  load(dir / "mates.ckpt", *learner(2, mates), kFootprint);  // and its own kind loads
  // The global view: another hyperparameter and 3 channels more; mean and max refuse each other.
  dqn::DqnConfig global_mean = config(), global_max = config();
  global_mean.global_view = "mean";
  global_max.global_view = "max";
  expect_refused(dir / "ego.ckpt", "global_view", global_mean);
  auto with_global = learner(1, global_mean);
  save(dir / "global.ckpt", *with_global, kFootprint, provenance());
  expect_refused(dir / "global.ckpt", "global_view", ego);
  expect_refused(dir / "global.ckpt", "global_view", global_max);
  load(dir / "global.ckpt", *learner(2, global_mean), kFootprint);
  // The count bonus, and its threshold, likewise (the same network: only the fields tell).
  dqn::DqnConfig count = config(), other_threshold = config();
  count.clean_bonus = other_threshold.clean_bonus = 0.05;
  other_threshold.clean_bonus_threshold = 0.1;
  expect_refused(dir / "plain.ckpt", "clean_bonus", count);
  auto with_bonus = learner(1, count);
  save(dir / "count.ckpt", *with_bonus, kFootprint, provenance());
  expect_refused(dir / "count.ckpt", "clean_bonus");
  expect_refused(dir / "count.ckpt", "clean_bonus_threshold", other_threshold);
  load(dir / "count.ckpt", *learner(2, count), kFootprint);
}

TEST(CheckpointOptions, ReplayFilesOfEitherVersionLoadIntoEitherKindOfBuffer) {
  ScratchDir dir("ckpt");
  auto plain = learner(1);
  World w(9);
  play(*plain, w, 30);
  save_replay(dir / "v1.replay", plain->replay(), kRows, kCols);
  ASSERT_EQ(test::read_file(dir / "v1.replay")[8], 1);  // as before the options existed
  // A prioritized buffer from a file without priorities: every slot at 1.
  dqn::ReplayBuffer prioritized(config().replay_capacity, 0.6);
  load_replay(dir / "v1.replay", prioritized, kRows, kCols);
  ASSERT_EQ(prioritized.slots(), 30u);
  for (std::size_t i = 0; i < 30; ++i) EXPECT_EQ(prioritized.priority(i), 1.0);
  EXPECT_EQ(prioritized.max_priority(), 1.0);

  dqn::DqnConfig per = config();
  per.per_alpha = 0.6;
  per.n_step = 2;
  auto a = learner(1, per);
  World w2(9);
  play(*a, w2, 150);
  int updated = 0;
  for (std::size_t i = 0; i < a->replay().slots(); ++i) updated += a->replay().priority(i) != 1.0 ? 1 : 0;
  ASSERT_GT(updated, 0);  // training steps have set priorities of their own
  save_replay(dir / "v2.replay", a->replay(), kRows, kCols);
  // A uniform buffer ignores the priorities and keeps the horizons.
  dqn::ReplayBuffer uniform(config().replay_capacity);
  load_replay(dir / "v2.replay", uniform, kRows, kCols);
  ASSERT_EQ(uniform.slots(), a->replay().slots());
  for (std::size_t i = 0; i < uniform.slots(); ++i) EXPECT_EQ(uniform.slot(i).horizon, a->replay().slot(i).horizon);
  EXPECT_FALSE(uniform.prioritized());

  std::string bad = test::read_file(dir / "v2.replay");
  bad[8] = 4;
  write_bytes(dir / "v4.replay", bad);
  try {
    load_replay(dir / "v4.replay", uniform, kRows, kCols);
    ADD_FAILURE() << "loaded a version 4 replay";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("schema version 4; this railsan reads version 1 to 3"), std::string::npos)
        << e.what();
  }
}

// A learner with teammate channels after `steps` steps of a World with `mates` teammates.
std::unique_ptr<DqnLearner> played_with_teammates(int mates, int steps) {
  dqn::DqnConfig c = config();
  c.teammates = true;
  auto l = learner(1, c);
  World w(9, mates);
  play(*l, w, steps);
  return l;
}

// Version 3: the teammates' cells of each observation, which a buffer without teammate channels
// keeps too (it ignores them). Cells off the station and lists that are not row, col pairs are
// refused with the transition named.
TEST(CheckpointOptions, TeammatesCellsRoundTripInAVersion3ReplayAndBrokenOnesAreRefused) {
  ScratchDir dir("ckpt");
  const auto a = played_with_teammates(2, 30);
  save_replay(dir / "v3.replay", a->replay(), kRows, kCols);
  ASSERT_EQ(test::read_file(dir / "v3.replay")[8], 3);
  dqn::ReplayBuffer uniform(config().replay_capacity);
  load_replay(dir / "v3.replay", uniform, kRows, kCols);
  ASSERT_EQ(uniform.slots(), 30u);
  for (std::size_t i = 0; i < 30; ++i) {
    ASSERT_EQ(uniform.slot(i).state.mates.size(), 2u);
    EXPECT_EQ(uniform.slot(i).state.mates, a->replay().slot(i).state.mates);
    EXPECT_EQ(uniform.slot(i).next.mates, a->replay().slot(i).next.mates);
  }
  // One transition whose robot stands in column 0 and whose teammate stands in column 10: as a
  // 42 x 4 station (the same cell count), only the teammate is off it.
  const auto q = std::make_shared<const std::vector<std::uint16_t>>(static_cast<std::size_t>(kRows * kCols), 0);
  dqn::ReplayBuffer one(config().replay_capacity);
  one.add({{q, {0, 0}, {{1, 10}}}, 3, -2.0f, {q, {1, 0}, {{1, 2}}}, false});
  save_replay(dir / "mate-off.replay", one, kRows, kCols);
  dqn::ReplayBuffer other(config().replay_capacity);
  try {
    load_replay(dir / "mate-off.replay", other, 42, 4);
    ADD_FAILURE() << "loaded a teammate off the station";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("transition 0 has cell (1, 10) outside the 42 x 4 station"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(other.size(), 0u);
}

// Forged snapshots (a valid frame around an edited payload): teammates in a version 2 file, and a
// teammate list that is not row, col pairs, each refused naming what is wrong.
TEST(CheckpointOptions, ForgedTeammatesAreRefused) {
  ScratchDir dir("ckpt");
  const auto a = played_with_teammates(1, 5);
  save_replay(dir / "v3.replay", a->replay(), kRows, kCols);
  std::uint32_t version = 0;
  pb::ReplaySnapshot s;
  ASSERT_TRUE(s.ParseFromString(framing::read_framed(dir / "v3.replay", framing::kReplayFile, 1, 3, &version)));
  ASSERT_EQ(version, 3u);
  auto refused = [&](const pb::ReplaySnapshot& forged, std::uint32_t v, const std::string& expected) {
    framing::write_framed(dir / "forged.replay", framing::kReplayFile, v, forged);
    dqn::ReplayBuffer b(config().replay_capacity);
    try {
      load_replay(dir / "forged.replay", b, kRows, kCols);
      ADD_FAILURE() << "loaded: " << expected;
    } catch (const CheckpointError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
    EXPECT_EQ(b.size(), 0u);
  };
  pb::ReplaySnapshot v2 = s;
  v2.set_schema_version(2);
  refused(v2, 2, "transition 0 has teammates' cells in a version 2 replay");
  pb::ReplaySnapshot odd = s;
  odd.mutable_items(2)->add_next_mates(4);
  refused(odd, 3, "transition 2 has 3 next_mates values; expected row, col pairs");
  pb::ReplaySnapshot crowd = s;
  for (int k = 0; k < 2 * 254; ++k) crowd.mutable_items(1)->add_state_mates(0);
  refused(crowd, 3, "for at most 253 teammates");
}

}  // namespace
}  // namespace railsan::checkpoint
