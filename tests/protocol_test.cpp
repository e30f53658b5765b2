// The wire encodings: 16-bit heatmap quantization, the bit-packed free mask and the map hash,
// checked against hand-computed values and an independent FNV-1a.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "protocol/codec.h"
#include "sim_test_support.h"

namespace railsan::protocol {
namespace {
using test::drawn_map;
using test::open_map;

// Largest UDP payload over IPv4: 65535 - 20 (IP header) - 8 (UDP header).
constexpr std::size_t kMaxUdpPayload = 65507;

// A fixed-seed 64-bit LCG (Knuth's MMIX constants), independent of any library generator.
class Lcg {
 public:
  explicit Lcg(std::uint64_t seed) : x_(seed) {}
  std::uint64_t next() {
    x_ = x_ * 6364136223846793005ULL + 1442695040888963407ULL;
    return x_;
  }
  // Uniform in [0, 1) with 24 significant bits, so the float holds the value exactly.
  float unit() { return static_cast<float>(static_cast<double>(next() >> 40) / 16777216.0); }

 private:
  std::uint64_t x_;
};

bool same_mask(const cv::Mat1b& a, const cv::Mat1b& b) {
  if (a.rows != b.rows || a.cols != b.cols) return false;
  for (int r = 0; r < a.rows; ++r)
    for (int c = 0; c < a.cols; ++c)
      if (a(r, c) != b(r, c)) return false;
  return true;
}

// ---------------------------------------------------------------------------------------------
// quantize_priority

TEST(QuantizePriority, HandComputedValues) {
  // q = lround(s * 65535); lround rounds halves away from zero.
  cv::Mat1f s(1, 4);
  s(0, 0) = 0.0f;                                            // 0
  s(0, 1) = 1.0f;                                            // 65535
  s(0, 2) = 0.5f;                                            // 32767.5 -> 32768
  s(0, 3) = static_cast<float>(1.0 / 65535.0);               // 1.0000000x -> 1
  const std::vector<std::uint16_t> q = quantize_priority(s);
  EXPECT_EQ(q, (std::vector<std::uint16_t>{0, 65535, 32768, 1}));
}

TEST(QuantizePriority, ClampsValuesOutsideTheUnitInterval) {
  cv::Mat1f s(1, 4);
  s(0, 0) = 1.5f;
  s(0, 1) = -0.2f;
  s(0, 2) = 1000.0f;
  s(0, 3) = -1000.0f;
  EXPECT_EQ(quantize_priority(s), (std::vector<std::uint16_t>{65535, 0, 65535, 0}));
}

TEST(QuantizePriority, NanAndInfinitiesAreClampedToo) {
  cv::Mat1f s(1, 3);
  s(0, 0) = std::numeric_limits<float>::quiet_NaN();
  s(0, 1) = std::numeric_limits<float>::infinity();
  s(0, 2) = -std::numeric_limits<float>::infinity();
  EXPECT_EQ(quantize_priority(s), (std::vector<std::uint16_t>{0, 65535, 0}));
}

// The quantizer rounds without calling std::lround; it must agree with it everywhere, most of all
// at the floats nearest each half step (k + 0.5) / 65535, where a rounding shortcut would slip.
TEST(QuantizePriority, AgreesWithLroundAtEveryHalfStepAndAtRandom) {
  std::vector<float> values;
  for (int k = 0; k < 65535; ++k) {
    const float half = static_cast<float>((k + 0.5) / 65535.0);
    values.push_back(std::nextafter(half, 0.0f));
    values.push_back(half);
    values.push_back(std::nextafter(half, 1.0f));
  }
  Lcg lcg(77);
  for (int i = 0; i < 200000; ++i) values.push_back(lcg.unit());
  cv::Mat1f s(1, static_cast<int>(values.size()));
  for (std::size_t i = 0; i < values.size(); ++i) s(0, static_cast<int>(i)) = values[i];
  const std::vector<std::uint16_t> q = quantize_priority(s);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < values.size(); ++i)
    if (q[i] != std::lround(static_cast<double>(values[i]) * 65535.0)) ++differ;
  EXPECT_EQ(differ, 0u);
}

TEST(QuantizePriority, IsRowMajor) {
  cv::Mat1f s(2, 3);
  s(0, 0) = 0.0f;    // 0
  s(0, 1) = 0.25f;   // 16383.75 -> 16384
  s(0, 2) = 0.5f;    // 32767.5  -> 32768
  s(1, 0) = 0.75f;   // 49151.25 -> 49151
  s(1, 1) = 1.0f;    // 65535
  s(1, 2) = static_cast<float>(2.0 / 65535.0);  // 2
  EXPECT_EQ(quantize_priority(s), (std::vector<std::uint16_t>{0, 16384, 32768, 49151, 65535, 2}));
}

TEST(QuantizePriority, RoundTripErrorIsBoundedAndTheBoundIsTight) {
  constexpr int kRows = 100, kCols = 172;
  Lcg rng(20240611);
  cv::Mat1f s(kRows, kCols);
  for (int r = 0; r < kRows; ++r)
    for (int c = 0; c < kCols; ++c) s(r, c) = rng.unit();
  s(0, 0) = 0.0f;
  s(kRows - 1, kCols - 1) = 1.0f;

  const std::vector<std::uint16_t> q = quantize_priority(s);
  const cv::Mat1f back = dequantize_priority(q, kRows, kCols);
  ASSERT_EQ(back.rows, kRows);
  ASSERT_EQ(back.cols, kCols);

  const double bound = kMaxQuantizationError + static_cast<double>(std::numeric_limits<float>::epsilon());
  double worst = 0.0;
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) {
      const double err = std::abs(static_cast<double>(back(r, c)) - static_cast<double>(s(r, c)));
      ASSERT_LE(err, bound) << "at (" << r << ", " << c << "): " << s(r, c) << " -> " << back(r, c);
      worst = std::max(worst, err);
    }
  }
  EXPECT_GT(worst, 0.5 * kMaxQuantizationError);
  EXPECT_EQ(back(0, 0), 0.0f);
  EXPECT_EQ(back(kRows - 1, kCols - 1), 1.0f);

  // Encoded size: 100 * 172 values * 2 bytes fits one UDP datagram; as float it would not.
  const std::size_t cells = static_cast<std::size_t>(kRows) * static_cast<std::size_t>(kCols);
  ASSERT_EQ(q.size(), cells);
  const std::size_t bytes = q.size() * sizeof(std::uint16_t);
  EXPECT_EQ(bytes, 34400u);
  EXPECT_LT(bytes, kMaxUdpPayload);
  EXPECT_EQ(cells * sizeof(float), 68800u);
  EXPECT_GT(cells * sizeof(float), kMaxUdpPayload);
}

TEST(QuantizePriority, ObservedPriorityIsWhatCrossesTheWire) {
  Lcg rng(99);
  cv::Mat1f s(7, 9);
  for (int r = 0; r < s.rows; ++r)
    for (int c = 0; c < s.cols; ++c) s(r, c) = rng.unit();
  s(3, 4) = 0.123f;  // 0.123 * 65535 = 8060.8 -> 8061, 8061 / 65535 = 0.1230030...
  s(0, 0) = 1.7f;    // clamped to 1
  const cv::Mat1f observed = observed_priority(s);
  const cv::Mat1f expected = dequantize_priority(quantize_priority(s), s.rows, s.cols);
  ASSERT_EQ(observed.rows, s.rows);
  ASSERT_EQ(observed.cols, s.cols);
  for (int r = 0; r < s.rows; ++r)
    for (int c = 0; c < s.cols; ++c) EXPECT_EQ(observed(r, c), expected(r, c)) << r << ", " << c;
  // And it really is the quantized value, not the input.
  EXPECT_NE(observed(3, 4), 0.123f);
  EXPECT_EQ(observed(3, 4), static_cast<float>(8061.0 / 65535.0));
  EXPECT_EQ(observed(0, 0), 1.0f);
}

TEST(DequantizePriority, HandComputedValuesInRowMajorOrder) {
  const std::vector<std::uint16_t> q{0, 65535, 32768, 1, 13107, 2};
  const cv::Mat1f s = dequantize_priority(q, 2, 3);
  ASSERT_EQ(s.rows, 2);
  ASSERT_EQ(s.cols, 3);
  EXPECT_EQ(s(0, 0), 0.0f);
  EXPECT_EQ(s(0, 1), 1.0f);
  EXPECT_EQ(s(0, 2), static_cast<float>(32768.0 / 65535.0));
  EXPECT_EQ(s(1, 0), static_cast<float>(1.0 / 65535.0));
  EXPECT_EQ(s(1, 1), 0.2f);  // 13107 = 65535 / 5
  EXPECT_EQ(s(1, 2), static_cast<float>(2.0 / 65535.0));
}

TEST(DequantizePriority, EveryCodeIsWithinAFloatStepOfItsExactValue) {
  std::vector<std::uint16_t> q(65536);
  for (std::size_t i = 0; i < q.size(); ++i) q[i] = static_cast<std::uint16_t>(i);
  const cv::Mat1f s = dequantize_priority(q, 256, 256);
  double worst = 0.0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    const double exact = static_cast<double>(i) / 65535.0;
    worst = std::max(worst, std::abs(static_cast<double>(s(static_cast<int>(i / 256), static_cast<int>(i % 256))) - exact));
  }
  // Half a float step at 1 is 2^-25 = 2.98e-8; a multiply by the rounded reciprocal adds a little.
  EXPECT_LE(worst, 3.1e-8);
  EXPECT_EQ(s(0, 0), 0.0f);
  EXPECT_EQ(s(255, 255), 1.0f);
}

TEST(DequantizePriority, ThrowsWhenTheValueCountDoesNotMatch) {
  const std::vector<std::uint16_t> five(5, 0), six(6, 0), seven(7, 0), none;
  EXPECT_NO_THROW(dequantize_priority(six, 2, 3));
  EXPECT_NO_THROW(dequantize_priority(six, 3, 2));
  EXPECT_THROW(dequantize_priority(five, 2, 3), DecodeError);
  EXPECT_THROW(dequantize_priority(seven, 2, 3), DecodeError);
  EXPECT_THROW(dequantize_priority(none, 2, 3), DecodeError);
}

TEST(DequantizePriority, ThrowsForNonPositiveSizes) {
  const std::vector<std::uint16_t> none, three(3, 0);
  EXPECT_THROW(dequantize_priority(none, 0, 3), DecodeError);   // 0 values would "match"
  EXPECT_THROW(dequantize_priority(none, 3, 0), DecodeError);
  EXPECT_THROW(dequantize_priority(none, 0, 0), DecodeError);
  EXPECT_THROW(dequantize_priority(three, -1, -3), DecodeError);  // the product wraps to 3 as size_t
  EXPECT_THROW(dequantize_priority(three, -3, 1), DecodeError);
  EXPECT_THROW(dequantize_priority(three, 3, -1), DecodeError);
}

// ---------------------------------------------------------------------------------------------
// pack_free_mask / unpack_free_mask

// Row-major index i = r * 5 + c; bit i % 8 of byte i / 8.
//   row 0: 1 0 1 1 0   i = 0..4   -> set 0, 2, 3
//   row 1: 0 0 0 0 1   i = 5..9   -> set 9
//   row 2: 1 1 0 1 0   i = 10..14 -> set 10, 11, 13
// byte 0 (i 0..7):  bits 0, 2, 3       = 0b0000'1101 = 0x0D
// byte 1 (i 8..15): bits 1, 2, 3, 5    = 0b0010'1110 = 0x2E  (bit 7, i = 15, is padding: 0)
cv::Mat1b hand_mask() {
  const unsigned char cells[3][5] = {{1, 0, 1, 1, 0}, {0, 0, 0, 0, 1}, {1, 1, 0, 1, 0}};
  cv::Mat1b m(3, 5);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 5; ++c) m(r, c) = cells[r][c];
  return m;
}

TEST(FreeMask, PacksAHandMadeMaskToKnownBytes) {
  EXPECT_EQ(pack_free_mask(hand_mask()), (std::vector<std::uint8_t>{0x0D, 0x2E}));
}

TEST(FreeMask, AnyNonZeroCellIsFree) {
  cv::Mat1b m = hand_mask();
  m.setTo(255, m);  // 1 -> 255
  EXPECT_EQ(pack_free_mask(m), (std::vector<std::uint8_t>{0x0D, 0x2E}));
}

TEST(FreeMask, UnpacksKnownBytes) {
  const std::vector<std::uint8_t> bits{0x0D, 0x2E};
  const cv::Mat1b m = unpack_free_mask(bits, 3, 5);
  EXPECT_TRUE(same_mask(m, hand_mask()));
  // Unpacked cells are exactly 0 or 1.
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) EXPECT_LE(m(r, c), 1);
}

TEST(FreeMask, RoundTripsForSizesThatAreNotMultiplesOfEight) {
  struct Size {
    int rows, cols;
    std::size_t bytes;
  };
  const Size sizes[] = {{1, 1, 1}, {1, 7, 1}, {1, 8, 1}, {1, 9, 2}, {3, 3, 2},
                        {3, 5, 2}, {4, 4, 2}, {7, 3, 3}, {5, 13, 9}, {100, 172, 2150}};
  Lcg rng(7);
  for (const Size& sz : sizes) {
    cv::Mat1b m(sz.rows, sz.cols);
    for (int r = 0; r < sz.rows; ++r)
      for (int c = 0; c < sz.cols; ++c) m(r, c) = static_cast<unsigned char>(rng.next() >> 63);
    const std::vector<std::uint8_t> bits = pack_free_mask(m);
    EXPECT_EQ(bits.size(), sz.bytes) << sz.rows << " x " << sz.cols;
    EXPECT_TRUE(same_mask(unpack_free_mask(bits, sz.rows, sz.cols), m)) << sz.rows << " x " << sz.cols;
  }
}

TEST(FreeMask, AllFreeLeavesThePaddingBitsClear) {
  cv::Mat1b m(1, 9, static_cast<unsigned char>(1));
  EXPECT_EQ(pack_free_mask(m), (std::vector<std::uint8_t>{0xFF, 0x01}));
  cv::Mat1b n(3, 4, static_cast<unsigned char>(1));  // 12 cells
  EXPECT_EQ(pack_free_mask(n), (std::vector<std::uint8_t>{0xFF, 0x0F}));
}

TEST(FreeMask, UnpackThrowsOnAWrongByteCount) {
  const std::vector<std::uint8_t> one{0x0D}, two{0x0D, 0x2E}, three{0x0D, 0x2E, 0x00}, none;
  EXPECT_NO_THROW(unpack_free_mask(two, 3, 5));
  EXPECT_THROW(unpack_free_mask(one, 3, 5), DecodeError);
  EXPECT_THROW(unpack_free_mask(three, 3, 5), DecodeError);
  EXPECT_THROW(unpack_free_mask(none, 3, 5), DecodeError);
  EXPECT_THROW(unpack_free_mask(one, 1, 9), DecodeError);  // 9 cells need 2 bytes
}

TEST(FreeMask, UnpackThrowsOnNonPositiveSizes) {
  const std::vector<std::uint8_t> none, two{0x0D, 0x2E};
  EXPECT_THROW(unpack_free_mask(none, 0, 5), DecodeError);
  EXPECT_THROW(unpack_free_mask(none, 5, 0), DecodeError);
  EXPECT_THROW(unpack_free_mask(two, -3, -5), DecodeError);
  EXPECT_THROW(unpack_free_mask(two, -3, 5), DecodeError);
}

// ---------------------------------------------------------------------------------------------
// map_hash

// Reference FNV-1a (64 bit), written independently of codec.cpp.
std::uint64_t fnv1a(const std::vector<std::uint8_t>& bytes) {
  std::uint64_t h = 14695981039346656037ULL;  // offset basis
  for (std::uint8_t b : bytes) {
    h ^= static_cast<std::uint64_t>(b);
    h *= 1099511628211ULL;  // FNV prime 2^40 + 2^8 + 0xb3
  }
  return h;
}

void push_le32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  out.push_back(static_cast<std::uint8_t>(v & 0xFFu));
  out.push_back(static_cast<std::uint8_t>((v >> 8) & 0xFFu));
  out.push_back(static_cast<std::uint8_t>((v >> 16) & 0xFFu));
  out.push_back(static_cast<std::uint8_t>((v >> 24) & 0xFFu));
}

TEST(MapHash, ReferenceFnv1aMatchesPublishedVectors) {
  EXPECT_EQ(fnv1a({}), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a({'a'}), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(fnv1a({'f', 'o', 'o', 'b', 'a', 'r'}), 0x85944171f73967e8ULL);
}

TEST(MapHash, TheSharedFnv1aMatchesThePublishedVectorsAndContinues) {
  const std::vector<std::uint8_t> foobar{'f', 'o', 'o', 'b', 'a', 'r'}, foo{'f', 'o', 'o'}, bar{'b', 'a', 'r'};
  EXPECT_EQ(fnv1a64({}), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a64(foobar), 0x85944171f73967e8ULL);
  EXPECT_EQ(fnv1a64(bar, fnv1a64(foo)), 0x85944171f73967e8ULL);  // in pieces, as a checksum is fed
}

TEST(MapHash, EqualForIdenticalMaps) {
  const auto a = drawn_map({".#..#", "....#", "#.#.."});
  const auto b = drawn_map({".#..#", "....#", "#.#.."});
  EXPECT_EQ(map_hash(*a), map_hash(*b));
}

TEST(MapHash, ChangesWhenOneCellFlips) {
  const auto a = drawn_map({".#..#", "....#", "#.#.."});
  const auto b = drawn_map({".#..#", "..#.#", "#.#.."});
  const auto c = drawn_map({".#..#", "....#", "#.#.#"});
  EXPECT_NE(map_hash(*a), map_hash(*b));
  EXPECT_NE(map_hash(*a), map_hash(*c));
  EXPECT_NE(map_hash(*b), map_hash(*c));
}

TEST(MapHash, ChangesWithTheShapeOfTheSameCells) {
  // 12 free cells either way: the packed mask is {0xFF, 0x0F} for both, only the size differs.
  const auto wide = open_map(2, 6);
  const auto square = open_map(3, 4);
  const auto tall = open_map(6, 2);
  ASSERT_EQ(pack_free_mask(wide->free), pack_free_mask(square->free));
  EXPECT_NE(map_hash(*wide), map_hash(*square));
  EXPECT_NE(map_hash(*wide), map_hash(*tall));  // rows and cols are not interchangeable
  EXPECT_NE(map_hash(*square), map_hash(*tall));
}

TEST(MapHash, MatchesAnIndependentFnv1aOverSizeAndMask) {
  // The hand-made 3 x 5 mask of the FreeMask tests, whose packed bytes were computed by hand.
  const auto map = drawn_map({".#..#", "####.", "..#.#"});
  ASSERT_TRUE(same_mask(map->free, hand_mask()));
  std::vector<std::uint8_t> bytes;
  push_le32(bytes, 3);  // rows
  push_le32(bytes, 5);  // cols
  bytes.push_back(0x0D);
  bytes.push_back(0x2E);
  EXPECT_EQ(map_hash(*map), fnv1a(bytes));

  // A larger map with both dimensions above one byte, so the little-endian order matters.
  const auto big = open_map(300, 260);
  std::vector<std::uint8_t> big_bytes;
  push_le32(big_bytes, 300);
  push_le32(big_bytes, 260);
  const std::size_t cells = 300u * 260u;  // 78000 = 9750 full bytes
  big_bytes.insert(big_bytes.end(), cells / 8, 0xFF);
  EXPECT_EQ(map_hash(*big), fnv1a(big_bytes));
}

}  // namespace
}  // namespace railsan::protocol
