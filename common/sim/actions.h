#pragma once
// The paper's action set A: one cell in any of 8 directions (4 straight, 4 diagonal).
#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace railsan::sim {

enum class Action : std::uint8_t { N = 0, NE, E, SE, S, SW, W, NW };
inline constexpr int kActionCount = 8;

struct Offset {
  int drow;
  int dcol;
};

// North is towards row 0 (the top of the map image).
inline constexpr std::array<Offset, kActionCount> kActionOffsets{{
    {-1, 0}, {-1, 1}, {0, 1}, {1, 1}, {1, 0}, {1, -1}, {0, -1}, {-1, -1}}};

inline constexpr std::array<std::string_view, kActionCount> kActionNames{
    "N", "NE", "E", "SE", "S", "SW", "W", "NW"};

constexpr Offset offset_of(Action a) { return kActionOffsets[static_cast<int>(a)]; }
constexpr std::string_view name_of(Action a) { return kActionNames[static_cast<int>(a)]; }

// An action from its wire/CSV index, or nothing when out of range.
constexpr std::optional<Action> action_from_index(int index) {
  if (index < 0 || index >= kActionCount) return std::nullopt;
  return static_cast<Action>(index);
}

}  // namespace railsan::sim
