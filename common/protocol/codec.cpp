#include "protocol/codec.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace railsan::protocol {

std::vector<std::uint16_t> quantize_priority(const cv::Mat1f& priority) {
  std::vector<std::uint16_t> q(priority.total());
  std::size_t i = 0;
  for (int r = 0; r < priority.rows; ++r) {
    const float* row = priority[r];
    for (int c = 0; c < priority.cols; ++c) {
      // Clamped to [0, 1] (NaN to 0), then rounded half away from zero: for a non-negative x,
      // truncating x + 0.5 is std::lround(x), and it is exact here (x = s * 65535 needs at most 40
      // of double's 53 bits). It vectorises; the std::lround call per cell cost 2/3 of a frame.
      const float v = row[c];
      const float s = v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;
      q[i++] = static_cast<std::uint16_t>(static_cast<double>(s) * kPriorityScale + 0.5);
    }
  }
  return q;
}

cv::Mat1f dequantize_priority(std::span<const std::uint16_t> q, int rows, int cols) {
  if (rows <= 0 || cols <= 0 || q.size() != static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols)) {
    throw DecodeError(fmt::format("heatmap holds {} values for a {} x {} map", q.size(), rows, cols));
  }
  // A float multiply (it vectorises; a double division per cell cost 13 us a frame): within 3.1e-8
  // of q / 65535, and exactly 1 for 65535.
  constexpr float kStep = static_cast<float>(1.0 / kPriorityScale);
  cv::Mat1f out(rows, cols);
  std::size_t i = 0;
  for (int r = 0; r < rows; ++r) {
    float* row = out[r];
    for (int c = 0; c < cols; ++c) row[c] = static_cast<float>(q[i++]) * kStep;
  }
  return out;
}

cv::Mat1f observed_priority(const cv::Mat1f& priority) {
  return dequantize_priority(quantize_priority(priority), priority.rows, priority.cols);
}

std::vector<std::uint8_t> pack_free_mask(const cv::Mat1b& free) {
  std::vector<std::uint8_t> bits((free.total() + 7) / 8, 0);
  std::size_t i = 0;
  for (int r = 0; r < free.rows; ++r)
    for (int c = 0; c < free.cols; ++c, ++i)
      if (free(r, c)) bits[i / 8] = static_cast<std::uint8_t>(bits[i / 8] | (1u << (i % 8)));
  return bits;
}

cv::Mat1b unpack_free_mask(std::span<const std::uint8_t> bits, int rows, int cols) {
  if (rows <= 0 || cols <= 0) throw DecodeError(fmt::format("map size {} x {} is not positive", rows, cols));
  const std::size_t cells = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  if (bits.size() != (cells + 7) / 8) {
    throw DecodeError(fmt::format("map mask holds {} bytes, a {} x {} map needs {}", bits.size(), rows, cols,
                                  (cells + 7) / 8));
  }
  cv::Mat1b free(rows, cols);
  std::size_t i = 0;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c, ++i) free(r, c) = (bits[i / 8] >> (i % 8)) & 1u;
  return free;
}

std::uint64_t fnv1a64(std::span<const std::uint8_t> bytes, std::uint64_t h) {
  for (std::uint8_t byte : bytes) {
    h ^= byte;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::uint64_t map_hash(const sim::StationMap& map) {
  std::vector<std::uint8_t> bytes;
  for (int v : {map.rows(), map.cols()})
    for (int b = 0; b < 4; ++b) bytes.push_back(static_cast<std::uint8_t>(static_cast<std::uint32_t>(v) >> (8 * b)));
  const std::vector<std::uint8_t> mask = pack_free_mask(map.free);
  bytes.insert(bytes.end(), mask.begin(), mask.end());
  return fnv1a64(bytes);
}

bool valid_name(std::string_view text) {
  if (text.empty() || text.size() > kMaxNameLength) return false;
  for (unsigned char c : text) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.' ||
                    c == ':' || c == '+' || c == '-';
    if (!ok) return false;
  }
  return true;
}

std::string printable(std::string_view text) {
  constexpr std::size_t kShown = 80;
  std::string out;
  for (std::size_t i = 0; i < text.size() && i < kShown; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out += static_cast<char>(c);
    } else {
      static const char* const kHex = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  if (text.size() > kShown) out += "...";
  return out;
}

}  // namespace railsan::protocol
