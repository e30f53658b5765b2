// `railsan map generate`: a station-like map from a seed (common/mapgen), written in the ROS
// map_server format (common/mapio).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include <fmt/format.h>

#include "commands.h"
#include "mapgen/station_generator.h"
#include "mapio/map_loader.h"

namespace railsan::cli {
namespace fs = std::filesystem;

namespace {

struct GenerateOptions {
  mapgen::StationSpec spec;
  std::string out;
  bool force = false;
  std::vector<int> values = std::vector<int>(mapgen::layout_parameters().size());  // one per layout parameter
  std::vector<CLI::Option*> given;
};

// The command that makes this map again: it goes into the PGM's comment line.
std::string command_line(const mapgen::StationSpec& spec) {
  std::string line = fmt::format("railsan map generate --seed {} --rows {} --cols {}", spec.seed, spec.rows, spec.cols);
  if (spec.resolution_m != 1.0) line += fmt::format(" --resolution {}", spec.resolution_m);
  for (const mapgen::LayoutParameter& p : mapgen::layout_parameters()) {
    if (const auto& v = spec.*p.field) line += fmt::format(" --{} {}", p.name, *v);
  }
  return line;
}

std::string out_folder_check(const std::string& value) {
  const fs::path path(value);
  if (path.extension() != ".yaml") return fmt::format("'{}' must end in .yaml (the image goes beside it as .pgm)", value);
  const fs::path folder = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return fmt::format("folder '{}' does not exist", folder.string());
  return {};
}

void generate(GenerateOptions& o) {
  const auto& table = mapgen::layout_parameters();
  for (std::size_t i = 0; i < table.size(); ++i) {
    if (o.given[i]->count() > 0) o.spec.*table[i].field = o.values[i];
  }
  const fs::path yaml(o.out);
  const fs::path image = fs::path(yaml).replace_extension(".pgm");
  for (const fs::path& p : {yaml, image}) {
    std::error_code ec;
    if (!o.force && fs::exists(fs::symlink_status(p, ec))) {
      throw std::invalid_argument(fmt::format("--out {}: {} exists (--force overwrites it)", o.out, p.string()));
    }
  }
  o.spec.name = yaml.stem().string();
  const mapgen::GeneratedStation station = mapgen::generate_station(o.spec);
  mapio::write_station_map(station.map, yaml, o.force, command_line(o.spec));
  const mapgen::StationFeatures& f = station.features;
  std::printf("%s: %d rows x %d cols, %zu free cells (%.1f%%); %d platforms (%s), %d gate openings, %d pillars, "
              "%d shops, %d kiosks, %d inner walls\n",
              o.out.c_str(), station.map.rows(), station.map.cols(), station.map.free_cells(), 100.0 * f.free_fraction,
              f.platforms, f.platforms_at_top ? "top" : "bottom", f.gate_openings, f.pillars, f.shops, f.kiosks,
              f.inner_walls);
}

}  // namespace

CLI::App* add_map_generate_command(CLI::App& map) {
  auto* cmd = map.add_subcommand(
      "generate",
      "write a station-like map from a seed: platforms with track beds, a ticket-gate line, a concourse with pillars, "
      "kiosks and inner walls, a shop gallery; every free cell reachable, free fraction in 0.45..0.85. Each layout "
      "option left out is drawn from the seed (overriding one leaves the others' draws unchanged)");
  auto o = std::make_shared<GenerateOptions>();
  cmd->add_option("--seed", o->spec.seed, "the seed: the same options give the same files byte for byte")->required();
  cmd->add_option("--rows", o->spec.rows, "cells from top to bottom")
      ->required()->check(CLI::Range(mapgen::kMinSide, mapgen::kMaxSide));
  cmd->add_option("--cols", o->spec.cols, "cells from left to right")
      ->required()->check(CLI::Range(mapgen::kMinSide, mapgen::kMaxSide));
  cmd->add_option("--resolution", o->spec.resolution_m, "metres per cell, in (0, 10]")->capture_default_str();
  const auto& table = mapgen::layout_parameters();
  for (std::size_t i = 0; i < table.size(); ++i) {
    const std::string help = fmt::format("{}; unset: {}", table[i].meaning, table[i].drawn);
    o->given.push_back(cmd->add_option(fmt::format("--{}", table[i].name), o->values[i], help)
                           ->check(CLI::Range(table[i].min, table[i].max)));
  }
  cmd->add_option("--out", o->out, "the map's YAML file (F.yaml; the image is written beside it as F.pgm)")
      ->required()->check(CLI::Validator(out_folder_check, "FILE.yaml", "in an existing folder"));
  cmd->add_flag("--force", o->force, "overwrite F.yaml and F.pgm if they exist");
  cmd->callback([o] { generate(*o); });
  return cmd;
}

}  // namespace railsan::cli
