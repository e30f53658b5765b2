#pragma once
// One robot's side of the protocol, free of DDS: the samples the server publishes come in as
// events, and what the robot must send (hello, action, telemetry) and save (checkpoints) comes out.
// Both are protocol/messages.h's plain structs: the adapter (agent_app.cpp) maps them to and from
// the wire with protocol/wire.h, performs the outputs and owns the clock.
//
// The lifecycle (docs/dds.md, "The agent's lifecycle"):
//
//   WaitingForMap --map--> Ready --start naming this robot--> Playing --last step--> Ready ...
//        ^                   |  \________________ a new map ____________________/      |
//        |                   |                                                         |
//        +-- rejoined() -- Rejoining <-- server gone kReconnectAfter (or, secured, no map
//                                        kSecureRejoinAfter after joining) --- any of the three
//   RUN_END: Finished (exit 0); stop(): Stopped (130); a policy or checkpoint error: Failed (1).
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "policy/policy.h"
#include "protocol/messages.h"
#include "sim/station_map.h"

namespace railsan::agent {

using Clock = std::chrono::steady_clock;

enum class AgentState {
  WaitingForMap,  // in the domain, no server's map yet
  Ready,          // holds the map and said hello; between episodes
  Playing,        // in an episode that names this robot
  Rejoining,      // the adapter is replacing its participant; samples are ignored until rejoined()
  Finished,       // the server ended the run
  Stopped,        // asked to stop
  Failed,         // cannot do what it was asked (see failure())
};
std::string_view name_of(AgentState state);

// What the robot is and how it joins.
struct AgentIdentity {
  std::uint32_t id = 0;
  std::string policy;
  std::uint64_t incarnation = 0;  // random per process start
  int footprint_radius_cells = -1;  // announced in the hello (-1: the server's config)
  int speed_cells = 1;
  bool secured = false;  // DDS-Security: a stalled handshake is retried with a new participant
  int checkpoint_every = 10;  // episodes between checkpoint requests (0: only at the end)
};

// ---- Events in and outputs out: protocol/messages.h's structs ----
// In: the station map (decoded and checked by protocol::from_msg), episode controls, heatmap
// frames and this robot's step results. Out: its hello, its actions and, for each episode it
// finished, its telemetry.

struct SaveCheckpoint {
  bool final = false;  // at the end of the run (with the replay, when asked)
  std::uint64_t episodes_played = 0;  // by this process
};

// The adapter replaces its DDS participant.
struct Rejoin {
  std::string why;
};

// An AgentTelemetry is for an episode this robot finished (`step`: its last step); the adapter
// fills in what its learner knows (loss, mean_q, epsilon, env_steps, train_steps).
using Output = std::variant<protocol::AgentHello, protocol::AgentAction, protocol::AgentTelemetry, SaveCheckpoint, Rejoin>;
using Outputs = std::vector<Output>;

// The robot's policy, made by the adapter at the first episode (which brings the footprint): a
// learner keeps learning across episodes from then on.
struct PolicyRequest {
  std::shared_ptr<const sim::StationMap> map;
  int footprint_radius_cells = 1;
  std::uint64_t first_episode_seed = 0;
};
struct RobotPolicy {
  std::unique_ptr<policy::Policy> policy;
  bool fixed_footprint = false;  // a learner's network and checkpoint are for one body
};
using PolicyFactory = std::function<RobotPolicy(const PolicyRequest&)>;

class AgentCore {
 public:
  static constexpr std::chrono::seconds kReconnectAfter{3};
  static constexpr std::chrono::seconds kSecureRejoinAfter{8};

  AgentCore(AgentIdentity identity, PolicyFactory make_policy, Clock::time_point joined_at);

  // `writer` is the participant that wrote the map; a map refused at the wire boundary still
  // names the writer (`announcement` empty), which is then taken for the server.
  Outputs on_map(const std::string& writer, const std::optional<protocol::StationMapSample>& announcement);
  Outputs on_control(const protocol::EpisodeControl& control);
  Outputs on_frame(protocol::HeatmapFrame&& frame);
  Outputs on_result(const protocol::AgentResult& result);
  // A participant left or its lease expired.
  void on_participant_lost(const std::string& participant, Clock::time_point now);
  // The clock: a Rejoin when the server stayed lost (or a secured join stalled).
  Outputs tick(Clock::time_point now);
  // The adapter has its new participant.
  void rejoined(Clock::time_point now);
  // Asked to stop: the final checkpoint request.
  Outputs stop();
  // An output could not be performed (a checkpoint that cannot be written).
  void fail(std::string why);

  AgentState state() const { return state_; }
  bool over() const { return state_ == AgentState::Finished || state_ == AgentState::Stopped || state_ == AgentState::Failed; }
  int exit_status() const;  // 0 Finished, 130 Stopped, 1 Failed; -1 while running
  const std::string& failure() const { return failure_; }
  // What a health check shows.
  std::string status_line() const;
  const std::shared_ptr<const sim::StationMap>& map() const { return map_; }
  // Where the robot stood when it last acted, and how far it moves per step.
  sim::Cell position() const { return position_; }
  int speed_cells() const { return speed_; }
  std::uint32_t run_id() const { return run_id_; }
  std::uint32_t episode() const { return episode_; }
  std::uint64_t episodes_played() const { return episodes_played_; }
  std::uint64_t broken_frames() const { return broken_frames_; }
  bool server_lost() const { return server_lost_at_.has_value(); }
  policy::Policy* policy() const { return policy_.policy.get(); }

 private:
  bool accepting() const;
  void start_episode(const protocol::EpisodeControl& control, const protocol::TeamMember& me, Outputs& out);
  void end_episode(std::uint32_t last_step, Outputs& out);
  bool frame_fits(const protocol::HeatmapFrame& frame);
  void maybe_act(Outputs& out);
  template <class F>
  Outputs guarded(F&& handle);

  AgentIdentity identity_;
  PolicyFactory make_policy_;
  AgentState state_ = AgentState::WaitingForMap;
  std::string failure_;
  std::string server_;  // the participant whose map this robot holds
  std::optional<Clock::time_point> server_lost_at_;  // the server left, and no map since
  Clock::time_point joined_at_;

  std::shared_ptr<const sim::StationMap> map_;
  std::uint32_t run_id_ = 0;
  RobotPolicy policy_;

  std::uint32_t episode_ = 0;
  sim::Cell position_;
  int robot_index_ = 0;  // in the episode's team (ascending agent id)
  std::size_t team_size_ = 0;
  std::vector<sim::Cell> team_;  // every robot's cell at the frame being answered
  int footprint_radius_ = 1;
  int speed_ = 1;
  std::uint32_t known_step_ = 0;  // the step of the position this robot knows
  std::optional<std::uint32_t> acted_step_;
  std::optional<protocol::HeatmapFrame> frame_;
  std::optional<protocol::HeatmapFrame> early_frame_;  // a frame that came before its episode's start
  double episode_return_ = 0.0;
  std::uint64_t episodes_played_ = 0;
  std::uint64_t broken_frames_ = 0;
};

}  // namespace railsan::agent
