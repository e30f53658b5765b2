// The station generator (common/mapgen), its map writer (common/mapio) and `railsan map generate`.
// Connectivity, features and file formats are checked by this file's own routes (a BFS, a flood
// fill of obstacles, a PGM header parser, yaml-cpp on the YAML), not by the generator's.
#include <sys/wait.h>

#include <cstdlib>
#include <algorithm>
#include <deque>
#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "mapgen/station_generator.h"
#include "mapio/map_loader.h"
#include "scratch_dir.h"

namespace railsan::mapgen {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Free cells reached from the first free cell with the 4 straight moves.
std::size_t reached_from_first_free(const cv::Mat1b& free) {
  std::vector<char> seen(free.total(), 0);
  std::deque<std::pair<int, int>> queue;
  for (int i = 0; i < static_cast<int>(free.total()) && queue.empty(); ++i) {
    if (free(i / free.cols, i % free.cols)) {
      queue.emplace_back(i / free.cols, i % free.cols);
      seen[static_cast<std::size_t>(i)] = 1;
    }
  }
  std::size_t reached = 0;
  while (!queue.empty()) {
    const auto [r, c] = queue.front();
    queue.pop_front();
    ++reached;
    for (const auto& [dr, dc] : {std::pair{-1, 0}, {1, 0}, {0, -1}, {0, 1}}) {
      const int nr = r + dr, nc = c + dc;
      if (nr < 0 || nc < 0 || nr >= free.rows || nc >= free.cols || !free(nr, nc)) continue;
      auto& s = seen[static_cast<std::size_t>(nr * free.cols + nc)];
      if (!s) {
        s = 1;
        queue.emplace_back(nr, nc);
      }
    }
  }
  return reached;
}

// An obstacle region (4-connected) that touches no border cell: a pillar, a kiosk, a free shop.
struct Block {
  int top, left, height, width, cells;
  bool rectangle() const { return cells == height * width; }
};
std::vector<Block> free_standing_blocks(const cv::Mat1b& free) {
  std::vector<char> seen(free.total(), 0);
  std::vector<Block> blocks;
  for (int r0 = 0; r0 < free.rows; ++r0) {
    for (int c0 = 0; c0 < free.cols; ++c0) {
      if (free(r0, c0) || seen[static_cast<std::size_t>(r0 * free.cols + c0)]) continue;
      int top = r0, bottom = r0, left = c0, right = c0, cells = 0;
      bool border = false;
      std::vector<std::pair<int, int>> stack{{r0, c0}};
      seen[static_cast<std::size_t>(r0 * free.cols + c0)] = 1;
      while (!stack.empty()) {
        const auto [r, c] = stack.back();
        stack.pop_back();
        ++cells;
        top = std::min(top, r), bottom = std::max(bottom, r), left = std::min(left, c), right = std::max(right, c);
        border = border || r == 0 || c == 0 || r == free.rows - 1 || c == free.cols - 1;
        for (const auto& [dr, dc] : {std::pair{-1, 0}, {1, 0}, {0, -1}, {0, 1}}) {
          const int nr = r + dr, nc = c + dc;
          if (nr < 0 || nc < 0 || nr >= free.rows || nc >= free.cols || free(nr, nc)) continue;
          auto& s = seen[static_cast<std::size_t>(nr * free.cols + nc)];
          if (!s) {
            s = 1;
            stack.emplace_back(nr, nc);
          }
        }
      }
      if (!border) blocks.push_back({top, left, bottom - top + 1, right - left + 1, cells});
    }
  }
  return blocks;
}

// The runs of equal cells along row `row` between columns 1 and cols-2: (value, start, length).
struct CellRun {
  bool free;
  int start, length;
};
std::vector<CellRun> runs(const cv::Mat1b& free, int row) {
  std::vector<CellRun> out;
  for (int c = 1; c < free.cols - 1; ++c) {
    const bool f = free(row, c) != 0;
    if (out.empty() || out.back().free != f) out.push_back({f, c, 0});
    ++out.back().length;
  }
  return out;
}
std::vector<CellRun> runs_of(const std::vector<CellRun>& all, bool free) {
  std::vector<CellRun> out;
  for (const CellRun& r : all) {
    if (r.free == free) out.push_back(r);
  }
  return out;
}

// A row that is mostly obstacle with openings of `width` every `spacing` cells: the gate line.
// The opening at either end may be cut short by the side wall (either end: maps may be mirrored).
bool is_gate_row(const cv::Mat1b& free, int row, int width, int spacing) {
  const auto all = runs(free, row);
  const auto openings = runs_of(all, true);
  if (openings.size() < 2 || cv::countNonZero(free.row(row)) * 2 > free.cols) return false;
  for (std::size_t i = 0; i < openings.size(); ++i) {
    const bool end = i == 0 || i + 1 == openings.size();
    if (end ? openings[i].length > width : openings[i].length != width) return false;
  }
  for (std::size_t i = 1; i + 1 < all.size(); ++i) {  // a gate post: obstacle between two openings
    if (!all[i].free && all[i].length != spacing - width) return false;
  }
  return true;
}

bool equal(const cv::Mat1b& a, const cv::Mat1b& b) {
  return a.size() == b.size() && cv::countNonZero(a != b) == 0;
}

StationSpec spec_of(std::uint64_t seed, int rows, int cols) {
  StationSpec s;
  s.seed = seed;
  s.rows = rows;
  s.cols = cols;
  return s;
}

class Mapgen : public ::testing::Test {
 protected:
  void SetUp() override { scratch_ = std::make_unique<test::ScratchDir>("railsan_mapgen"); }
  fs::path dir() const { return scratch_->path(); }
  std::unique_ptr<test::ScratchDir> scratch_;
};

TEST_F(Mapgen, TheSameSpecWritesTheSameBytes) {
  StationSpec spec = spec_of(42, 90, 140);
  fs::create_directories(dir() / "a");
  fs::create_directories(dir() / "b");
  mapio::write_station_map(generate_station(spec).map, dir() / "a" / "s.yaml", false, "c");
  mapio::write_station_map(generate_station(spec).map, dir() / "b" / "s.yaml", false, "c");
  for (const char* name : {"s.yaml", "s.pgm"}) {
    const std::string a = test::read_file(dir() / "a" / name), b = test::read_file(dir() / "b" / name);
    EXPECT_FALSE(a.empty()) << name;
    EXPECT_EQ(a, b) << name;
  }
}

TEST_F(Mapgen, DifferentSeedsGiveDifferentMaps) {
  std::vector<cv::Mat1b> maps;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) maps.push_back(generate_station(spec_of(seed, 100, 172)).map.free);
  for (std::size_t i = 0; i < maps.size(); ++i) {
    for (std::size_t j = i + 1; j < maps.size(); ++j) EXPECT_FALSE(equal(maps[i], maps[j])) << "seeds " << i + 1 << ", " << j + 1;
  }
}

// Every corner of the size range, and the largest the issue names, with several seeds: written,
// loaded back by the real loader, one connected region, within the free-fraction range.
TEST_F(Mapgen, EverySizeLoadsBackConnectedWithinTheFreeRange) {
  for (const auto& [rows, cols] : {std::pair{60, 60}, {60, 300}, {300, 60}, {300, 300}, {200, 300}, {100, 172}}) {
    for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
      SCOPED_TRACE(testing::Message() << rows << " x " << cols << " seed " << seed);
      const GeneratedStation station = generate_station(spec_of(seed, rows, cols));
      ASSERT_EQ(station.map.rows(), rows);
      ASSERT_EQ(station.map.cols(), cols);
      const fs::path yaml = dir() / "m.yaml";
      mapio::write_station_map(station.map, yaml, true, "test");
      const sim::StationMap loaded = mapio::load_station_map(yaml);
      EXPECT_TRUE(equal(loaded.free, station.map.free));
      EXPECT_EQ(loaded.resolution_m, 1.0);
      const std::size_t free = loaded.free_cells();
      EXPECT_EQ(reached_from_first_free(loaded.free), free);
      const double fraction = static_cast<double>(free) / (rows * cols);
      EXPECT_GE(fraction, kMinFreeFraction);
      EXPECT_LE(fraction, kMaxFreeFraction);
      EXPECT_DOUBLE_EQ(fraction, station.features.free_fraction);
      // The outer wall.
      EXPECT_EQ(cv::countNonZero(loaded.free.row(0)) + cv::countNonZero(loaded.free.row(rows - 1)) +
                    cv::countNonZero(loaded.free.col(0)) + cv::countNonZero(loaded.free.col(cols - 1)),
                0);
    }
  }
}

// With the layout given: 60 columns have 58 inside the walls; 5 platforms with tracks of 2 leave
// 58 - 4 * 2 = 50 cells of floor, 10 a platform. 4 shops a row: 58 / 4 = 14 a shop and its aisle.
TEST_F(Mapgen, TheFeaturesAreWhereTheSpecPutsThem) {
  for (std::uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {
    SCOPED_TRACE(testing::Message() << "seed " << seed);
    StationSpec spec = spec_of(seed, 120, 60);
    spec.platforms = 5, spec.track_width = 2, spec.pillar_size = 2, spec.pillar_spacing = 9;
    spec.gate_width = 3, spec.gate_spacing = 8, spec.shops = 4, spec.kiosks = 0, spec.inner_walls = 0;
    const GeneratedStation station = generate_station(spec);
    const cv::Mat1b& free = station.map.free;
    const bool top = station.features.platforms_at_top;

    const auto platform_row = runs(free, top ? 1 : free.rows - 2);
    ASSERT_EQ(runs_of(platform_row, true).size(), 5u);
    for (const CellRun& r : runs_of(platform_row, true)) EXPECT_EQ(r.length, 10);
    for (const CellRun& r : runs_of(platform_row, false)) EXPECT_EQ(r.length, 2);

    // The shops stand against the far wall: 4 obstacle runs of 14 minus the aisle, 3..11 each.
    const auto shop_row = runs_of(runs(free, top ? free.rows - 2 : 1), false);
    ASSERT_EQ(shop_row.size(), 4u);
    for (const CellRun& r : shop_row) EXPECT_EQ(shop_row[0].length, r.length);
    EXPECT_GE(shop_row[0].length, 3);
    EXPECT_LE(shop_row[0].length, 11);

    int gate_rows = 0;
    for (int r = 1; r < free.rows - 1; ++r) gate_rows += is_gate_row(free, r, 3, 8);
    EXPECT_EQ(gate_rows, 1);

    // Pillars: free-standing 2 x 2 squares on a 9-cell grid (shops are at least 6 deep).
    std::vector<Block> pillars;
    for (const Block& b : free_standing_blocks(free)) {
      if (b.rectangle() && b.height == 2 && b.width == 2) pillars.push_back(b);
    }
    // The concourse spans at least 67 rows (120 minus walls, 10+ platform rows, 2+ walkway rows,
    // the gate line, 3 clear rows each side and a gallery of at most 26) and 54 columns: 6 pillars
    // a row (52 / 9 + 1) in rows 18 or 27 apart, so at least 3 rows.
    EXPECT_GE(pillars.size(), 18u);
    EXPECT_EQ(static_cast<int>(pillars.size()), station.features.pillars);
    for (const Block& p : pillars) {
      EXPECT_EQ((p.top - pillars[0].top) % 9, 0);
      EXPECT_EQ((p.left - pillars[0].left) % 9, 0);
    }
  }
}

// An inner wall: in one row, from a side wall, an obstacle run, a 3-cell doorway and another
// obstacle run, together at least a quarter of the interior, with free rows above and below.
int inner_walls_in(const cv::Mat1b& free) {
  int found = 0;
  for (int r = 2; r < free.rows - 2; ++r) {
    auto row = runs(free, r);
    if (row.size() < 3) continue;
    for (const bool from_left : {true, false}) {
      if (!from_left) std::reverse(row.begin(), row.end());
      const int span = row[0].length + row[1].length + row[2].length;
      const int first = from_left ? 1 : free.cols - 1 - span;
      const bool isolated = cv::countNonZero(free.row(r - 1).colRange(first, first + span)) == span &&
                            cv::countNonZero(free.row(r + 1).colRange(first, first + span)) == span;
      found += !row[0].free && row[1].free && row[1].length == 3 && !row[2].free && span * 4 >= free.cols - 2 && isolated;
    }
  }
  return found;
}

TEST_F(Mapgen, KiosksAndInnerWallsAppearWhenAsked) {
  for (std::uint64_t seed : {7u, 8u, 9u}) {
    SCOPED_TRACE(testing::Message() << "seed " << seed);
    StationSpec spec = spec_of(seed, 200, 300);
    spec.kiosks = 6, spec.inner_walls = 2, spec.pillar_size = 1, spec.shops = 5, spec.track_width = 2;
    const GeneratedStation station = generate_station(spec);
    EXPECT_EQ(station.features.kiosks, 6);
    EXPECT_EQ(station.features.inner_walls, 2);
    // Pillars are 1 cell; gate posts and the far end of an inner wall are 1 row; the end of a track
    // bed cut off by a crossing is 2 wide; a shop is 298 / 5 = 59 cells minus a 3..5 aisle, 54..56
    // wide; a kiosk is 2..5 + 200 / 20 = 15 by 3..8 + 300 / 15 = 28. So the other free-standing
    // blocks are the kiosks.
    int kiosks = 0;
    for (const Block& b : free_standing_blocks(station.map.free)) {
      kiosks += b.rectangle() && b.height >= 2 && b.height <= 15 && b.width >= 3 && b.width <= 28;
    }
    EXPECT_EQ(kiosks, 6);
    EXPECT_EQ(inner_walls_in(station.map.free), 2);
  }
}

// Overriding a parameter replaces its draw but leaves the others' draws as they were.
TEST_F(Mapgen, AnOverrideLeavesTheOtherDrawsAlone) {
  const StationFeatures drawn = generate_station(spec_of(11, 100, 172)).features;
  StationSpec spec = spec_of(11, 100, 172);
  spec.platforms = drawn.platforms + 2;
  const StationFeatures changed = generate_station(spec).features;
  EXPECT_EQ(changed.platforms, drawn.platforms + 2);
  EXPECT_EQ(changed.pillar_spacing, drawn.pillar_spacing);
  EXPECT_EQ(changed.pillar_size, drawn.pillar_size);
  EXPECT_EQ(changed.gate_width, drawn.gate_width);
  EXPECT_EQ(changed.gate_spacing, drawn.gate_spacing);
}

TEST_F(Mapgen, BadSpecsAreRefusedNamingTheParameter) {
  auto message = [](StationSpec s) -> std::string {
    try {
      generate_station(s);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "accepted";
  };
  EXPECT_THAT(message(spec_of(1, 59, 100)), HasSubstr("rows 59 is outside 60..300"));
  EXPECT_THAT(message(spec_of(1, 100, 301)), HasSubstr("cols 301 is outside 60..300"));
  StationSpec s = spec_of(1, 100, 60);
  s.platforms = 20;  // 20 platforms of 3 cells and 19 tracks of 1 need 79 of the 58 columns
  EXPECT_THAT(message(s), HasSubstr("platforms 20: at most 14 fit in 60 columns"));
  s.platforms = 41;
  EXPECT_THAT(message(s), HasSubstr("platforms 41 is outside 1..40"));
  s = spec_of(1, 100, 60);
  s.pillar_size = 3, s.pillar_spacing = 4;
  EXPECT_THAT(message(s), HasSubstr("pillar-spacing 4 must be at least pillar-size 3 + 2"));
  s = spec_of(1, 100, 60);
  s.gate_width = 5, s.gate_spacing = 5;
  EXPECT_THAT(message(s), HasSubstr("gate-spacing 5 must exceed gate-width 5"));
  s = spec_of(1, 100, 60);
  s.resolution_m = 0.0;
  EXPECT_THAT(message(s), HasSubstr("resolution 0 m/cell is outside (0, 10]"));
  // An empty hall: one platform, no shops, kiosks or inner walls, one pillar every 60 cells. Only
  // the walls (4 * 99 cells) and the gate line (most of 98 cells) are obstacles: about 95% free.
  s = spec_of(1, 100, 100);
  s.platforms = 1, s.shops = 0, s.kiosks = 0, s.inner_walls = 0, s.pillar_spacing = 60;
  EXPECT_THAT(message(s), HasSubstr("free fraction within 0.45..0.85 after 8 attempts"));
}

// What map_server reads: a binary PGM (P5, width height, maxval 255) of 254 (free) and 0, and the
// YAML keys with their values.
TEST_F(Mapgen, TheFilesAreInTheMapServerFormat) {
  const GeneratedStation station = generate_station(spec_of(5, 70, 130));
  const fs::path yaml = dir() / "st.yaml";
  mapio::write_station_map(station.map, yaml, false, "railsan map generate --seed 5");
  const std::string pgm = test::read_file(dir() / "st.pgm");
  const std::string header = "P5\n# railsan map generate --seed 5\n130 70\n255\n";
  ASSERT_EQ(pgm.substr(0, header.size()), header);
  ASSERT_EQ(pgm.size(), header.size() + 70 * 130);
  std::size_t free = 0;
  for (std::size_t i = header.size(); i < pgm.size(); ++i) {
    const auto v = static_cast<unsigned char>(pgm[i]);
    ASSERT_TRUE(v == 0 || v == 254) << int(v);
    const int cell = static_cast<int>(i - header.size());
    EXPECT_EQ(v == 254, station.map.free(cell / 130, cell % 130) != 0);
    free += v == 254;
  }
  EXPECT_EQ(free, station.map.free_cells());

  const YAML::Node root = YAML::LoadFile(yaml.string());
  EXPECT_EQ(root["image"].as<std::string>(), "st.pgm");
  EXPECT_EQ(root["resolution"].as<double>(), 1.0);
  ASSERT_EQ(root["origin"].size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(root["origin"][i].as<double>(), 0.0);
  EXPECT_EQ(root["negate"].as<int>(), 0);
  EXPECT_EQ(root["occupied_thresh"].as<double>(), 0.65);
  EXPECT_EQ(root["free_thresh"].as<double>(), 0.196);
  EXPECT_EQ(root["mode"].as<std::string>(), "trinary");
  EXPECT_EQ(root.size(), 7u);
}

TEST_F(Mapgen, TheWriterRefusesToOverwrite) {
  const GeneratedStation station = generate_station(spec_of(5, 60, 60));
  const fs::path yaml = dir() / "w.yaml";
  mapio::write_station_map(station.map, yaml, false, "x");
  EXPECT_THROW(
      {
        try {
          mapio::write_station_map(station.map, yaml, false, "x");
        } catch (const mapio::MapError& e) {
          EXPECT_THAT(e.what(), HasSubstr("w.yaml: already exists"));
          throw;
        }
      },
      mapio::MapError);
  fs::remove(yaml);  // the image alone is enough to refuse
  EXPECT_THROW(mapio::write_station_map(station.map, yaml, false, "x"), mapio::MapError);
  EXPECT_NO_THROW(mapio::write_station_map(station.map, yaml, true, "x"));
  EXPECT_THROW(mapio::write_station_map(station.map, dir() / "w.yml", true, "x"), mapio::MapError);
}

// ---- the command line ----

const std::string kRailsan = std::string(RAILSAN_BIN_DIR) + "/railsan";

struct Result {
  int code;
  std::string out, err;
};

class MapgenCli : public Mapgen {
 protected:
  Result run(const std::string& args) {
    const fs::path out = dir() / "stdout", err = dir() / "stderr";
    const std::string cmd = kRailsan + " " + args + " >" + out.string() + " 2>" + err.string() + " </dev/null";
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, test::read_file(out), test::read_file(err)};
  }
};

TEST_F(MapgenCli, AGeneratedStationIsPlayable) {
  const std::string yaml = (dir() / "gen.yaml").string();
  const Result g = run("map generate --seed 3 --rows 70 --cols 90 --out " + yaml);
  ASSERT_EQ(g.code, 0) << g.err;
  EXPECT_THAT(g.out, HasSubstr(yaml + ": 70 rows x 90 cols"));
  const Result check = run("map " + yaml);
  ASSERT_EQ(check.code, 0) << check.err;
  EXPECT_THAT(check.out, HasSubstr("70 rows x 90 cols"));
  const fs::path out = dir() / "run";
  const Result r = run("run --map " + yaml + " --policy greedy --robots 2 --episodes 1 --set episode.max_steps=20 "
                       "--runtime in-process --no-progress --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto summary = nlohmann::json::parse(test::read_file(out / "summary.json"));
  EXPECT_EQ(summary["episodes_completed"], 1);
  EXPECT_EQ(summary["robots"], 2);
}

TEST_F(MapgenCli, TheSameOptionsGiveTheSameFilesAndTheCommandIsInTheImage) {
  const std::string options = "map generate --seed 9 --rows 64 --cols 80 --platforms 4";
  ASSERT_EQ(run(options + " --out " + (dir() / "a.yaml").string()).code, 0);
  ASSERT_EQ(run(options + " --out " + (dir() / "b.yaml").string()).code, 0);
  const std::string a = test::read_file(dir() / "a.pgm");
  EXPECT_EQ(a, test::read_file(dir() / "b.pgm"));
  const std::string header = "P5\n# railsan map generate --seed 9 --rows 64 --cols 80 --platforms 4\n80 64\n255\n";
  EXPECT_EQ(a.substr(0, header.size()), header);
  EXPECT_EQ(a.size(), header.size() + 64 * 80);
}

TEST_F(MapgenCli, AnExistingMapIsKeptWithoutForce) {
  const std::string out = " --out " + (dir() / "k.yaml").string();
  ASSERT_EQ(run("map generate --seed 1 --rows 60 --cols 60" + out).code, 0);
  const std::string before = test::read_file(dir() / "k.pgm");
  const Result again = run("map generate --seed 2 --rows 60 --cols 60" + out);
  EXPECT_NE(again.code, 0);
  EXPECT_THAT(again.err, HasSubstr("exists (--force overwrites it)"));
  EXPECT_EQ(test::read_file(dir() / "k.pgm"), before);
  ASSERT_EQ(run("map generate --seed 2 --rows 60 --cols 60 --force" + out).code, 0);
  EXPECT_NE(test::read_file(dir() / "k.pgm"), before);
}

TEST_F(MapgenCli, BadOptionsAreRefusedNamingTheOption) {
  const std::string out = " --out " + (dir() / "x.yaml").string();
  const std::vector<std::pair<std::string, std::string>> cases{
      {"--seed 1 --rows 59 --cols 100" + out, "--rows"},
      {"--seed 1 --rows 100 --cols 301" + out, "--cols"},
      {"--seed 1 --rows abc --cols 100" + out, "--rows"},
      {"--rows 100 --cols 100" + out, "--seed"},
      {"--seed 1 --rows 100 --cols 100 --out " + (dir() / "no" / "such" / "x.yaml").string(), "--out"},
      {"--seed 1 --rows 100 --cols 100 --out " + (dir() / "x.pgm").string(), "--out"},
      {"--seed 1 --rows 100 --cols 60 --platforms 30" + out, "platforms 30: at most 14 fit"},
      {"--seed 1 --rows 100 --cols 60 --platforms 0" + out, "--platforms"},
      {"--seed 1 --rows 100 --cols 60 --pillar-size 3 --pillar-spacing 4" + out, "pillar-spacing 4"},
      {"--seed 1 --rows 100 --cols 60 --resolution 0" + out, "resolution 0"},
  };
  for (const auto& [args, named] : cases) {
    const Result r = run("map generate " + args);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_THAT(r.err, HasSubstr(named)) << args;
    EXPECT_FALSE(fs::exists(dir() / "x.yaml")) << args;
  }
}

TEST_F(MapgenCli, HelpExplainsEveryOption) {
  const Result r = run("map generate --help");
  ASSERT_EQ(r.code, 0);
  for (const std::string option : {"--seed", "--rows", "--cols", "--resolution", "--out", "--force"}) {
    EXPECT_THAT(r.out, HasSubstr(option));
  }
  for (const LayoutParameter& p : layout_parameters()) {
    EXPECT_THAT(r.out, HasSubstr(std::string("--") + p.name));
    EXPECT_THAT(r.out, HasSubstr(p.meaning));
    EXPECT_THAT(r.out, HasSubstr(p.drawn));
  }
}

}  // namespace
}  // namespace railsan::mapgen
