#include "team_file.h"

#include <fstream>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace railsan::cli {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
// An integer field in [min, max]. Not json::get<int>: it converts 1e300 (undefined behaviour),
// 2.5 and 4294967297 to some int without a word (found by tests/fuzz, team_file).
std::int64_t integer(const json& value, const std::string& what, std::int64_t min, std::int64_t max) {
  const bool fits = value.is_number_unsigned() ? value.get<std::uint64_t>() <= static_cast<std::uint64_t>(max)
                                               : value.is_number_integer() && value.get<std::int64_t>() <= max;
  if (!fits || value.get<std::int64_t>() < min) {
    throw std::invalid_argument(fmt::format("{} must be an integer from {} to {}", what, min, max));
  }
  return value.get<std::int64_t>();
}

std::vector<int> integers(const json& value, const std::string& what) {
  if (!value.is_array()) throw std::invalid_argument(fmt::format("{} must be a list of integers", what));
  std::vector<int> out;
  for (const json& v : value) {
    out.push_back(static_cast<int>(integer(v, what, std::numeric_limits<int>::min(), std::numeric_limits<int>::max())));
  }
  return out;
}
}  // namespace

fs::path team_file(const fs::path& dir) { return dir / "team.json"; }

std::optional<TeamFile> read_team(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(team_file(dir), ec)) return std::nullopt;
  try {
    std::ifstream in(team_file(dir));
    const json j = json::parse(in);
    TeamFile t;
    t.preset = j.at("preset").get<std::string>();
    t.robots = static_cast<int>(integer(j.at("robots"), "robots", 1, std::numeric_limits<int>::max()));
    t.station = j.at("station").get<std::string>();
    const json& seed = j.at("seed");
    if (!seed.is_number_unsigned() && !(seed.is_number_integer() && seed.get<std::int64_t>() >= 0)) {
      throw std::invalid_argument("seed must be a non-negative integer");
    }
    t.seed = seed.get<std::uint64_t>();
    t.episodes = static_cast<int>(integer(j.at("episodes"), "episodes", 0, std::numeric_limits<int>::max()));
    if (j.contains("footprints") || j.contains("speeds")) {
      const auto f = integers(j.at("footprints"), "footprints");
      const auto v = integers(j.at("speeds"), "speeds");
      if (f.size() != static_cast<std::size_t>(t.robots) || v.size() != f.size()) {
        throw std::invalid_argument(fmt::format("footprints and speeds must list {} robots", t.robots));
      }
      for (std::size_t k = 0; k < f.size(); ++k) {
        t.bodies.push_back({f[k], v[k]});
        sim::validate_body(t.bodies.back(), static_cast<int>(k));
      }
    }
    return t;
  } catch (const std::exception& e) {
    throw std::invalid_argument(fmt::format("{}: not a valid team file: {}", team_file(dir).string(), e.what()));
  }
}

void write_team(const fs::path& dir, const TeamFile& t) {
  json j{{"preset", t.preset}, {"robots", t.robots}, {"station", t.station}, {"seed", t.seed}, {"episodes", t.episodes}};
  if (!t.bodies.empty()) {
    std::vector<int> f, v;
    for (const auto& b : t.bodies) f.push_back(b.footprint_radius_cells), v.push_back(b.speed_cells);
    j["footprints"] = f;
    j["speeds"] = v;
  }
  const fs::path tmp = team_file(dir).string() + ".tmp";
  std::ofstream(tmp) << j.dump(2) << "\n";
  fs::rename(tmp, team_file(dir));
}

}  // namespace railsan::cli
