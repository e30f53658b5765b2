#include "lockstep.h"

#include <algorithm>

namespace railsan::server {

const char* name_of(Rejection r) {
  switch (r) {
    case Rejection::kWrongProtocol: return "wrong_protocol";
    case Rejection::kWrongMap: return "wrong_map";
    case Rejection::kWrongRun: return "wrong_run";
    case Rejection::kDuplicateAgent: return "duplicate_agent";
    case Rejection::kUnknownAgent: return "unknown_agent";
    case Rejection::kNotOwner: return "not_owner";
    case Rejection::kNotInTeam: return "not_in_team";
    case Rejection::kWrongEpisode: return "wrong_episode";
    case Rejection::kWrongStep: return "wrong_step";
    case Rejection::kBadAction: return "bad_action";
    case Rejection::kDuplicateAction: return "duplicate_action";
    case Rejection::kBadBody: return "bad_body";
    case Rejection::kWrongPartition: return "wrong_partition";
    case Rejection::kFleetFull: return "fleet_full";
    case Rejection::kParticipantLimit: return "participant_limit";
    case Rejection::kReaderLimit: return "reader_limit";
    case Rejection::kMalformed: return "malformed";
    case Rejection::kBadText: return "bad_text";
    case Rejection::kCount: break;
  }
  return "?";
}

std::uint64_t RejectionCounts::total() const {
  std::uint64_t t = 0;
  for (auto c : counts_) t += c;
  return t;
}

Rejection rejection_of(protocol::HelloFault fault) {
  switch (fault) {
    case protocol::HelloFault::kWrongProtocol: return Rejection::kWrongProtocol;
    case protocol::HelloFault::kWrongRun: return Rejection::kWrongRun;
    case protocol::HelloFault::kWrongMap: return Rejection::kWrongMap;
    case protocol::HelloFault::kBadText: return Rejection::kBadText;
    case protocol::HelloFault::kBadBody: return Rejection::kBadBody;
  }
  return Rejection::kMalformed;
}

std::optional<Rejection> AgentRegistry::offer(const Hello& h, const sim::RobotBody& body) {
  auto it = agents_.find(h.agent_id);
  if (it != agents_.end() && it->second.alive && it->second.owner != h.owner) return Rejection::kDuplicateAgent;
  const bool alive_already = it != agents_.end() && it->second.alive;  // a repeat of its own hello
  if (!alive_already && max_live_ > 0 && live_agents().size() >= max_live_) return Rejection::kFleetFull;
  agents_[h.agent_id] = AgentInfo{h.agent_id, h.owner, h.incarnation, h.policy, true, body};
  return std::nullopt;
}

std::vector<std::uint32_t> AgentRegistry::lose(const std::string& owner) {
  std::vector<std::uint32_t> lost;
  for (auto& [id, info] : agents_) {
    if (info.alive && info.owner == owner) {
      info.alive = false;
      lost.push_back(id);
    }
  }
  return lost;
}

std::vector<std::uint32_t> AgentRegistry::revive(const std::string& owner) {
  std::vector<std::uint32_t> back;
  for (auto& [id, info] : agents_) {
    if (info.alive || info.owner != owner) continue;
    if (max_live_ > 0 && live_agents().size() >= max_live_) break;
    info.alive = true;
    back.push_back(id);
  }
  return back;
}

std::vector<std::uint32_t> AgentRegistry::live_agents() const {
  std::vector<std::uint32_t> ids;
  for (const auto& [id, info] : agents_)
    if (info.alive) ids.push_back(id);
  return ids;
}

const AgentInfo* AgentRegistry::find(std::uint32_t id) const {
  auto it = agents_.find(id);
  return it == agents_.end() ? nullptr : &it->second;
}

void LockstepCoordinator::begin(std::uint32_t run_id, std::uint32_t episode, std::uint32_t step,
                                std::vector<std::uint32_t> team) {
  // Drops last for an episode: a new episode (or run, or team) starts with everyone in.
  const bool new_episode = run_id != run_id_ || episode != episode_ || team != team_;
  run_id_ = run_id;
  episode_ = episode;
  step_ = step;
  open_ = true;
  if (new_episode) {
    team_ = std::move(team);
    dropped_.assign(team_.size(), false);
  }
  actions_.assign(team_.size(), std::nullopt);
}

std::optional<Rejection> LockstepCoordinator::offer(const ActionSample& a, const AgentRegistry& registry) {
  if (a.run_id != run_id_) return Rejection::kWrongRun;
  const AgentInfo* info = registry.find(a.agent_id);
  if (!info) return Rejection::kUnknownAgent;
  if (info->owner != a.owner) return Rejection::kNotOwner;
  const auto it = std::find(team_.begin(), team_.end(), a.agent_id);
  // A dropped (lost) agent stays out until the next episode, even if its process came back.
  if (it == team_.end() || dropped_[static_cast<std::size_t>(it - team_.begin())]) return Rejection::kNotInTeam;
  if (a.episode != episode_) return Rejection::kWrongEpisode;
  if (a.step != step_ || !open_) return Rejection::kWrongStep;
  const auto action = sim::action_from_index(a.action);
  if (!action) return Rejection::kBadAction;
  auto& slot = actions_[static_cast<std::size_t>(it - team_.begin())];
  if (slot) return Rejection::kDuplicateAction;
  slot = *action;
  return std::nullopt;
}

void LockstepCoordinator::drop(std::uint32_t agent_id) {
  const auto it = std::find(team_.begin(), team_.end(), agent_id);
  if (it != team_.end()) dropped_[static_cast<std::size_t>(it - team_.begin())] = true;
}

std::vector<std::uint32_t> LockstepCoordinator::waiting_for() const {
  std::vector<std::uint32_t> ids;
  for (std::size_t i = 0; i < team_.size(); ++i)
    if (!actions_[i] && !dropped_[i]) ids.push_back(team_[i]);
  return ids;
}

std::vector<std::optional<sim::Action>> LockstepCoordinator::actions() const { return actions_; }

}  // namespace railsan::server
