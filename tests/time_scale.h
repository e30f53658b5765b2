#pragma once
// How long the tests wait for something to happen (a process to end, a line in a log, a first
// episode on disk), scaled for slower builds: RAILSAN_TEST_TIME_SCALE (a number >= 1; 1 when it is
// unset or not a number) multiplies every such limit. tests/sanitize.sh sets it, since its ASan +
// UBSan binaries run several times slower than the Release build. Only limits after which a test
// gives up scale; a bound a test asserts on a measured time (an agent dropped within 2 s, an
// episode paced by its tick) does not.
#include <chrono>
#include <cstdlib>

namespace railsan::test {

inline double time_scale() {
  static const double scale = [] {
    const char* env = std::getenv("RAILSAN_TEST_TIME_SCALE");
    const double s = env ? std::atof(env) : 1.0;
    return s >= 1.0 ? s : 1.0;
  }();
  return scale;
}

inline std::chrono::milliseconds scaled(std::chrono::milliseconds limit) {
  return std::chrono::milliseconds(static_cast<std::chrono::milliseconds::rep>(static_cast<double>(limit.count()) * time_scale()));
}

}  // namespace railsan::test
