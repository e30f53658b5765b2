#include "crowd_sim.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "sim/rules.h"
#include "wifi/wifi.h"

namespace railsan::wifi {
namespace {

// The centre of a cell in the map frame (ROS map_server: the origin is the pose of the lower-left
// cell; row 0 is the top of the image).
std::pair<double, double> cell_centre_m(const sim::StationMap& map, sim::Cell c) {
  const double lx = (c.col + 0.5) * map.resolution_m;
  const double ly = (map.rows() - 1 - c.row + 0.5) * map.resolution_m;
  const double cs = std::cos(map.origin_yaw_rad), sn = std::sin(map.origin_yaw_rad);
  return {map.origin_x_m + cs * lx - sn * ly, map.origin_y_m + sn * lx + cs * ly};
}

}  // namespace

std::vector<Place> load_places(const std::string& station_file, const sim::StationMap& map) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(station_file);
  } catch (const std::exception& e) {
    throw std::runtime_error(fmt::format("{}: cannot read the station file ({})", station_file, e.what()));
  }
  const YAML::Node list = root["places"];
  if (!list || !list.IsSequence()) throw std::runtime_error(fmt::format("{}: no `places` list", station_file));
  std::vector<Place> places;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YAML::Node p = list[i];
    Place place;
    double x = 0, y = 0;
    try {
      place.kind = p["kind"].as<std::string>();
      x = p["x_m"].as<double>();
      y = p["y_m"].as<double>();
      place.weight = p["weight"] ? p["weight"].as<double>() : 1.0;
    } catch (const std::exception& e) {
      throw std::runtime_error(fmt::format("{}: place {} needs kind, x_m, y_m (and an optional weight): {}", station_file,
                                           i + 1, e.what()));
    }
    if (place.kind != "entrance" && place.kind != "gate" && place.kind != "ticket" && place.kind != "shop" &&
        place.kind != "board") {
      throw std::runtime_error(fmt::format("{}: place {} has kind '{}' (entrance, gate, ticket, shop or board)",
                                           station_file, i + 1, place.kind));
    }
    if (!(place.weight > 0.0) || !std::isfinite(place.weight)) {
      throw std::runtime_error(fmt::format("{}: place {} has weight {}; it must be > 0", station_file, i + 1, place.weight));
    }
    const auto cell = to_cell(StationFrame{}, map, x, y);
    if (!cell || !map.is_free(*cell)) {
      throw std::runtime_error(fmt::format("{}: place {} ({}, {} m, {}) is not on the station's floor", station_file, i + 1,
                                           x, y, place.kind));
    }
    place.cell = *cell;
    places.push_back(place);
  }
  for (const char* needed : {"entrance", "gate"}) {
    bool found = false;
    for (const Place& p : places) found = found || p.kind == needed;
    if (!found) throw std::runtime_error(fmt::format("{}: the crowd needs at least one place of kind {}", station_file, needed));
  }
  return places;
}

CrowdSimulator::CrowdSimulator(std::shared_ptr<const sim::StationMap> map, std::vector<Place> places,
                               CrowdProfile profile, std::uint64_t seed)
    : map_(std::move(map)), places_(std::move(places)), profile_(profile), rng_(seed) {
  fields_.resize(places_.size());
  for (std::size_t i = 0; i < places_.size(); ++i) {
    const std::vector<sim::Cell> source{places_[i].cell};
    fields_[i].compute(*map_, source);
  }
}

std::string CrowdSimulator::new_device() {
  // Locally administered unicast MACs (02:...), as phones randomise them: unique per person here.
  const std::uint64_t n = ++devices_ ^ (rng_.next() & 0xffff000000ULL);
  return fmt::format("02:{:02x}:{:02x}:{:02x}:{:02x}:{:02x}", (n >> 32) & 0xff, (n >> 24) & 0xff, (n >> 16) & 0xff,
                     (n >> 8) & 0xff, n & 0xff);
}

int CrowdSimulator::pick(const std::string& kind) {
  double total = 0.0;
  for (const Place& p : places_)
    if (p.kind == kind) total += p.weight;
  if (total <= 0.0) return -1;
  double u = rng_.uniform01() * total;
  int last = -1;
  for (std::size_t i = 0; i < places_.size(); ++i) {
    if (places_[i].kind != kind) continue;
    last = static_cast<int>(i);
    if ((u -= places_[i].weight) < 0.0) return last;
  }
  return last;
}

void CrowdSimulator::spawn(int place, std::vector<int> plan) {
  Person p;
  p.device = new_device();
  p.at = places_[static_cast<std::size_t>(place)].cell;
  p.plan = std::move(plan);
  p.next_sighting_s = now_s_ + rng_.uniform01() * profile_.sighting_every_s;
  people_.push_back(std::move(p));
}

void CrowdSimulator::step_person(Person& p) {
  if (p.dwell_left_s > 0.0) {
    p.dwell_left_s -= 1.0;
    return;
  }
  p.walk_credit += profile_.walk_cells_per_s;
  while (p.walk_credit >= 1.0 && !p.plan.empty()) {
    p.walk_credit -= 1.0;
    const auto& field = fields_[static_cast<std::size_t>(p.plan.front())];
    const auto move = field.first_step_from(p.at);
    if (!move) {  // there (or nowhere to go): stay a while, then on to the next place
      p.plan.erase(p.plan.begin());
      p.dwell_left_s = p.plan.empty() ? 0.0 : 60.0 + rng_.uniform01() * 240.0;
      p.walk_credit = 0.0;
      break;
    }
    p.at = sim::apply_move(*map_, p.at, *move);
  }
}

void CrowdSimulator::run_until(double until_s, const std::function<void(const Sighting&)>& on_sighting) {
  while (now_s_ + 1.0 <= until_s) {
    now_s_ += 1.0;
    const int hour = static_cast<int>(std::fmod(now_s_ / 3600.0, 24.0));
    const double per_s = profile_.visitors_per_hour[static_cast<std::size_t>(hour)] * profile_.scale / 3600.0;
    // Departing passengers: through an entrance, maybe to a ticket office, a shop and the board,
    // then to a gate.
    arrivals_due_ += per_s;
    while (arrivals_due_ >= 1.0 || rng_.bernoulli(arrivals_due_)) {
      arrivals_due_ = std::max(0.0, arrivals_due_ - 1.0);
      std::vector<int> plan;
      for (const auto& [kind, chance] : {std::pair{"ticket", 0.3}, std::pair{"shop", 0.4}, std::pair{"board", 0.5}}) {
        if (rng_.bernoulli(chance)) {
          const int p = pick(kind);
          if (p >= 0) plan.push_back(p);
        }
      }
      plan.push_back(pick("gate"));
      spawn(pick("entrance"), std::move(plan));
    }
    // An arriving train: its passengers come through one gate and walk out.
    if (now_s_ >= next_train_s_) {
      next_train_s_ = now_s_ + profile_.train_every_s;
      const int gate = pick("gate");
      const auto alighting = static_cast<int>(per_s * profile_.train_every_s * profile_.alighting_share);
      for (int k = 0; k < alighting; ++k) spawn(gate, {pick("entrance")});
    }
    for (Person& p : people_) {
      step_person(p);
      if (now_s_ < p.next_sighting_s) continue;
      p.next_sighting_s += profile_.sighting_every_s * (0.5 + rng_.uniform01());
      auto [x, y] = cell_centre_m(*map_, p.at);
      x += profile_.error_sd_m * rng_.standard_normal();
      y += profile_.error_sd_m * rng_.standard_normal();
      on_sighting({now_s_, p.device, x, y, profile_.error_sd_m * (0.8 + 0.4 * rng_.uniform01())});
    }
    // Out through its last place: gone.
    std::erase_if(people_, [](const Person& p) { return p.plan.empty(); });
  }
}

}  // namespace railsan::wifi
