#pragma once
// The server's bookkeeping, free of DDS: who the agents are (AgentRegistry) and which actions a
// step has collected (LockstepCoordinator). Every incoming sample passes through here, after the
// checks of what came off the wire (protocol/messages.h); anything hostile or broken is rejected
// with a reason, counted, and changes nothing.
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "protocol/messages.h"
#include "sim/actions.h"
#include "sim/episode.h"
#include "sim/station_map.h"

namespace railsan::server {

enum class Rejection : int {
  kWrongProtocol,    // a hello from another protocol version
  kWrongMap,         // a hello whose map size or hash is not the server's
  kWrongRun,         // a sample addressed to another server run
  kDuplicateAgent,   // a hello for an id already held by another live process
  kUnknownAgent,     // an action from an id that never said hello (or was refused)
  kNotOwner,         // an action for an id, written by a process that does not own it
  kNotInTeam,        // an action from a known agent that is not playing this episode
  kWrongEpisode,
  kWrongStep,        // stale (late) or from the future
  kBadAction,        // not one of the 8 actions
  kDuplicateAction,  // a second action for the same step (the first one counts)
  kBadBody,          // a hello whose footprint or speed is out of range
  kWrongPartition,   // a hello for agent k not written in partition agent/<k> (another robot's identity)
  kFleetFull,        // a hello from a new agent while the server's --max-agents are all alive
  kParticipantLimit, // a writer in a further agent partition of a participant that writes in 16 (agent_readers.h)
  kReaderLimit,      // a writer in a further agent partition while 512 agents' readers are open
  kMalformed,        // a sample from which no agent id can be read (not plain CDR, too short)
  kBadText,          // a hello whose policy name is too long or has characters outside [A-Za-z0-9_.:+-]
  kCount
};
inline constexpr int kRejectionKinds = static_cast<int>(Rejection::kCount);
const char* name_of(Rejection r);

class RejectionCounts {
 public:
  // Counts one; returns the new count of that kind.
  std::uint64_t add(Rejection r) { return ++counts_[static_cast<std::size_t>(r)]; }
  std::uint64_t operator[](Rejection r) const { return counts_[static_cast<std::size_t>(r)]; }
  void set(Rejection r, std::uint64_t n) { counts_[static_cast<std::size_t>(r)] = n; }  // a resumed run's counts
  std::uint64_t total() const;

 private:
  std::array<std::uint64_t, kRejectionKinds> counts_{};
};

// A hello as it came off the wire, and the participant that wrote it.
struct Hello : protocol::AgentHello {
  std::string owner;
};

struct AgentInfo {
  std::uint32_t id = 0;
  std::string owner;
  std::uint64_t incarnation = 0;
  std::string policy;
  bool alive = false;
  sim::RobotBody body;
};

// The counter a hello refused at the wire boundary (protocol::hello_error) is counted under.
Rejection rejection_of(protocol::HelloFault fault);

// Who holds which agent id: a hello that passed protocol::hello_error joins here, unless its id is
// another live process's or the fleet is full.
class AgentRegistry {
 public:
  // max_live: how many agents may be alive at once (0: no limit); a dead agent's place is free again.
  explicit AgentRegistry(std::size_t max_live = 0) : max_live_(max_live) {}

  // Accepts a hello with the body it plays in (a new agent, a repeat, or a restart of a dead one)
  // or says why not.
  std::optional<Rejection> offer(const Hello& hello, const sim::RobotBody& body);
  // A participant is gone: its agents are no longer alive. Returns their ids.
  std::vector<std::uint32_t> lose(const std::string& owner);
  // The same participant is heard from again (discovery saw one of its writers): its lost agents
  // are alive again, as they were admitted, unless another participant has taken an id meanwhile
  // (then it is not this participant's any more) or the fleet is full. Returns the revived ids.
  std::vector<std::uint32_t> revive(const std::string& owner);

  std::vector<std::uint32_t> live_agents() const;  // ascending
  const AgentInfo* find(std::uint32_t id) const;
  const std::map<std::uint32_t, AgentInfo>& agents() const { return agents_; }

 private:
  std::size_t max_live_;
  std::map<std::uint32_t, AgentInfo> agents_;
};

// An action as it came off the wire, and the participant that wrote it.
struct ActionSample : protocol::AgentAction {
  std::string owner;
};

class LockstepCoordinator {
 public:
  // Opens a step: the team (in robot order) must each send one action for (run, episode, step).
  void begin(std::uint32_t run_id, std::uint32_t episode, std::uint32_t step, std::vector<std::uint32_t> team);
  std::optional<Rejection> offer(const ActionSample& sample, const AgentRegistry& registry);
  // Closes the step (its actions have been taken): later actions for it are kWrongStep.
  void close() { open_ = false; }
  // A lost agent is no longer waited for (its robot idles).
  void drop(std::uint32_t agent_id);

  bool complete() const { return waiting_for().empty(); }
  std::vector<std::uint32_t> waiting_for() const;
  // In robot order; nullopt where no action arrived.
  std::vector<std::optional<sim::Action>> actions() const;
  const std::vector<std::uint32_t>& team() const { return team_; }

 private:
  std::uint32_t run_id_ = 0, episode_ = 0, step_ = 0;
  bool open_ = false;
  std::vector<std::uint32_t> team_;
  std::vector<std::optional<sim::Action>> actions_;
  std::vector<bool> dropped_;
};

}  // namespace railsan::server
