// Checkpoint files as they are on disk: learner checkpoints (agent-<id>.ckpt), replay snapshots
// (agent-<id>.replay) and the server's state (server-state.bin), each given to every reader
// (checkpoint::inspect, checkpoint::load, checkpoint::load_replay, checkpoint::load_server_state
// then sim::Episode::restore). This one exercises the frame: magic, schema, length, checksum.
#include "checkpoint_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  railsan::fuzz::read_state_files(railsan::fuzz::write_file("state.bin", railsan::fuzz::as_text(data, size)));
  return 0;
}
