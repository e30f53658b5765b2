#pragma once
// The updates railsan-wifi publishes, without DDS or pacing (those are the process's wiring):
// every update_s of station time, each person's latest position in the window and their clusters.
#include <cstdint>
#include <functional>
#include <vector>

#include "wifi/wifi.h"

namespace railsan::wifi {

struct Update {
  std::uint64_t seq = 0;  // 1, 2, ...
  double time_s = 0.0;    // station time of the update
  std::vector<Position> people;  // latest_per_person in (time_s - window_s, time_s]
  std::vector<Cluster> clusters;  // cluster_positions(people, link_m)
};

// Positions go in, in time order; an update comes out at the first position's time and every
// update_s after it, holding what the window holds then. A stretch in which the window is empty
// gives one empty update (the station emptied) and then no more until the next position: the
// empty periods are skipped, counted, and their station time is left out of the pacing, so that a
// gap in a recording (a record at 0 before Unix-time records) costs nothing.
class UpdateStream {
 public:
  // on_update publishes; it returns false when the process is stopping (nothing more is made).
  UpdateStream(double update_s, double window_s, double link_m, std::function<bool(const Update&)> on_update);

  void add(const Position& p);
  // The last update, holding the positions since the one before (if any came and not stopped).
  void finish();

  std::uint64_t updates() const { return seq_; }          // published
  std::uint64_t periods_skipped() const { return periods_skipped_; }
  double skipped_s() const { return skipped_s_; }          // station time skipped
  double first_s() const { return first_s_; }
  // Positions added since the last published update: none of them was published.
  std::uint64_t unpublished() const { return pending_; }
  bool stopped() const { return stopped_; }

 private:
  void emit();

  double update_s_, window_s_, link_m_;
  std::function<bool(const Update&)> on_update_;
  bool started_ = false, stopped_ = false;
  double next_s_ = 0.0, first_s_ = 0.0, skipped_s_ = 0.0;
  std::vector<Position> recent_;
  std::uint64_t seq_ = 0, periods_skipped_ = 0, pending_ = 0;
};

}  // namespace railsan::wifi
