#include "mapio/map_loader.h"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <optional>
#include <set>

#include <fmt/format.h>
#include <fmt/std.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <yaml-cpp/yaml.h>

namespace railsan::mapio {
namespace fs = std::filesystem;

namespace {

[[noreturn]] void fail(const fs::path& file, const std::string& problem) {
  throw MapError(fmt::format("{}: {}", file.string(), problem));
}

double number(const YAML::Node& node, const fs::path& file, const char* key) {
  try {
    const double v = node.as<double>();
    if (!std::isfinite(v)) fail(file, fmt::format("'{}' must be a finite number", key));
    return v;
  } catch (const YAML::Exception&) {
    fail(file, fmt::format("'{}' must be a number (line {})", key, node.Mark().line + 1));
  }
}

// The pixel size an image file announces, from its header, before anything is decoded: imread
// allocates the whole image first, so a 60-byte PNG announcing 32000 x 32000 16-bit RGBA pixels
// would cost 8 GB (found by tests/fuzz, map_image). Only the formats the loader documents are
// read: PGM (and its colour sibling PPM), binary or ASCII, and PNG. nullopt: neither.
struct PixelSize {
  std::uint64_t cols = 0, rows = 0;
};
std::optional<PixelSize> announced_size(const fs::path& image) {
  std::ifstream in(image, std::ios::binary);
  std::string head(4096, '\0');  // a Netpbm header with long comments is refused past this
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  if (head.size() >= 24 && head.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0 && head.compare(12, 4, "IHDR") == 0) {
    auto be32 = [&](std::size_t at) {
      std::uint64_t v = 0;
      for (std::size_t i = 0; i < 4; ++i) v = v << 8 | static_cast<unsigned char>(head[at + i]);
      return v;
    };
    return PixelSize{be32(16), be32(20)};
  }
  if (head.size() < 2 || head[0] != 'P' || (head[1] != '2' && head[1] != '3' && head[1] != '5' && head[1] != '6')) {
    return std::nullopt;
  }
  // P2/P5 (PGM), P3/P6 (PPM): whitespace- and comment-separated decimal width, height, maxval.
  std::size_t i = 2;
  std::uint64_t numbers[3] = {};
  for (std::uint64_t& n : numbers) {
    for (;;) {
      while (i < head.size() && std::isspace(static_cast<unsigned char>(head[i]))) ++i;
      if (i >= head.size() || head[i] != '#') break;
      while (i < head.size() && head[i] != '\n' && head[i] != '\r') ++i;
    }
    const std::size_t first = i;
    while (i < head.size() && std::isdigit(static_cast<unsigned char>(head[i])) && i - first < 10) {
      n = n * 10 + static_cast<std::uint64_t>(head[i] - '0');
      ++i;
    }
    if (i == first || (i < head.size() && std::isdigit(static_cast<unsigned char>(head[i])))) return std::nullopt;
  }
  return PixelSize{numbers[0], numbers[1]};
}

}  // namespace

MapMetadata load_map_metadata(const fs::path& yaml_path) {
  std::error_code ec;
  if (fs::is_directory(yaml_path, ec)) fail(yaml_path, "is a folder, not a map file (give the map's YAML file)");
  if (!fs::is_regular_file(yaml_path, ec)) fail(yaml_path, "no such map file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(yaml_path.string());
  } catch (const YAML::Exception& e) {
    fail(yaml_path, fmt::format("not valid YAML (line {}: {})", e.mark.line + 1, e.msg));
  }
  if (!root.IsMap()) fail(yaml_path, "expected a YAML mapping with image, resolution, origin, ...");

  static const std::set<std::string> known{"image", "resolution", "origin", "negate",
                                           "occupied_thresh", "free_thresh", "mode"};
  std::set<std::string> seen;
  for (const auto& kv : root) {
    if (!kv.first.IsScalar()) fail(yaml_path, fmt::format("line {}: a key must be a plain name", kv.first.Mark().line + 1));
    const auto key = kv.first.Scalar();
    if (!seen.insert(key).second) fail(yaml_path, fmt::format("'{}' is given twice (line {})", key, kv.first.Mark().line + 1));
    if (!known.count(key)) {
      fail(yaml_path, fmt::format("unknown key '{}' (known: image, resolution, origin, negate, "
                                  "occupied_thresh, free_thresh, mode)", key));
    }
  }

  MapMetadata meta;
  if (!root["image"] || !root["image"].IsScalar() || root["image"].as<std::string>().empty()) {
    fail(yaml_path, "missing 'image' (the PGM or PNG file of the map)");
  }
  meta.image = fs::path(root["image"].as<std::string>());
  if (meta.image.is_relative()) meta.image = yaml_path.parent_path() / meta.image;

  if (!root["resolution"]) fail(yaml_path, "missing 'resolution' (metres per cell)");
  meta.resolution_m = number(root["resolution"], yaml_path, "resolution");
  if (!(meta.resolution_m > 0.0)) {
    fail(yaml_path, fmt::format("resolution {} must be > 0 metres per cell", meta.resolution_m));
  }

  if (const auto origin = root["origin"]) {
    if (!origin.IsSequence() || origin.size() != 3) fail(yaml_path, "'origin' must be [x, y, yaw]");
    meta.origin_x_m = number(origin[0], yaml_path, "origin[0]");
    meta.origin_y_m = number(origin[1], yaml_path, "origin[1]");
    meta.origin_yaw_rad = number(origin[2], yaml_path, "origin[2]");
  }
  if (const auto negate = root["negate"]) {
    const double v = number(negate, yaml_path, "negate");
    if (v != 0.0 && v != 1.0) fail(yaml_path, fmt::format("negate {} must be 0 or 1", v));
    meta.negate = v == 1.0;
  }
  for (auto [key, target] : {std::pair{"occupied_thresh", &meta.occupied_thresh},
                             std::pair{"free_thresh", &meta.free_thresh}}) {
    if (const auto node = root[key]) {
      *target = number(node, yaml_path, key);
      if (*target < 0.0 || *target > 1.0) fail(yaml_path, fmt::format("{} {} is outside [0, 1]", key, *target));
    }
  }
  if (meta.free_thresh > meta.occupied_thresh) {
    fail(yaml_path, fmt::format("free_thresh {} is above occupied_thresh {}", meta.free_thresh,
                                meta.occupied_thresh));
  }
  if (const auto mode = root["mode"]) {
    if (!mode.IsScalar()) fail(yaml_path, "'mode' must be one of trinary, scale, raw");
    meta.mode = mode.Scalar();
    if (meta.mode != "trinary" && meta.mode != "scale" && meta.mode != "raw") {
      fail(yaml_path, fmt::format("mode '{}' is not one of trinary, scale, raw", meta.mode));
    }
  }
  return meta;
}

cv::Mat1b classify_pixels(const cv::Mat& image, const MapMetadata& meta) {
  CV_Assert(image.channels() == 1 && (image.depth() == CV_8U || image.depth() == CV_32F));
  cv::Mat1f gray;
  image.convertTo(gray, CV_32F);
  cv::Mat1b free(gray.rows, gray.cols, static_cast<unsigned char>(0));
  for (int r = 0; r < gray.rows; ++r) {
    const float* in = gray[r];
    unsigned char* out = free[r];
    for (int c = 0; c < gray.cols; ++c) {
      if (meta.mode == "raw") {
        out[c] = in[c] == 0.0f;  // raw: the pixel is the occupancy value, 0 = free
        continue;
      }
      // ROS: occupancy probability p = (255 - value) / 255, or value / 255 when negated.
      const double p = meta.negate ? in[c] / 255.0 : (255.0 - static_cast<double>(in[c])) / 255.0;
      out[c] = p < meta.free_thresh;
    }
  }
  return free;
}

namespace {
// The image of a map, checked (a file, a PGM or PNG, within the size limits, 8 or 16 bits) and as
// ROS reads it: one channel (the exact mean of the colour channels), and its fully transparent pixels.
struct MapImage {
  cv::Mat gray;
  cv::Mat transparent;  // empty: no alpha channel
};
MapImage read_map_image(const fs::path& yaml_path, const MapMetadata& meta) {
  std::error_code ec;
  if (!fs::is_regular_file(meta.image, ec)) {
    const auto status = fs::status(meta.image, ec);
    if (fs::is_directory(status)) fail(yaml_path, fmt::format("image '{}' is a folder, not an image", meta.image.string()));
    if (fs::exists(status)) fail(yaml_path, fmt::format("image '{}' is not a regular file (a PGM or PNG file)", meta.image.string()));
    fail(yaml_path, fmt::format("image '{}' does not exist", meta.image.string()));
  }
  const auto announced = announced_size(meta.image);
  if (!announced) {
    fail(yaml_path, fmt::format("image '{}' cannot be read: it is neither a PGM nor a PNG file", meta.image.string()));
  }
  if (announced->rows > static_cast<std::uint64_t>(sim::kMaxMapSide) ||
      announced->cols > static_cast<std::uint64_t>(sim::kMaxMapSide) ||
      announced->rows * announced->cols > sim::kMaxMapCells) {
    fail(yaml_path, fmt::format("image '{}' is {} x {} pixels, larger than the limit of {} a side and {} in all",
                                meta.image.string(), announced->rows, announced->cols, sim::kMaxMapSide,
                                sim::kMaxMapCells));
  }
  cv::Mat image;
  try {
    image = cv::imread(meta.image.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    fail(yaml_path, fmt::format("image '{}' cannot be decoded ({})", meta.image.string(), e.err));
  }
  if (image.empty()) {
    fail(yaml_path, fmt::format("image '{}' cannot be read as PGM or PNG", meta.image.string()));
  }
  if (image.rows > sim::kMaxMapSide || image.cols > sim::kMaxMapSide ||
      static_cast<std::size_t>(image.rows) * static_cast<std::size_t>(image.cols) > sim::kMaxMapCells) {
    fail(yaml_path, fmt::format("image '{}' is {} x {} pixels, larger than the limit of {} a side and {} in all",
                                meta.image.string(), image.rows, image.cols, sim::kMaxMapSide,
                                sim::kMaxMapCells));
  }
  if (image.depth() == CV_16U) image.convertTo(image, CV_8U, 1.0 / 257.0);
  if (image.depth() != CV_8U) {
    fail(yaml_path, fmt::format("image '{}' has an unsupported pixel type (8 or 16 bits per channel expected)",
                                meta.image.string()));
  }
  cv::Mat transparent;  // fully transparent pixels are unknown, whatever their colour
  if (image.channels() == 4) {
    cv::extractChannel(image, transparent, 3);
    transparent = transparent == 0;
  }
  cv::Mat gray;
  if (image.channels() == 1) {
    gray = image;
  } else if (image.channels() == 3 || image.channels() == 4) {
    // ROS averages the colour channels and thresholds the exact mean (no rounding to 8 bits).
    std::vector<cv::Mat> planes;
    cv::split(image, planes);
    cv::Mat sum;
    cv::Mat(planes[0]).convertTo(sum, CV_32F);
    cv::add(sum, planes[1], sum, cv::noArray(), CV_32F);
    cv::add(sum, planes[2], sum, cv::noArray(), CV_32F);
    gray = sum / 3.0;
  } else {
    fail(yaml_path, fmt::format("image '{}' has {} channels (1, 3 or 4 expected)", meta.image.string(),
                                image.channels()));
  }
  return {gray, transparent};
}
}  // namespace

sim::StationMap load_station_map(const fs::path& yaml_path) {
  const MapMetadata meta = load_map_metadata(yaml_path);
  const auto [gray, transparent] = read_map_image(yaml_path, meta);
  sim::StationMap map;
  map.free = classify_pixels(gray, meta);
  if (!transparent.empty()) map.free.setTo(0, transparent);
  map.resolution_m = meta.resolution_m;
  map.origin_x_m = meta.origin_x_m;
  map.origin_y_m = meta.origin_y_m;
  map.origin_yaw_rad = meta.origin_yaw_rad;
  map.name = yaml_path.stem().string();
  try {
    sim::validate_station_map(map);
  } catch (const std::invalid_argument& e) {
    fail(yaml_path, e.what());
  }
  return map;
}

cv::Mat_<signed char> map_server_occupancy(const cv::Mat& image, const MapMetadata& meta) {
  CV_Assert(image.channels() == 1 && (image.depth() == CV_8U || image.depth() == CV_32F));
  cv::Mat1f gray;
  image.convertTo(gray, CV_32F);
  cv::Mat_<signed char> out(gray.rows, gray.cols, static_cast<signed char>(kOccupancyUnknown));
  for (int r = 0; r < gray.rows; ++r) {
    for (int c = 0; c < gray.cols; ++c) {
      const double value = gray(r, c);
      if (meta.mode == "raw") {  // the pixel is the occupancy; outside [0, 100] it is unknown
        const double v = std::round(value);
        out(r, c) = v >= 0.0 && v <= 100.0 ? static_cast<signed char>(v) : static_cast<signed char>(kOccupancyUnknown);
        continue;
      }
      const double p = meta.negate ? value / 255.0 : (255.0 - value) / 255.0;
      if (meta.occupied_thresh < p) {
        out(r, c) = kOccupancyOccupied;
      } else if (p < meta.free_thresh) {
        out(r, c) = kOccupancyFree;
      } else if (meta.mode == "scale") {
        const double scaled = std::rint((p - meta.free_thresh) / (meta.occupied_thresh - meta.free_thresh) * 100.0);
        out(r, c) = static_cast<signed char>(scaled);
      }
    }
  }
  return out;
}

cv::Mat_<signed char> load_map_server_occupancy(const fs::path& yaml_path) {
  const MapMetadata meta = load_map_metadata(yaml_path);
  const auto [gray, transparent] = read_map_image(yaml_path, meta);
  cv::Mat_<signed char> occupancy = map_server_occupancy(gray, meta);
  if (!transparent.empty()) occupancy.setTo(kOccupancyUnknown, transparent);
  return occupancy;
}

}  // namespace railsan::mapio
