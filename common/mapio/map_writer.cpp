#include <fstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "mapio/map_loader.h"

namespace railsan::mapio {
namespace fs = std::filesystem;

namespace {

// The P5 bytes are written here rather than by cv::imwrite so that the file is the same byte for
// byte whatever the OpenCV version, and carries the comment line the shipped maps carry.
std::string pgm_bytes(const cv::Mat1b& free, const std::string& comment) {
  std::string out = fmt::format("P5\n# {}\n{} {}\n255\n", comment, free.cols, free.rows);
  out.reserve(out.size() + free.total());
  for (int r = 0; r < free.rows; ++r) {
    for (int c = 0; c < free.cols; ++c) out.push_back(static_cast<char>(free(r, c) != 0 ? 254 : 0));
  }
  return out;
}

std::string yaml_text(const sim::StationMap& map, const std::string& image_name) {
  YAML::Emitter image;  // quotes the name when YAML needs it
  image << image_name;
  return fmt::format("image: {}\nresolution: {}\norigin: [{}, {}, {}]\nnegate: 0\noccupied_thresh: 0.65\n"
                     "free_thresh: 0.196\nmode: trinary\n",
                     image.c_str(), map.resolution_m, map.origin_x_m, map.origin_y_m, map.origin_yaw_rad);
}

void write_file(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw MapError(fmt::format("{}: cannot be written", path.string()));
}

}  // namespace

void write_station_map(const sim::StationMap& map, const fs::path& yaml_path, bool overwrite,
                       const std::string& comment) {
  if (yaml_path.extension() != ".yaml") {
    throw MapError(fmt::format("{}: a map's file name must end in .yaml", yaml_path.string()));
  }
  if (comment.find_first_of("\r\n") != std::string::npos) {
    throw MapError(fmt::format("{}: the image comment must be one line", yaml_path.string()));
  }
  const fs::path image = fs::path(yaml_path).replace_extension(".pgm");
  std::error_code ec;
  for (const fs::path& p : {yaml_path, image}) {
    if (!overwrite && fs::exists(fs::symlink_status(p, ec))) {
      throw MapError(fmt::format("{}: already exists and is not overwritten", p.string()));
    }
  }
  write_file(image, pgm_bytes(map.free, comment));
  write_file(yaml_path, yaml_text(map, image.filename().string()));
}

}  // namespace railsan::mapio
