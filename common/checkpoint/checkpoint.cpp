#include "checkpoint/checkpoint.h"

#include <array>
#include <chrono>
#include <cmath>
#include <ctime>
#include <map>
#include <sstream>
#include <unordered_map>

#include <fmt/format.h>
#include <google/protobuf/util/message_differencer.h>

#include "checkpoint.pb.h"
#include "checkpoint/framing.h"
#include "protocol/codec.h"

namespace railsan::checkpoint {
namespace {
namespace fs = std::filesystem;

using framing::get_le;
using framing::put_le;
using framing::write_framed;

// The longest n-step horizon a replay file may hold (far beyond any useful n).
constexpr int kMaxHorizon = 1000;
// The most teammates a replay observation may list (a fleet is at most 254 robots).
constexpr int kMaxTeammates = 253;

std::string utc_now() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

pb::Hyperparameters hyperparameters_of(dqn::DqnLearner& learner, int footprint_radius_cells) {
  const dqn::DqnConfig& c = learner.config();
  pb::Hyperparameters h;
  h.set_preset(c.preset);
  h.set_preset_version(c.version);
  h.set_replay_capacity(c.replay_capacity);
  h.set_batch_size(c.batch_size);
  h.set_gamma(c.gamma);
  h.set_learning_rate(c.learning_rate);
  h.set_train_every(c.train_every);
  h.set_target_sync_every(c.target_sync_every);
  h.set_learn_start(c.learn_start);
  h.set_epsilon_start(c.epsilon.start);
  h.set_epsilon_end(c.epsilon.end);
  h.set_epsilon_decay_steps(c.epsilon.decay_steps);
  h.set_double_dqn(c.double_dqn);
  h.set_huber_delta(c.huber_delta);
  h.set_encoder(c.encoder);
  h.set_window_half(c.window_half);
  h.set_window_scale(c.window_scale);
  const nn::Shape in = learner.encoder().shape();
  h.add_input_shape(in.channels);
  h.add_input_shape(in.rows);
  h.add_input_shape(in.cols);
  h.set_footprint_radius_cells(footprint_radius_cells);
  h.set_architecture(learner.main_network().describe());
  if (c.n_step != 1) h.set_n_step(c.n_step);
  if (c.per_alpha > 0.0) {
    h.set_per_alpha(c.per_alpha);
    h.set_per_beta_start(c.per_beta_start);
    h.set_per_beta_steps(c.per_beta_steps);
    h.set_per_epsilon(c.per_epsilon);
  }
  h.set_dueling(c.dueling);
  if (c.dirt_threshold > 0.0) h.set_dirt_threshold(c.dirt_threshold);
  if (c.teammates) h.set_teammates(true);
  if (!c.global_view.empty()) h.set_global_view(c.global_view);
  if (c.clean_bonus > 0.0) {
    h.set_clean_bonus(c.clean_bonus);
    h.set_clean_bonus_threshold(c.clean_bonus_threshold);
  }
  return h;
}

void put_tensors(const std::vector<nn::Matrix>& values, google::protobuf::RepeatedPtrField<pb::Tensor>* out) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    pb::Tensor* t = out->Add();
    t->set_name(fmt::format("p{}", i));
    t->add_shape(values[i].rows());
    t->add_shape(values[i].cols());
    t->mutable_values()->Add(values[i].data(), values[i].data() + values[i].size());
  }
}

// Checks a stored tensor list against the expected shapes; returns the matrices to assign.
std::vector<nn::Matrix> take_tensors(const fs::path& file, const char* part,
                                     const google::protobuf::RepeatedPtrField<pb::Tensor>& stored,
                                     const std::vector<nn::Matrix>& expected) {
  if (static_cast<std::size_t>(stored.size()) != expected.size()) {
    throw CheckpointError(fmt::format("{}: {} holds {} tensors, the network has {}", file.string(), part, stored.size(),
                                      expected.size()));
  }
  std::vector<nn::Matrix> out;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const pb::Tensor& t = stored[static_cast<int>(i)];
    const nn::Matrix& e = expected[i];
    if (t.shape_size() != 2 || t.shape(0) != e.rows() || t.shape(1) != e.cols() ||
        t.values_size() != static_cast<int>(e.size())) {
      throw CheckpointError(fmt::format("{}: {} tensor {} has shape [{}] and {} values, the network expects {} x {}",
                                        file.string(), part, t.name(), fmt::join(t.shape(), ", "), t.values_size(),
                                        e.rows(), e.cols()));
    }
    nn::Matrix m(e.rows(), e.cols());
    for (int k = 0; k < t.values_size(); ++k) {
      if (!std::isfinite(t.values(k))) {
        throw CheckpointError(fmt::format("{}: {} tensor {} holds a non-finite value at {}", file.string(), part, t.name(), k));
      }
      m.data()[k] = t.values(k);
    }
    out.push_back(std::move(m));
  }
  return out;
}

using StoredMaps = std::vector<std::shared_ptr<const std::vector<std::uint16_t>>>;

// Transition `index` of a replay snapshot of `version`, checked against the station and the maps
// stored; throws CheckpointError naming the file and the transition.
dqn::Transition stored_transition(const fs::path& file, const pb::StoredTransition& st, std::size_t index,
                                  const StoredMaps& maps, int rows, int cols, std::uint32_t version) {
  if (st.state_map() >= maps.size() || st.next_map() >= maps.size()) {
    throw CheckpointError(fmt::format("{}: transition {} refers to a map that is not stored", file.string(), index));
  }
  auto inside = [&](int r, int c) {
    if (r < 0 || r >= rows || c < 0 || c >= cols) {
      throw CheckpointError(fmt::format("{}: transition {} has cell ({}, {}) outside the {} x {} station", file.string(),
                                        index, r, c, rows, cols));
    }
  };
  inside(st.state_row(), st.state_col());
  inside(st.next_row(), st.next_col());
  // Teammates' cells: row, col pairs, no more than a fleet holds, each on the station.
  auto mates_of = [&](const google::protobuf::RepeatedField<std::int32_t>& flat, const char* which) {
    if (flat.size() % 2 != 0 || flat.size() > 2 * kMaxTeammates) {
      throw CheckpointError(fmt::format("{}: transition {} has {} {} values; expected row, col pairs for at most {} teammates",
                                        file.string(), index, flat.size(), which, kMaxTeammates));
    }
    std::vector<sim::Cell> mates;
    for (int k = 0; k < flat.size(); k += 2) {
      inside(flat[k], flat[k + 1]);
      mates.push_back({flat[k], flat[k + 1]});
    }
    return mates;
  };
  if (version < 3 && (st.state_mates_size() != 0 || st.next_mates_size() != 0)) {
    throw CheckpointError(fmt::format("{}: transition {} has teammates' cells in a version {} replay", file.string(), index,
                                      version));
  }
  if (st.action() < 0 || st.action() > 7 || !std::isfinite(st.reward())) {
    throw CheckpointError(fmt::format("{}: transition {} has action {} and reward {}", file.string(), index, st.action(),
                                      st.reward()));
  }
  const int horizon = st.horizon() == 0 ? 1 : st.horizon();
  if (horizon < 1 || horizon > kMaxHorizon) {
    throw CheckpointError(fmt::format("{}: transition {} has horizon {}, outside 1 to {}", file.string(), index, horizon,
                                      kMaxHorizon));
  }
  return {{maps[st.state_map()], {st.state_row(), st.state_col()}, mates_of(st.state_mates(), "state_mates")},
          st.action(),
          st.reward(),
          {maps[st.next_map()], {st.next_row(), st.next_col()}, mates_of(st.next_mates(), "next_mates")},
          st.done(),
          horizon};
}

pb::Checkpoint parse_checkpoint(const fs::path& file) {
  pb::Checkpoint c;
  if (!c.ParseFromString(framing::read_framed(file, framing::kCheckpointFile, kSchemaVersion))) {
    throw CheckpointError(fmt::format("{}: the checkpoint payload does not parse", file.string()));
  }
  if (c.schema_version() != kSchemaVersion) {
    throw CheckpointError(fmt::format("{}: payload schema version {} does not match its header", file.string(),
                                      c.schema_version()));
  }
  return c;
}

Provenance provenance_of(const pb::Provenance& p) {
  return {p.agent_id(), p.station(), p.map_rows(), p.map_cols(), p.map_hash(), p.episodes(), p.created_at()};
}

}  // namespace

Provenance provenance_for(std::uint32_t agent_id, const sim::StationMap& map, std::uint64_t episodes) {
  return {agent_id, map.name, static_cast<std::uint32_t>(map.rows()), static_cast<std::uint32_t>(map.cols()),
          protocol::map_hash(map), episodes, ""};
}

fs::path agent_checkpoint(const fs::path& team_dir, std::uint32_t id) {
  return team_dir / fmt::format("agent-{}.ckpt", id);
}
fs::path agent_replay(const fs::path& team_dir, std::uint32_t id) { return team_dir / fmt::format("agent-{}.replay", id); }

void save(const fs::path& file, dqn::DqnLearner& learner, int footprint_radius_cells, const Provenance& provenance,
          Content content) {
  pb::Checkpoint c;
  c.set_schema_version(kSchemaVersion);
  *c.mutable_config() = hyperparameters_of(learner, footprint_radius_cells);
  pb::Provenance* p = c.mutable_provenance();
  p->set_agent_id(provenance.agent_id);
  p->set_station(provenance.station);
  p->set_map_rows(provenance.map_rows);
  p->set_map_cols(provenance.map_cols);
  p->set_map_hash(provenance.map_hash);
  p->set_episodes(provenance.episodes);
  p->set_created_by(fmt::format("railsan {}", RAILSAN_VERSION));
  p->set_created_at(utc_now());

  pb::Learner* l = c.mutable_learner();
  const dqn::DqnLearner::State state = learner.snapshot(content == Content::full);
  put_tensors(state.main, l->mutable_main());
  if (content == Content::full) {
    put_tensors(state.target, l->mutable_target());
    put_tensors(state.adam_m, l->mutable_adam_m());
    put_tensors(state.adam_v, l->mutable_adam_v());
    l->set_adam_steps(state.adam_steps);
    for (std::uint64_t w : state.rng) l->add_rng_state(w);
  }
  l->set_env_steps(state.env_steps);
  l->set_train_steps(state.train_steps);
  l->set_last_loss(state.last_loss);
  l->set_last_mean_q(state.last_mean_q);
  write_framed(file, framing::kCheckpointFile, kSchemaVersion, c);
}

Provenance load(const fs::path& file, dqn::DqnLearner& learner, int footprint_radius_cells) {
  const pb::Checkpoint c = parse_checkpoint(file);
  const pb::Hyperparameters want = hyperparameters_of(learner, footprint_radius_cells);
  if (c.config().dueling() != want.dueling()) {
    auto head = [](const pb::Hyperparameters& h) {
      return fmt::format("preset '{}', {} head: {}", h.preset(), h.dueling() ? "a dueling" : "a plain", h.architecture());
    };
    throw CheckpointError(fmt::format("{} holds a {} network and this agent's is {} (checkpoint: {}; this agent: {})",
                                      file.string(), c.config().dueling() ? "dueling" : "plain",
                                      want.dueling() ? "dueling" : "plain", head(c.config()), head(want)));
  }
  google::protobuf::util::MessageDifferencer diff;
  std::string report;
  diff.ReportDifferencesToString(&report);
  if (!diff.Compare(c.config(), want)) {
    std::string one_line;
    for (char ch : report) one_line += ch == '\n' ? std::string("; ") : std::string(1, ch);
    while (!one_line.empty() && (one_line.back() == ' ' || one_line.back() == ';')) one_line.pop_back();
    throw CheckpointError(fmt::format("{} was made for another configuration (checkpoint -> this agent: {})", file.string(),
                                      one_line));
  }
  const pb::Learner& l = c.learner();
  const bool full = l.target_size() > 0;
  const dqn::DqnLearner::State shapes = learner.snapshot(true);  // what each stored tensor must match
  dqn::DqnLearner::State state;
  state.main = take_tensors(file, "main", l.main(), shapes.main);
  if (full) {
    state.target = take_tensors(file, "target", l.target(), shapes.target);
    state.adam_m = take_tensors(file, "adam_m", l.adam_m(), shapes.adam_m);
    state.adam_v = take_tensors(file, "adam_v", l.adam_v(), shapes.adam_v);
    if (l.rng_state_size() != 4 || (l.rng_state(0) | l.rng_state(1) | l.rng_state(2) | l.rng_state(3)) == 0) {
      throw CheckpointError(fmt::format("{}: the random state must be four words, not all zero", file.string()));
    }
    for (int i = 0; i < 4; ++i) state.rng[static_cast<std::size_t>(i)] = l.rng_state(i);
    if (l.adam_steps() < 0) throw CheckpointError(fmt::format("{}: negative optimiser step count", file.string()));
    state.adam_steps = l.adam_steps();
  } else if (l.adam_m_size() || l.adam_v_size() || l.rng_state_size()) {
    throw CheckpointError(fmt::format("{}: optimiser state without a target network", file.string()));
  }
  if (l.env_steps() < 0 || l.train_steps() < 0) throw CheckpointError(fmt::format("{}: negative step counters", file.string()));
  state.env_steps = l.env_steps();
  state.train_steps = l.train_steps();
  state.last_loss = l.last_loss();
  state.last_mean_q = l.last_mean_q();
  try {
    learner.restore(std::move(state));
  } catch (const std::invalid_argument& e) {
    throw CheckpointError(fmt::format("{}: {}", file.string(), e.what()));
  }
  return provenance_of(c.provenance());
}

Info inspect(const fs::path& file) {
  const pb::Checkpoint c = parse_checkpoint(file);
  Info info;
  info.provenance = provenance_of(c.provenance());
  info.preset = c.config().preset();
  info.architecture = c.config().architecture();
  info.weights_only = c.learner().target_size() == 0;
  info.env_steps = c.learner().env_steps();
  info.train_steps = c.learner().train_steps();
  for (const pb::Tensor& t : c.learner().main()) info.parameters += static_cast<std::size_t>(t.values_size());
  return info;
}

void export_weights_only(const fs::path& from, const fs::path& to) {
  pb::Checkpoint c = parse_checkpoint(from);
  pb::Learner* l = c.mutable_learner();
  l->clear_target();
  l->clear_adam_m();
  l->clear_adam_v();
  l->clear_rng_state();
  l->set_adam_steps(0);
  write_framed(to, framing::kCheckpointFile, kSchemaVersion, c);
}

void save_replay(const fs::path& file, const dqn::ReplayBuffer& replay, int rows, int cols) {
  const auto map_cells = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  pb::ReplaySnapshot s;
  // The oldest version that holds the buffer: 1 (uniform, one-step), 2 (priorities or n-step
  // horizons), 3 (teammates' cells).
  bool needs_v2 = replay.prioritized(), needs_v3 = false;
  for (std::size_t i = 0; i < replay.slots(); ++i) {
    const dqn::Transition& t = replay.slot(i);
    needs_v2 = needs_v2 || t.horizon != 1;
    needs_v3 = needs_v3 || !t.state.mates.empty() || !t.next.mates.empty();
  }
  const std::uint32_t version = needs_v3 ? 3 : needs_v2 ? 2 : 1;
  s.set_schema_version(version);
  s.set_capacity(replay.capacity());
  s.set_next_slot(replay.next_slot());
  s.set_map_cells(static_cast<std::uint32_t>(map_cells));
  std::unordered_map<const std::vector<std::uint16_t>*, std::uint32_t> index;
  auto map_id = [&](const dqn::RawObservation& o) {
    const auto* key = o.priority_q.get();
    if (!key || key->size() != map_cells) throw CheckpointError("replay observation without a map of the station's size");
    auto [it, fresh] = index.emplace(key, static_cast<std::uint32_t>(index.size()));
    if (fresh) {
      std::string bytes;
      bytes.reserve(map_cells * 2);
      for (std::uint16_t q : *key) put_le(bytes, q, 2);
      s.add_maps(std::move(bytes));
    }
    return it->second;
  };
  for (std::size_t i = 0; i < replay.slots(); ++i) {
    const dqn::Transition& t = replay.slot(i);
    pb::StoredTransition* st = s.add_items();
    st->set_state_map(map_id(t.state));
    st->set_state_row(t.state.cell.row);
    st->set_state_col(t.state.cell.col);
    st->set_action(t.action);
    st->set_reward(t.reward);
    st->set_next_map(map_id(t.next));
    st->set_next_row(t.next.cell.row);
    st->set_next_col(t.next.cell.col);
    st->set_done(t.done);
    if (t.horizon != 1) st->set_horizon(t.horizon);
    for (const sim::Cell& m : t.state.mates) {
      st->add_state_mates(m.row);
      st->add_state_mates(m.col);
    }
    for (const sim::Cell& m : t.next.mates) {
      st->add_next_mates(m.row);
      st->add_next_mates(m.col);
    }
    if (replay.prioritized()) s.add_priorities(replay.priority(i));
  }
  if (replay.prioritized()) s.set_max_priority(replay.max_priority());
  write_framed(file, framing::kReplayFile, version, s);
}

void load_replay(const fs::path& file, dqn::ReplayBuffer& replay, int rows, int cols) {
  const auto map_cells = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  pb::ReplaySnapshot s;
  std::uint32_t version = 0;
  if (!s.ParseFromString(framing::read_framed(file, framing::kReplayFile, 1, kReplaySchemaVersion, &version))) {
    throw CheckpointError(fmt::format("{}: the replay payload does not parse", file.string()));
  }
  if (s.schema_version() != version) {
    throw CheckpointError(fmt::format("{}: payload schema version {} does not match its header", file.string(),
                                      s.schema_version()));
  }
  if (s.priorities_size() != 0 && s.priorities_size() != s.items_size()) {
    throw CheckpointError(fmt::format("{}: {} priorities for {} transitions", file.string(), s.priorities_size(),
                                      s.items_size()));
  }
  if (s.capacity() != replay.capacity()) {
    throw CheckpointError(fmt::format("{}: replay capacity {}, this agent's is {}", file.string(), s.capacity(),
                                      replay.capacity()));
  }
  if (s.map_cells() != map_cells) {
    throw CheckpointError(fmt::format("{}: maps of {} cells, this station has {}", file.string(), s.map_cells(), map_cells));
  }
  StoredMaps maps;
  for (const std::string& bytes : s.maps()) {
    if (bytes.size() != map_cells * 2) {
      throw CheckpointError(fmt::format("{}: map {} holds {} bytes, expected {}", file.string(), maps.size(), bytes.size(),
                                        map_cells * 2));
    }
    auto q = std::make_shared<std::vector<std::uint16_t>>(map_cells);
    for (std::size_t i = 0; i < map_cells; ++i) (*q)[i] = static_cast<std::uint16_t>(get_le(bytes, 2 * i, 2));
    maps.push_back(std::move(q));
  }
  std::vector<dqn::Transition> slots;
  for (const pb::StoredTransition& st : s.items()) {
    slots.push_back(stored_transition(file, st, slots.size(), maps, rows, cols, version));
  }
  std::vector<double> priorities(s.priorities().begin(), s.priorities().end());
  try {
    replay.restore(std::move(slots), s.next_slot(), std::move(priorities), s.max_priority());
  } catch (const std::invalid_argument& e) {
    throw CheckpointError(fmt::format("{}: {}", file.string(), e.what()));
  }
}

}  // namespace railsan::checkpoint
