#include "crowd_sim.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <istream>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string_view>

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

constexpr double kDay_s = 86400.0;

// By time; trains at the same time keep their order.
void sort_by_time(std::vector<TrainEvent>& trains) {
  std::stable_sort(trains.begin(), trains.end(), [](const TrainEvent& a, const TrainEvent& b) { return a.time_s < b.time_s; });
}

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\r") - first + 1);
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// CSV fields, trimmed (no quoting: timetables never need it); "a,b," is three fields.
std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  for (std::size_t start = 0;;) {
    const auto comma = line.find(',', start);
    fields.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) return fields;
    start = comma + 1;
  }
}

// A non-negative integer of only digits (no sign, no spaces), if it fits in an int.
std::optional<int> parse_digits(std::string_view s) {
  int v = 0;
  if (s.empty() || s.find_first_not_of("0123456789") != std::string_view::npos) return std::nullopt;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc{} || end != s.data() + s.size()) return std::nullopt;
  return v;
}

// HH:MM or HH:MM:SS (hours may have one digit), 00:00 to 23:59:59, as seconds since midnight.
std::optional<double> parse_clock(std::string_view s) {
  std::vector<std::string_view> parts;
  for (std::size_t start = 0;;) {
    const auto colon = s.find(':', start);
    parts.push_back(s.substr(start, colon == std::string_view::npos ? std::string_view::npos : colon - start));
    if (colon == std::string_view::npos) break;
    start = colon + 1;
  }
  if (parts.size() != 2 && parts.size() != 3) return std::nullopt;
  if (parts[0].empty() || parts[0].size() > 2) return std::nullopt;
  for (std::size_t i = 1; i < parts.size(); ++i)
    if (parts[i].size() != 2) return std::nullopt;
  int hms[3] = {0, 0, 0};
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const auto v = parse_digits(parts[i]);
    if (!v) return std::nullopt;
    hms[i] = *v;
  }
  if (hms[0] > 23 || hms[1] > 59 || hms[2] > 59) return std::nullopt;
  return hms[0] * 3600.0 + hms[1] * 60.0 + hms[2];
}

}  // namespace

std::vector<TrainEvent> load_timetable(std::istream& in, const std::string& name, int gates) {
  auto fail = [&](std::size_t line, const std::string& problem) {
    throw std::runtime_error(line > 0 ? fmt::format("{}:{}: {}", name, line, problem)
                                      : fmt::format("{}: {}", name, problem));
  };
  constexpr std::array<const char*, 4> kColumns{"time", "platform", "event", "passengers"};
  std::array<std::size_t, 4> column{};  // where each of kColumns is in a line
  std::size_t header_fields = 0;        // 0: no header yet
  std::vector<TrainEvent> trains;
  std::size_t line_no = 0;
  for (std::string text; std::getline(in, text);) {
    ++line_no;
    const std::string_view line = trim(text);
    if (line.empty() || line.front() == '#') continue;
    const std::vector<std::string_view> fields = split_fields(line);
    if (header_fields == 0) {
      for (std::size_t k = 0; k < kColumns.size(); ++k) {
        std::size_t found = 0;
        for (std::size_t i = 0; i < fields.size(); ++i) {
          if (lower(fields[i]) != kColumns[k]) continue;
          if (found++ > 0) fail(line_no, fmt::format("the header names the column `{}` twice", kColumns[k]));
          column[k] = i;
        }
        if (found == 0) {
          fail(line_no, fmt::format("the header has no `{}` column (it needs time, platform, event, passengers; got '{}')",
                                    kColumns[k], line));
        }
      }
      header_fields = fields.size();
      continue;
    }
    if (fields.size() != header_fields) {
      fail(line_no, fmt::format("{} field(s) where the header has {}: '{}'", fields.size(), header_fields, line));
    }
    const std::string_view time = fields[column[0]], platform = fields[column[1]], event = fields[column[2]],
                           passengers = fields[column[3]];
    TrainEvent train{};
    const auto clock = parse_clock(time);
    if (!clock) fail(line_no, fmt::format("time '{}' is not HH:MM or HH:MM:SS between 00:00 and 23:59:59", time));
    train.time_s = *clock;
    const auto number = parse_digits(platform);
    if (!number || *number < 1 || *number > gates) {
      fail(line_no, fmt::format("platform '{}' is not a number from 1 to {} (the station's gates)", platform, gates));
    }
    train.gate = *number - 1;
    const std::string kind = lower(event);
    if (kind != "arrival" && kind != "departure") {
      fail(line_no, fmt::format("event '{}' is not arrival or departure", event));
    }
    train.arrival = kind == "arrival";
    const auto people = parse_digits(passengers);
    if (!people || *people < 1) fail(line_no, fmt::format("passengers '{}' is not a positive integer", passengers));
    train.passengers = *people;
    trains.push_back(train);
  }
  if (in.bad()) fail(0, "cannot read the timetable");
  if (header_fields == 0) fail(0, "no header line (time,platform,event,passengers)");
  if (trains.empty()) fail(0, "no trains after the header");
  sort_by_time(trains);
  return trains;
}

std::vector<TrainEvent> load_timetable(const std::string& path, int gates) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open the timetable", path));
  return load_timetable(in, path, gates);
}

std::string timetable_path_of(const std::string& station_file) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(station_file);
  } catch (const std::exception& e) {
    throw std::runtime_error(fmt::format("{}: cannot read the station file ({})", station_file, e.what()));
  }
  if (!root.IsMap()) return "";
  const YAML::Node entry = root["timetable"];
  if (!entry || entry.IsNull()) return "";
  if (!entry.IsScalar() || entry.Scalar().empty()) {
    throw std::runtime_error(
        fmt::format("{}: timetable: expected a file name (relative to the station file)", station_file));
  }
  std::filesystem::path path(entry.Scalar());
  if (path.is_relative()) path = std::filesystem::path(station_file).parent_path() / path;
  return path.string();
}

std::vector<std::size_t> departure_choices(const std::vector<TrainEvent>& timetable, double now_s) {
  // Seconds from the earliest acceptable time to a departure, the timetable repeating daily.
  const double earliest = now_s + kDepartureEarliest_s;
  auto wait_s = [&](const TrainEvent& t) {
    const double w = std::fmod(t.time_s - earliest, kDay_s);
    return w < 0.0 ? w + kDay_s : w;
  };
  std::vector<std::size_t> choices;
  double first_wait_s = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < timetable.size(); ++i) {
    if (timetable[i].arrival) continue;
    const double w = wait_s(timetable[i]);
    if (w <= kDepartureLatest_s - kDepartureEarliest_s) choices.push_back(i);
    first_wait_s = std::min(first_wait_s, w);
  }
  if (!choices.empty()) return choices;
  for (std::size_t i = 0; i < timetable.size(); ++i)
    if (!timetable[i].arrival && wait_s(timetable[i]) == first_wait_s) choices.push_back(i);
  return choices;
}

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
    if (places_[i].kind == "gate") gates_.push_back(static_cast<int>(i));
  }
}

void CrowdSimulator::set_timetable(std::vector<TrainEvent> timetable) {
  for (const TrainEvent& t : timetable) {
    if (t.gate < 0 || static_cast<std::size_t>(t.gate) >= gates_.size()) {
      throw std::invalid_argument(fmt::format("timetable: gate {} of a train at {} s is not one of the station's {} gates",
                                              t.gate, t.time_s, gates_.size()));
    }
  }
  sort_by_time(timetable);
  timetable_ = std::move(timetable);
  arrivals_.clear();
  for (std::size_t i = 0; i < timetable_.size(); ++i)
    if (timetable_[i].arrival) arrivals_.push_back(i);
  arrivals_cursor_valid_ = false;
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

int CrowdSimulator::departure_gate() {
  if (timetable_.empty()) return pick("gate");
  const std::vector<std::size_t> choices = departure_choices(timetable_, now_s_);
  if (choices.empty()) return pick("gate");  // a timetable of arrivals only: any gate, as without one
  double total = 0.0;
  for (const std::size_t c : choices) total += timetable_[c].passengers;
  double u = rng_.uniform01() * total;
  std::size_t chosen = choices.back();
  for (const std::size_t c : choices) {
    if ((u -= timetable_[c].passengers) < 0.0) {
      chosen = c;
      break;
    }
  }
  return gates_[static_cast<std::size_t>(timetable_[chosen].gate)];
}

void CrowdSimulator::timetable_arrivals() {
  if (arrivals_.empty()) return;
  if (!arrivals_cursor_valid_) {
    // The first arrival at or after the second before this one (where the run started).
    const double start_s = now_s_ - 1.0;
    next_arrival_day_s_ = std::floor(start_s / kDay_s) * kDay_s;
    const double start_clock_s = start_s - next_arrival_day_s_;  // seconds since that midnight
    next_arrival_ = 0;
    while (next_arrival_ < arrivals_.size() && timetable_[arrivals_[next_arrival_]].time_s < start_clock_s) ++next_arrival_;
    if (next_arrival_ == arrivals_.size()) {
      next_arrival_ = 0;
      next_arrival_day_s_ += kDay_s;
    }
    arrivals_cursor_valid_ = true;
  }
  // Each due arrival at the first simulated second at or after its time.
  while (next_arrival_day_s_ + timetable_[arrivals_[next_arrival_]].time_s <= now_s_) {
    const TrainEvent& train = timetable_[arrivals_[next_arrival_]];
    const double expected = train.passengers * profile_.scale;
    auto alighting = static_cast<int>(std::floor(expected));
    if (rng_.bernoulli(expected - alighting)) ++alighting;  // rounded stochastically: right on average
    const int gate = gates_[static_cast<std::size_t>(train.gate)];
    for (int k = 0; k < alighting; ++k) spawn(gate, {pick("entrance")});
    if (++next_arrival_ == arrivals_.size()) {
      next_arrival_ = 0;
      next_arrival_day_s_ += kDay_s;
    }
  }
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
    // then to the gate of their train.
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
      plan.push_back(departure_gate());
      spawn(pick("entrance"), std::move(plan));
    }
    // An arriving train: its passengers come through one gate and walk out.
    if (!timetable_.empty()) {
      timetable_arrivals();
    } else if (now_s_ >= next_train_s_) {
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
