#pragma once
// railsan's DDS messages as plain structs (one per type of idl/railsan.idl), and every check of
// what comes off the wire, free of DDS: the cores of the server and the agent take these, and the
// checks are tested without a participant. protocol/wire.h maps them to and from the generated
// types.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "sim/episode.h"
#include "sim/station_map.h"

namespace railsan::protocol {

// railsan/station_map: the static station. A decoded one has passed from_msg's checks.
struct StationMapSample {
  std::uint32_t protocol = 0;
  std::uint32_t run_id = 0;
  std::uint64_t map_hash = 0;
  std::shared_ptr<const sim::StationMap> map;
};

// railsan/heatmap: the priority map after a step, still quantized (dequantize_priority).
struct HeatmapFrame {
  std::uint32_t run_id = 0;
  std::uint32_t episode = 0;
  std::uint32_t step = 0;
  std::uint32_t rows = 0;
  std::uint32_t cols = 0;
  std::vector<std::uint16_t> priority_q;
  double clean_fraction = 0.0;
  double priority_left = 0.0;
  double team_reward = 0.0;
  double total_reward = 0.0;
  bool done = false;
  bool reached_goal = false;
  std::vector<sim::Cell> robots;  // by robot index
};

// railsan/agent_result: what a step did to one robot.
struct AgentResult {
  std::uint32_t agent_id = 0;
  std::uint32_t run_id = 0;
  std::uint32_t episode = 0;
  std::uint32_t step = 0;
  sim::Cell position;
  bool moved = false;
  bool acted = false;
  cv::Rect cleaned;  // x = col, y = row
  double cp = 0.0;
  double reward = 0.0;
  bool done = false;
  double episode_return = 0.0;  // its rewards summed over the episode, this step's included
};

// railsan/agent_action: an agent's move for one step. `action` as it came (sim::action_from_index
// decides whether it is one of the 8).
struct AgentAction {
  std::uint32_t agent_id = 0;
  std::uint32_t run_id = 0;
  std::uint32_t episode = 0;
  std::uint32_t step = 0;
  int action = 0;
};

// kUnknown: a value outside the IDL's enum (a hostile or newer writer).
enum class EpisodeEvent { kStart, kEnd, kRunEnd, kUnknown };

struct TeamMember {
  std::uint32_t agent_id = 0;
  std::uint32_t robot_index = 0;
  sim::Cell start;
  sim::RobotBody body;
};

// railsan/episode_control.
struct EpisodeControl {
  std::uint32_t run_id = 0;
  EpisodeEvent event = EpisodeEvent::kStart;
  int event_value = 0;  // the event's number as it came (what a log says of a kUnknown one)
  std::uint32_t episode = 0;
  std::uint64_t seed = 0;
  std::uint32_t max_steps = 0;
  int footprint_radius_cells = 0;
  std::vector<TeamMember> team;
  std::uint32_t steps = 0;  // EPISODE_END only
  bool reached_goal = false;
  double clean_fraction = 0.0;
  double priority_left = 0.0;
  double total_reward = 0.0;
};

// railsan/agent_hello.
struct AgentHello {
  std::uint32_t agent_id = 0;
  std::uint32_t protocol = 0;
  std::uint64_t incarnation = 0;
  std::string policy;
  std::uint32_t run_id = 0;
  std::uint32_t map_rows = 0;
  std::uint32_t map_cols = 0;
  std::uint64_t map_hash = 0;
  int footprint_radius_cells = -1;  // -1: the server's config
  int speed_cells = 1;
};

// railsan/agent_telemetry; values a policy does not have are NaN.
struct AgentTelemetry {
  std::uint32_t agent_id = 0;
  std::uint32_t run_id = 0;
  std::uint32_t episode = 0;
  std::uint32_t step = 0;
  double loss = 0.0;
  double epsilon = 0.0;
  double episode_return = 0.0;
  double mean_q = 0.0;
  std::uint64_t env_steps = 0;
  std::uint64_t train_steps = 0;
};

struct ObservedCluster {
  double x_m = 0.0;
  double y_m = 0.0;
  double radius_m = 0.0;
  std::uint32_t people = 0;
};

// railsan/clusters.
struct ClusterObservation {
  std::uint64_t seq = 0;
  double time_s = 0.0;
  std::string source;
  std::vector<ObservedCluster> clusters;
};

struct PersonPosition {
  std::string anon_id;
  double x_m = 0.0;
  double y_m = 0.0;
  double accuracy_m = 0.0;
};

// railsan/people.
struct PeopleObservation {
  std::uint64_t seq = 0;
  double time_s = 0.0;
  std::vector<PersonPosition> people;
};

// ---- checks of what comes off the wire ----

// The bytes of an agent-keyed sample (hello, action, result, telemetry: the key is the first
// member) before anything deserializes them: the 4-byte encapsulation, then the id in the byte
// order the encapsulation names. nullopt for anything but plain CDR of at least 8 bytes.
std::optional<std::uint32_t> agent_id_of(const std::uint8_t* data, std::size_t length);

// Why a serialized agent-keyed sample may not enter agent `agent_id`'s reader.
enum class GuardDrop : int {
  kMalformed,     // too short, or not plain CDR: no agent id can be read
  kNotThisAgent,  // another agent's id
  kCount
};
inline constexpr int kGuardDropKinds = static_cast<int>(GuardDrop::kCount);
const char* name_of(GuardDrop d);
std::optional<GuardDrop> admit(const std::uint8_t* data, std::size_t length, std::uint32_t agent_id);

// The partition an agent's messages travel in, both ways ("agent/<id>"), and its inverse: k for
// "agent/<k>" (decimal, no sign, no leading zero), nullopt for anything else.
std::string agent_partition(std::uint32_t agent_id);
std::optional<std::uint32_t> agent_of_partition(std::string_view partition);
// A hello counts only if written in the partition of the agent it names.
bool written_in_own_partition(const std::vector<std::string>& partitions, std::uint32_t agent_id);

// A heatmap that does not fit the agent's map (its size or its number of values), or whose robot
// cells are not the team's on the map: the reason, for the log line ("a heatmap of ..."). The size
// is checked before a frame's `done` is read, the robots after.
std::optional<std::string> frame_size_error(const HeatmapFrame& frame, const sim::StationMap& map);
std::optional<std::string> frame_robots_error(const HeatmapFrame& frame, const sim::StationMap& map,
                                              std::size_t team_size);
// A team member whose body is not one the simulation allows.
std::optional<std::string> member_error(const TeamMember& member);

// What a hello must agree with to join a server: its protocol version, its run and its map.
struct HelloTerms {
  std::uint32_t protocol = 0;
  std::uint32_t run_id = 0;
  std::uint32_t map_rows = 0;
  std::uint32_t map_cols = 0;
  std::uint64_t map_hash = 0;
  int default_footprint_radius_cells = 1;  // the body of an agent that leaves its footprint to the server
};
// Why a hello cannot join (the server counts each under its own Rejection, server/lockstep.h).
enum class HelloFault : int {
  kWrongProtocol,  // another protocol version
  kWrongRun,       // another server run
  kWrongMap,       // another map size or hash
  kBadText,        // a policy name that is not valid_name (it goes into episodes.csv and the logs)
  kBadBody,        // a footprint or speed the simulation does not allow
};
// The body a hello asks for: its own, with the server's footprint where it says -1.
sim::RobotBody hello_body(const AgentHello& hello, int default_footprint_radius_cells);
// The first of the faults above, in that order, or nullopt for a hello that may join.
std::optional<HelloFault> hello_error(const AgentHello& hello, const HelloTerms& terms);

// railsan/clusters (--crowd wifi): at most this many clusters in one update.
inline constexpr std::size_t kMaxObservedClusters = 100'000;
// The free map cell where one observed cluster is folded in, or nullopt with `why` set to the
// counter it is dropped under: "bad_cluster" (a coordinate or radius that is not a finite number,
// or nobody in it) or "off_the_floor" (off the map, or an obstacle).
std::optional<sim::Cell> observed_cluster_cell(const sim::StationMap& map, const ObservedCluster& cluster,
                                               const char** why);

}  // namespace railsan::protocol
