#pragma once
// The generated PubSubTypes, made safe for samples from the network. The deserialize() that
// fastddsgen generates catches only Fast CDR's NotEnoughMemoryException; a sample whose
// encapsulation header, boolean or enum is not what CDR allows makes Fast CDR throw
// BadParamException, which goes up through Fast DDS's take into its receive thread and aborts the
// process: one malformed sample from anyone on the domain would kill the server or an agent (found
// by tests/fuzz, wire_* targets). Checked<T> turns every Fast CDR exception into "does not
// deserialize" (false), and Fast DDS drops the sample as it does a truncated one.
#include <fastcdr/exceptions/Exception.h>
#include <fastdds/rtps/common/SerializedPayload.h>

namespace railsan::dds {

template <class Generated>
class Checked final : public Generated {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    try {
      return Generated::deserialize(payload, data);
    } catch (const eprosima::fastcdr::exception::Exception&) {
      return false;
    }
  }
};

}  // namespace railsan::dds
