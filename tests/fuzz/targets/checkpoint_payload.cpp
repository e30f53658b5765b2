// The Protobuf payload of the state files behind a valid frame: the first byte picks the kind
// (0 checkpoint, 1 replay snapshot, 2 server state, modulo 3), the rest is the payload, framed with
// the right magic, schema version, length and checksum, so that mutations reach the Protobuf parse
// and the validation after it instead of stopping at the checksum. Then every reader reads it.
#include "checkpoint/framing.h"
#include "checkpoint_support.h"

using namespace railsan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  namespace fr = checkpoint::framing;
  static const fr::FileKind kKinds[] = {fr::kCheckpointFile, fr::kReplayFile, fr::kServerStateFile};
  static const std::uint32_t kSchema[] = {checkpoint::kSchemaVersion, checkpoint::kSchemaVersion,
                                          checkpoint::kServerStateSchemaVersion};
  const unsigned kind = data[0] % 3u;
  const std::string payload(fuzz::as_text(data + 1, size - 1));
  std::string file(kKinds[kind].magic);
  fr::put_le(file, kSchema[kind], 4);
  fr::put_le(file, 0, 4);
  fr::put_le(file, payload.size(), 8);
  file += payload;
  fr::put_le(file, fr::fnv1a(payload), 8);
  fuzz::read_state_files(fuzz::write_file("state.bin", file));
  return 0;
}
