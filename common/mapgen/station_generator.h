#pragma once
// Station-like maps for training on many stations and testing on stations never trained on.
//
// A generated station, before its random flips (row 0 is the top of the image):
//   - an outer wall, one cell thick;
//   - the platforms at the top (8..14% of the rows): `platforms` free floors side by side,
//     separated by track beds (obstacle strips `track_width` wide) that hang from the top wall
//     and stop short of a walkway joining the platform heads; a long track bed (16+ rows) may
//     have a 2-row crossing;
//   - the ticket gates: a one-cell line across the station with `gate_width`-wide openings every
//     `gate_spacing` cells;
//   - the concourse: rows of square pillars (`pillar_size`), `pillar_spacing` apart within a row
//     and 2..3 spacings apart from row to row, with open floor between the rows; up to `kiosks`
//     free-standing blocks (kiosks, and on larger maps stair wells: 2..5 + rows/20 by
//     3..8 + cols/15 cells); up to `inner_walls` walls from a side wall, each with a doorway;
//   - the shop gallery at the bottom (16..22% of the rows): `shops` shop blocks against the
//     bottom wall with aisles between them, and above them free-standing rows of the same shops
//     4..7-cell passages apart, as far as the gallery reaches.
// Then the whole map is mirrored left-right and/or upside down (platforms at the bottom), each
// with probability 1/2.
//
// Guarantees: the same spec gives the same map bit for bit (base::Rng only); every free cell is
// reachable from every other with straight moves alone, hence with the simulation's 8 moves
// (smaller free pockets are filled in); the free fraction is within
// [kMinFreeFraction, kMaxFreeFraction]. A layout that misses the range is drawn again from the next
// seed stream, up to kMaxAttempts times; then generate_station throws.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sim/station_map.h"

namespace railsan::mapgen {

inline constexpr int kMinSide = 60;   // cells: room for platforms, gates, a concourse and shops
inline constexpr int kMaxSide = 300;  // cells: 90 000 cells, 6.7x Termini's floor
inline constexpr double kMinFreeFraction = 0.45;
inline constexpr double kMaxFreeFraction = 0.85;
inline constexpr int kMaxAttempts = 8;

// Every unset parameter is drawn from the seed within its default range (below), so overriding
// one parameter leaves the draws of the others unchanged. Allowed values: layout_parameters().
struct StationSpec {
  std::uint64_t seed = 1;
  int rows = 100;              // kMinSide..kMaxSide
  int cols = 172;              // kMinSide..kMaxSide
  double resolution_m = 1.0;   // metres per cell, (0, 10]
  std::string name = "station";
  std::optional<int> platforms;       // each layout parameter: unset = drawn (layout_parameters())
  std::optional<int> track_width;
  std::optional<int> pillar_size;
  std::optional<int> pillar_spacing;
  std::optional<int> gate_width;
  std::optional<int> gate_spacing;
  std::optional<int> shops;
  std::optional<int> kiosks;
  std::optional<int> inner_walls;
};

// One overridable layout parameter: its name (the command line's --<name>), its field, the
// values validate() accepts, what it sets and what is drawn when it is unset. The one table
// validate(), the command line and its --help read.
struct LayoutParameter {
  const char* name;
  std::optional<int> StationSpec::*field;
  int min;
  int max;
  const char* meaning;
  const char* drawn;
};
const std::vector<LayoutParameter>& layout_parameters();

// What a generated station holds, as built (the counts of what was placed, which may be fewer
// than asked for kiosks and inner walls when they do not fit).
struct StationFeatures {
  int platforms = 0, track_width = 0, crossings = 0;
  int gate_width = 0, gate_spacing = 0, gate_openings = 0;
  int pillar_size = 0, pillar_spacing = 0, pillars = 0;
  int shops = 0, kiosks = 0, inner_walls = 0;
  int filled_cells = 0;           // free cells in pockets cut off from the main floor, made obstacles
  bool platforms_at_top = true;   // false: flipped upside down
  bool mirrored = false;          // flipped left-right
  int attempt = 0;                // which seed stream gave the layout (0 = the first)
  double free_fraction = 0.0;
};

struct GeneratedStation {
  sim::StationMap map;  // 1 = free; resolution from the spec, origin (0, 0, 0), name from the spec
  StationFeatures features;
};

// Throws std::invalid_argument naming the parameter, its value and the allowed range.
void validate(const StationSpec& spec);

// Validates, then generates (see above). Throws std::invalid_argument when the parameters do not
// fit the size (naming them) or no attempt lands in the free-fraction range.
GeneratedStation generate_station(const StationSpec& spec);

}  // namespace railsan::mapgen
