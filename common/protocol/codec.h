#pragma once
// The wire encodings of railsan's DDS messages, free of DDS so that they are tested on their own
// and shared by the in-process runner (which must show a policy exactly what the wire would).
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <stdexcept>
#include <vector>

#include <opencv2/core.hpp>

#include "sim/station_map.h"

namespace railsan::protocol {

inline constexpr std::uint32_t kProtocolVersion = 4;  // 2: frames carry the team's cells; 3: robot bodies; 4: agents write in their own partitions

class DecodeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// 16-bit fixed point: q = round(s * 65535). A 100 x 172 map is 34.4 KB instead of 68.8 KB as float,
// so a frame fits in one UDP datagram; the error is at most 1 / (2 * 65535) = 7.7e-6 per cell.
inline constexpr double kPriorityScale = 65535.0;
inline constexpr double kMaxQuantizationError = 0.5 / kPriorityScale;

std::vector<std::uint16_t> quantize_priority(const cv::Mat1f& priority);
// Throws DecodeError when the data does not hold rows * cols values.
cv::Mat1f dequantize_priority(std::span<const std::uint16_t> q, int rows, int cols);

// What a policy observes of the priority map: exactly what crosses the wire.
cv::Mat1f observed_priority(const cv::Mat1f& priority);

// The free mask as a row-major bit field (bit i % 8 of byte i / 8).
std::vector<std::uint8_t> pack_free_mask(const cv::Mat1b& free);
cv::Mat1b unpack_free_mask(std::span<const std::uint8_t> bits, int rows, int cols);

// FNV-1a over the dimensions and the free mask: agents prove they hold the server's map.
std::uint64_t map_hash(const sim::StationMap& map);

// Free text from the wire that railsan writes into run folders and logs (a hello's policy name):
// 1 to kMaxNameLength characters of [A-Za-z0-9_.:+-]; nothing that could split a CSV row or a
// log line, or pass for another field.
inline constexpr std::size_t kMaxNameLength = 64;
bool valid_name(std::string_view text);
// The text for a log line: printable ASCII kept, everything else as \xNN, at most 80 characters
// (then "...").
std::string printable(std::string_view text);

// FNV-1a 64 of a byte string, continuing from `h` (the offset basis by default): the map hash
// above and the checkpoints' checksums.
inline constexpr std::uint64_t kFnv1aOffset = 0xcbf29ce484222325ULL;
std::uint64_t fnv1a64(std::span<const std::uint8_t> bytes, std::uint64_t h = kFnv1aOffset);

}  // namespace railsan::protocol
