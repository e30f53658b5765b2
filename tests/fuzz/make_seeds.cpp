// Writes the seeds of the binary formats with the project's own writers, so that they are exactly
// what railsan writes: state files (checkpoint, replay snapshot, server state) and the DDS samples
// the server and the agents read. tests/fuzz/run.sh --seeds runs it into tests/fuzz/corpus/; the
// text formats' seeds (YAML, CSV, JSON) are hand-made files in the corpus folders.
//   fuzz_make_seeds <corpus-dir>
#include <cstdio>

#include "checkpoint/framing.h"
#include "checkpoint_support.h"
#include "protocol/codec.h"
#include "wire_support.h"

using namespace railsan;
namespace fs = std::filesystem;

namespace {

fs::path out_dir;

void put(const std::string& target, const std::string& name, const std::string& bytes) {
  fs::create_directories(out_dir / target);
  std::ofstream(out_dir / target / name, std::ios::binary) << bytes;
}

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A state file for checkpoint_file, and its payload behind its kind byte for checkpoint_payload.
void put_state(const std::string& name, const fs::path& file, char kind) {
  const std::string bytes = read_all(file);
  put("checkpoint_file", name, bytes);
  put("checkpoint_payload", name, std::string(1, kind) + bytes.substr(24, bytes.size() - 32));
}

void state_files() {
  const fs::path tmp = fuzz::scratch();
  const auto map = fuzz::small_station();
  auto learner = fuzz::make_learner(11);
  // A few transitions, so that the replay snapshot holds maps and the counters are not zero.
  sim::Episode ep(map, fuzz::state_config(), 2, 5);
  for (int i = 0; i < 6 && !ep.done(); ++i) {
    const dqn::RawObservation o{std::make_shared<const std::vector<std::uint16_t>>(protocol::quantize_priority(ep.priority())),
                                ep.robots()[0]};
    const int a = learner->act(o, true);
    (void)ep.step(std::vector<sim::Action>{static_cast<sim::Action>(a), sim::Action::N});
    const dqn::RawObservation next{std::make_shared<const std::vector<std::uint16_t>>(protocol::quantize_priority(ep.priority())),
                                   ep.robots()[0]};
    learner->observe({o, a, i % 2 ? 0.5f : -2.0f, next, false});
  }
  const checkpoint::Provenance prov = checkpoint::provenance_for(0, *map, 3);
  checkpoint::save(tmp / "w.ckpt", *learner, fuzz::kFootprint, prov, checkpoint::Content::weights_only);
  put_state("weights-only.ckpt", tmp / "w.ckpt", 0);
  checkpoint::save_replay(tmp / "r.replay", learner->replay(), map->rows(), map->cols());
  put_state("agent.replay", tmp / "r.replay", 1);

  checkpoint::ServerState s;
  s.fingerprint = {protocol::map_hash(*map), 1, checkpoint::config_digest(fuzz::state_config()), 5, 1, "sim", 2};
  s.next_episode = 2;
  s.team = {0, 1};
  s.counters = {{"rejected.wrong_run", 2}, {"resumes", 1}};
  checkpoint::save_server_state(tmp / "between.bin", s);
  put_state("between-episodes.state", tmp / "between.bin", 2);
  s.in_episode = true;
  s.episode = ep.snapshot();
  s.total_reward = -3.5;
  checkpoint::save_server_state(tmp / "in.bin", s);
  put_state("in-episode.state", tmp / "in.bin", 2);

  // The seeds must be what the targets' readers accept, or they would only exercise the errors.
  {
    auto fresh = fuzz::make_learner(3);
    (void)checkpoint::load(tmp / "w.ckpt", *fresh, fuzz::kFootprint);
    dqn::ReplayBuffer replay(fuzz::learner_config().replay_capacity);
    checkpoint::load_replay(tmp / "r.replay", replay, map->rows(), map->cols());
    const checkpoint::ServerState back = checkpoint::load_server_state(tmp / "in.bin", *map);
    (void)sim::Episode::restore(map, fuzz::state_config(), back.episode);
  }

  // Broken frames: cut short, a flipped payload byte (checksum), another schema, another kind.
  const std::string good = read_all(tmp / "between.bin");
  put("checkpoint_file", "truncated.state", good.substr(0, good.size() - 5));
  std::string flipped = good;
  flipped[30] = static_cast<char>(flipped[30] ^ 0x40);
  put("checkpoint_file", "bad-checksum.state", flipped);
  std::string schema = good;
  schema[8] = 9;
  put("checkpoint_file", "schema-9.state", schema);
  put("checkpoint_file", "header-only.ckpt", good.substr(0, 24));
}

void wire_samples() {
  const auto map = fuzz::termini();
  msg::AgentHello h;
  h.agent_id(fuzz::kAgentId);
  h.protocol(protocol::kProtocolVersion);
  h.incarnation(0x1122334455667788ULL);
  h.policy("greedy");
  h.run_id(fuzz::kRunId);
  h.map_rows(static_cast<std::uint32_t>(map->rows()));
  h.map_cols(static_cast<std::uint32_t>(map->cols()));
  h.map_hash(protocol::map_hash(*map));
  h.footprint_radius_cells(-1);
  h.speed_cells(1);
  put("wire_agent_hello", "hello-valid", fuzz::serialize<msg::AgentHelloPubSubType>(h));
  h.footprint_radius_cells(2);
  h.speed_cells(3);
  h.policy("dqn");
  put("wire_agent_hello", "hello-body", fuzz::serialize<msg::AgentHelloPubSubType>(h));
  h.protocol(2);
  put("wire_agent_hello", "hello-old-protocol", fuzz::serialize<msg::AgentHelloPubSubType>(h));

  msg::AgentAction a;
  a.agent_id(fuzz::kAgentId);
  a.run_id(fuzz::kRunId);
  a.episode(fuzz::kEpisode);
  a.step(fuzz::kStep);
  a.action(5);
  put("wire_agent_action", "action-valid", fuzz::serialize<msg::AgentActionPubSubType>(a));
  a.action(9);
  put("wire_agent_action", "action-bad", fuzz::serialize<msg::AgentActionPubSubType>(a));

  msg::AgentTelemetry t;
  t.agent_id(fuzz::kAgentId);
  t.run_id(fuzz::kRunId);
  t.episode(fuzz::kEpisode);
  t.step(400);
  t.loss(0.25);
  t.epsilon(0.1);
  t.episode_return(-12.5);
  t.mean_q(std::numeric_limits<double>::quiet_NaN());
  t.env_steps(12345);
  t.train_steps(3000);
  put("wire_agent_telemetry", "telemetry-valid", fuzz::serialize<msg::AgentTelemetryPubSubType>(t));

  msg::ClusterObservation o;
  o.seq(3);
  o.time_s(36000.5);
  o.source("replay wifi-sample.csv");
  o.clusters({{}, {}, {}});
  o.clusters()[0].x_m(83.5);
  o.clusters()[0].y_m(2.5);
  o.clusters()[0].radius_m(3.0);
  o.clusters()[0].people(4);
  o.clusters()[1].x_m(-5.0);  // off the map
  o.clusters()[1].y_m(10.0);
  o.clusters()[1].people(1);
  o.clusters()[2].x_m(std::numeric_limits<double>::infinity());
  o.clusters()[2].people(2);
  put("wire_cluster_observation", "clusters", fuzz::serialize<msg::ClusterObservationPubSubType>(o));

  // What an agent reads, behind wire_agent_side's type byte.
  const auto small = fuzz::small_station();
  msg::StationMap m;
  m.protocol(protocol::kProtocolVersion);
  m.run_id(fuzz::kRunId);
  m.name("drawn");
  m.rows(static_cast<std::uint32_t>(small->rows()));
  m.cols(static_cast<std::uint32_t>(small->cols()));
  m.resolution_m(1.0);
  m.free_bits(protocol::pack_free_mask(small->free));
  m.map_hash(protocol::map_hash(*small));
  put("wire_agent_side", "station-map", std::string(1, '\0') + fuzz::serialize<msg::StationMapPubSubType>(m));
  msg::HeatmapFrame f;
  f.run_id(fuzz::kRunId);
  f.episode(1);
  f.step(4);
  f.rows(m.rows());
  f.cols(m.cols());
  sim::Episode ep(small, fuzz::state_config(), 2, 9);
  f.priority_q(protocol::quantize_priority(ep.priority()));
  f.clean_fraction(0.5);
  f.robots({{}, {}});
  f.robots()[1].row(3);
  put("wire_agent_side", "heatmap", std::string(1, '\1') + fuzz::serialize<msg::HeatmapFramePubSubType>(f));
  msg::EpisodeControl c;
  c.run_id(fuzz::kRunId);
  c.event(msg::EPISODE_START);
  c.episode(1);
  c.seed(99);
  c.max_steps(400);
  c.footprint_radius_cells(1);
  c.team({{}, {}});
  c.team()[1].agent_id(fuzz::kAgentId);
  c.team()[1].robot_index(1);
  c.reached_goal(true);
  put("wire_agent_side", "episode-control", std::string(1, '\2') + fuzz::serialize<msg::EpisodeControlPubSubType>(c));
  msg::AgentResult r;
  r.agent_id(fuzz::kAgentId);
  r.run_id(fuzz::kRunId);
  r.moved(true);
  r.acted(true);
  r.done(false);
  r.reward(-2.0);
  put("wire_agent_side", "agent-result", std::string(1, '\3') + fuzz::serialize<msg::AgentResultPubSubType>(r));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <corpus-dir>\n", argv[0]);
    return 2;
  }
  out_dir = argv[1];
  state_files();
  wire_samples();
  return 0;
}
