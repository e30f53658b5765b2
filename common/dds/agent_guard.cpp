#include "dds/agent_guard.h"

namespace railsan::dds {

const char* name_of(GuardDrop d) {
  switch (d) {
    case GuardDrop::kMalformed: return "malformed";
    case GuardDrop::kNotThisAgent: return "not_this_agent";
    case GuardDrop::kCount: break;
  }
  return "?";
}

std::optional<std::uint32_t> agent_id_of(const std::uint8_t* data, std::size_t length) {
  if (!data || length < 8) return std::nullopt;
  // Encapsulation (RTPS 10.5): 0x0000 CDR big-endian, 0x0001 CDR little-endian; options follow.
  if (data[0] != 0 || data[1] > 1) return std::nullopt;
  const bool little = data[1] == 1;
  std::uint32_t id = 0;
  for (int i = 0; i < 4; ++i) id = (id << 8) | data[4 + (little ? 3 - i : i)];
  return id;
}

std::optional<GuardDrop> admit(const std::uint8_t* data, std::size_t length, std::uint32_t agent_id) {
  const std::optional<std::uint32_t> id = agent_id_of(data, length);
  if (!id) return GuardDrop::kMalformed;
  if (*id != agent_id) return GuardDrop::kNotThisAgent;
  return std::nullopt;
}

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
  const std::optional<GuardDrop> drop = admit(payload.data, payload.length, agent_id_);
  if (!drop) return true;
  ++dropped_[static_cast<std::size_t>(*drop)];
  if (on_drop_) on_drop_(*drop, agent_id_of(payload.data, payload.length).value_or(0));
  return false;
}

std::array<std::uint64_t, kGuardDropKinds> AgentGuard::dropped() const {
  std::array<std::uint64_t, kGuardDropKinds> out{};
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = dropped_[k].load();
  return out;
}

}  // namespace railsan::dds
