// The chain of coordinate frames: lat/lng -> WiFi frame metres -> ROS map frame -> cell.
#include <cmath>
#include <filesystem>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "wifi/wifi.h"

namespace railsan::wifi {

namespace {

constexpr double kEarthMeanRadius_m = 6'371'008.8;  // IUGG mean radius

[[noreturn]] void fail(const std::string& file, const std::string& problem) {
  throw std::runtime_error(fmt::format("{}: {}", file, problem));
}

double finite_number(const YAML::Node& node, const std::string& file, const std::string& key) {
  double v = 0.0;
  try {
    v = node.as<double>();
  } catch (const YAML::Exception&) {
    fail(file, fmt::format("wifi.{}: '{}' is not a number (line {})", key, node.IsScalar() ? node.Scalar() : "...",
                           node.Mark().line + 1));
  }
  if (!std::isfinite(v)) fail(file, fmt::format("wifi.{}: must be a finite number", key));
  return v;
}

}  // namespace

StationFrame load_station_frame(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) fail(path, "no such station file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    fail(path, fmt::format("not valid YAML (line {}: {})", e.mark.line + 1, e.msg));
  }
  StationFrame frame;
  if (root.IsNull()) return frame;  // an empty file: every default
  if (!root.IsMap()) fail(path, "expected a YAML mapping with a 'wifi' section");
  const YAML::Node wifi = root["wifi"];
  if (!wifi || wifi.IsNull()) return frame;
  if (!wifi.IsMap()) fail(path, "wifi: expected a mapping of origin_x_m, origin_y_m, rotation_rad, ref_lat_deg, ref_lng_deg");

  const std::pair<const char*, double*> fields[] = {{"origin_x_m", &frame.origin_x_m},
                                                    {"origin_y_m", &frame.origin_y_m},
                                                    {"rotation_rad", &frame.rotation_rad},
                                                    {"ref_lat_deg", &frame.ref_lat_deg},
                                                    {"ref_lng_deg", &frame.ref_lng_deg}};
  for (const auto& kv : wifi) {
    const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
    double* target = nullptr;
    for (const auto& [name, field] : fields)
      if (key == name) target = field;
    if (target == nullptr) {
      fail(path, fmt::format("wifi.{}: unknown key (known: origin_x_m, origin_y_m, rotation_rad, ref_lat_deg, "
                             "ref_lng_deg)", key));
    }
    *target = finite_number(kv.second, path, key);
  }
  if (std::isfinite(frame.ref_lat_deg) && std::fabs(frame.ref_lat_deg) > 90.0) {
    fail(path, fmt::format("wifi.ref_lat_deg: {} is outside [-90, 90]", frame.ref_lat_deg));
  }
  if (std::isfinite(frame.ref_lng_deg) && std::fabs(frame.ref_lng_deg) > 180.0) {
    fail(path, fmt::format("wifi.ref_lng_deg: {} is outside [-180, 180]", frame.ref_lng_deg));
  }
  // A reference is a point: half of one would silently place every lat/lng position nowhere.
  if (std::isfinite(frame.ref_lat_deg) != std::isfinite(frame.ref_lng_deg)) {
    const char* missing = std::isfinite(frame.ref_lat_deg) ? "ref_lng_deg" : "ref_lat_deg";
    fail(path, fmt::format("wifi.{}: missing (give both ref_lat_deg and ref_lng_deg, or neither)", missing));
  }
  return frame;
}

MapPoint to_map_frame(const StationFrame& frame, double x_m, double y_m) {
  const double c = std::cos(frame.rotation_rad), s = std::sin(frame.rotation_rad);
  return {c * x_m - s * y_m + frame.origin_x_m, s * x_m + c * y_m + frame.origin_y_m};
}

std::optional<EastNorth> lat_lng_to_metres(const StationFrame& frame, double lat_deg, double lng_deg) {
  if (!frame.has_geo_reference()) return std::nullopt;
  constexpr double kRadPerDeg = std::numbers::pi / 180.0;
  double dlng = lng_deg - frame.ref_lng_deg;
  // A station across the antimeridian still measures the short way round.
  if (dlng > 180.0) dlng -= 360.0;
  if (dlng < -180.0) dlng += 360.0;
  return EastNorth{kEarthMeanRadius_m * std::cos(frame.ref_lat_deg * kRadPerDeg) * dlng * kRadPerDeg,
                   kEarthMeanRadius_m * (lat_deg - frame.ref_lat_deg) * kRadPerDeg};
}

std::optional<sim::Cell> map_point_to_cell(const sim::StationMap& map, MapPoint point) {
  if (!(map.resolution_m > 0.0)) return std::nullopt;
  const double dx = point.x_m - map.origin_x_m, dy = point.y_m - map.origin_y_m;
  const double c = std::cos(map.origin_yaw_rad), s = std::sin(map.origin_yaw_rad);
  // Into the image's own axes: rotate by -yaw about the origin.
  const double col_f = std::floor((c * dx + s * dy) / map.resolution_m);
  const double row_from_bottom_f = std::floor((-s * dx + c * dy) / map.resolution_m);
  // Compared as doubles first, so that a far-away (or NaN) point never overflows an int.
  if (!(col_f >= 0.0 && col_f < map.cols() && row_from_bottom_f >= 0.0 && row_from_bottom_f < map.rows())) {
    return std::nullopt;
  }
  return sim::Cell{map.rows() - 1 - static_cast<int>(row_from_bottom_f), static_cast<int>(col_f)};
}

std::optional<sim::Cell> to_cell(const StationFrame& frame, const sim::StationMap& map, double x_m, double y_m) {
  return map_point_to_cell(map, to_map_frame(frame, x_m, y_m));
}

}  // namespace railsan::wifi
