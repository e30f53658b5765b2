#include "dds/agent_guard.h"

namespace railsan::dds {

std::uint64_t ReaderCounts::dropped_total() const {
  std::uint64_t n = 0;
  for (auto d : dropped) n += d;
  return n;
}

ReaderCounts& ReaderCounts::operator+=(const ReaderCounts& o) {
  evaluated += o.evaluated;
  for (std::size_t k = 0; k < dropped.size(); ++k) dropped[k] += o.dropped[k];
  taken += o.taken;
  lost += o.lost;
  rejected += o.rejected;
  return *this;
}

bool AgentGuard::evaluate(const SerializedPayload& payload, const FilterSampleInfo&, const GUID_t&) const {
  ++evaluated_;
  const std::optional<GuardDrop> drop = protocol::admit(payload.data, payload.length, agent_id_);
  if (!drop) return true;
  ++dropped_[static_cast<std::size_t>(*drop)];
  if (on_drop_) on_drop_(*drop, protocol::agent_id_of(payload.data, payload.length).value_or(0));
  return false;
}

std::array<std::uint64_t, kGuardDropKinds> AgentGuard::dropped() const {
  std::array<std::uint64_t, kGuardDropKinds> out{};
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = dropped_[k].load();
  return out;
}

}  // namespace railsan::dds
