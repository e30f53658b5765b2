#pragma once
// The error of every railsan state file (learner checkpoints, replay snapshots, the server's state):
// its message names the file and the problem.
#include <stdexcept>

namespace railsan::checkpoint {

class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace railsan::checkpoint
