// Tests of the ROS map_server loader (common/mapio). Every test writes its own small YAML and image
// files into a private temporary folder; expected masks are worked out by hand in the comments.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "mapio/map_loader.h"
#include "scratch_dir.h"
#include "sim/station_map.h"

namespace railsan::mapio {
namespace {
namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

// The free mask as a flat vector of 0/1, row by row, so a mismatch prints every cell.
std::vector<int> mask_values(const cv::Mat1b& mask) {
  std::vector<int> out;
  for (int r = 0; r < mask.rows; ++r)
    for (int c = 0; c < mask.cols; ++c) out.push_back(mask(r, c) != 0 ? 1 : 0);
  return out;
}

cv::Mat1b row_image(const std::vector<unsigned char>& values) {
  cv::Mat1b image(1, static_cast<int>(values.size()));
  for (std::size_t i = 0; i < values.size(); ++i) image(0, static_cast<int>(i)) = values[i];
  return image;
}

class MapioTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = std::make_unique<test::ScratchDir>("railsan_mapio_test");
    dir_ = scratch_->path();
  }
  void TearDown() override { scratch_.reset(); }

  fs::path write_text(const std::string& name, const std::string& text) const {
    const fs::path path = dir_ / name;
    fs::create_directories(path.parent_path());
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
    EXPECT_TRUE(out.good()) << path;
    return path;
  }

  fs::path write_image(const std::string& name, const cv::Mat& image) const {
    const fs::path path = dir_ / name;
    fs::create_directories(path.parent_path());
    EXPECT_TRUE(cv::imwrite(path.string(), image)) << path;
    return path;
  }

  // A YAML with the ROS defaults (occupied 0.65, free 0.196) plus `extra` lines.
  fs::path write_yaml(const std::string& name, const std::string& image, const std::string& extra = "") const {
    return write_text(name, "image: " + image +
                                "\nresolution: 1.0\norigin: [0.0, 0.0, 0.0]\noccupied_thresh: 0.65\n"
                                "free_thresh: 0.196\n" +
                                extra);
  }

  // A valid one-pixel-free image to pair with broken YAML files.
  void write_good_image() const { write_image("good.pgm", row_image({254, 0, 254})); }

  std::unique_ptr<test::ScratchDir> scratch_;
  fs::path dir_;
};

// Loads `yaml` expecting a MapError; returns its message ("" and a test failure if none is thrown).
std::string load_error(const fs::path& yaml) {
  try {
    (void)load_station_map(yaml);
  } catch (const MapError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected MapError, got another exception: " << e.what();
    return "";
  }
  ADD_FAILURE() << "expected MapError for " << yaml << ", nothing was thrown";
  return "";
}

// ---------------------------------------------------------------------------------------------
// The shipped default map

// Counts free pixels (value 254, what ROS map_saver writes for free space) straight from the PGM
// bytes, without OpenCV or the loader.
struct PgmCount {
  int width = 0;
  int height = 0;
  int maxval = 0;
  std::size_t value_254 = 0;
  std::size_t pixels = 0;
};

PgmCount count_pgm(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  PgmCount out;
  if (data.size() < 2 || data.compare(0, 2, "P5") != 0) return out;
  std::size_t pos = 2;
  auto skip_space_and_comments = [&] {
    while (pos < data.size()) {
      if (data[pos] == '#') {
        while (pos < data.size() && data[pos] != '\n') ++pos;
      } else if (data[pos] == ' ' || data[pos] == '\n' || data[pos] == '\r' || data[pos] == '\t') {
        ++pos;
      } else {
        break;
      }
    }
  };
  auto read_int = [&] {
    skip_space_and_comments();
    int v = 0;
    while (pos < data.size() && data[pos] >= '0' && data[pos] <= '9') v = v * 10 + (data[pos++] - '0');
    return v;
  };
  out.width = read_int();
  out.height = read_int();
  out.maxval = read_int();
  ++pos;  // exactly one whitespace byte before the raster
  for (; pos < data.size(); ++pos) {
    ++out.pixels;
    if (static_cast<unsigned char>(data[pos]) == 254) ++out.value_254;
  }
  return out;
}

TEST_F(MapioTest, ShippedTerminiMapLoads) {
  const fs::path yaml = fs::path(RAILSAN_SOURCE_DATA_DIR) / "maps/termini/termini.yaml";
  const sim::StationMap map = load_station_map(yaml);
  EXPECT_EQ(map.rows(), 100);
  EXPECT_EQ(map.cols(), 172);
  EXPECT_DOUBLE_EQ(map.resolution_m, 1.0);
  EXPECT_EQ(map.name, "termini");

  const PgmCount pgm = count_pgm(fs::path(RAILSAN_SOURCE_DATA_DIR) / "maps/termini/termini.pgm");
  ASSERT_EQ(pgm.width, 172);
  ASSERT_EQ(pgm.height, 100);
  ASSERT_EQ(pgm.maxval, 255);
  ASSERT_EQ(pgm.pixels, std::size_t{172} * 100);
  ASSERT_GT(pgm.value_254, 0u);
  EXPECT_EQ(map.free_cells(), pgm.value_254);
}

// ---------------------------------------------------------------------------------------------
// ROS semantics

// Pixel values chosen around the free threshold 0.196 (255 * 0.196 = 49.98):
//   v:                  0     49     50     205    206    254    255
//   p = (255 - v)/255:  1.0   .808   .804   .19608 .19216 .0039  0
//   free (p < .196):    0     0      0      0      1      1      1
//   negate p = v/255:   0     .19216 .19608 .804   .808   .996   1.0
//   free (negate):      1     1      0      0      0      0      0
//   raw (free iff v==0) 1     0      0      0      0      0      0
const std::vector<unsigned char> kProbePixels{0, 49, 50, 205, 206, 254, 255};
const std::vector<int> kTrinaryMask{0, 0, 0, 0, 1, 1, 1};
const std::vector<int> kNegatedMask{1, 1, 0, 0, 0, 0, 0};
const std::vector<int> kRawMask{1, 0, 0, 0, 0, 0, 0};

TEST_F(MapioTest, ClassifyPixelsFollowsRosThresholds) {
  const cv::Mat1b image = row_image(kProbePixels);
  MapMetadata meta;
  meta.occupied_thresh = 0.65;
  meta.free_thresh = 0.196;
  EXPECT_EQ(mask_values(classify_pixels(image, meta)), kTrinaryMask);
  meta.negate = true;
  EXPECT_EQ(mask_values(classify_pixels(image, meta)), kNegatedMask);
  meta.negate = false;
  meta.mode = "raw";
  EXPECT_EQ(mask_values(classify_pixels(image, meta)), kRawMask);
}

TEST_F(MapioTest, PgmTrinary) {
  write_image("probe.pgm", row_image(kProbePixels));
  const sim::StationMap map = load_station_map(write_yaml("probe.yaml", "probe.pgm", "negate: 0\n"));
  EXPECT_EQ(map.rows(), 1);
  EXPECT_EQ(map.cols(), 7);
  EXPECT_EQ(mask_values(map.free), kTrinaryMask);
  EXPECT_EQ(map.free_cells(), 3u);
  EXPECT_EQ(map.name, "probe");
}

TEST_F(MapioTest, PgmNegated) {
  write_image("probe.pgm", row_image(kProbePixels));
  const sim::StationMap map = load_station_map(write_yaml("probe.yaml", "probe.pgm", "negate: 1\n"));
  EXPECT_EQ(mask_values(map.free), kNegatedMask);
}

TEST_F(MapioTest, PgmRaw) {
  write_image("probe.pgm", row_image(kProbePixels));
  const sim::StationMap map = load_station_map(write_yaml("probe.yaml", "probe.pgm", "mode: raw\n"));
  EXPECT_EQ(mask_values(map.free), kRawMask);
}

TEST_F(MapioTest, PgmWithCustomThresholds) {
  // free_thresh 0.5: free iff (255 - v)/255 < 0.5, i.e. v > 127.5.
  //   v: 0 100 127 128 200 255  ->  free: 0 0 0 1 1 1
  write_image("probe.pgm", row_image({0, 100, 127, 128, 200, 255}));
  const sim::StationMap map = load_station_map(
      write_text("probe.yaml", "image: probe.pgm\nresolution: 0.05\noccupied_thresh: 0.9\nfree_thresh: 0.5\n"));
  EXPECT_EQ(mask_values(map.free), (std::vector<int>{0, 0, 0, 1, 1, 1}));
  EXPECT_DOUBLE_EQ(map.resolution_m, 0.05);
}

TEST_F(MapioTest, FreeThresholdIsStrict) {
  // free_thresh 0.2 = 51/255 exactly: ROS frees a cell only when p < free_thresh, so p == 0.2 is not free.
  //   v:                 203      204    205
  //   p = (255 - v)/255: .20392   .2     .19608
  //   free:              0        0      1
  //   negate, p = v/255 on v = 50, 51, 52: .19608, .2, .20392 -> free 1, 0, 0
  write_image("probe.pgm", row_image({203, 204, 205}));
  const sim::StationMap map = load_station_map(
      write_text("probe.yaml", "image: probe.pgm\nresolution: 1\nfree_thresh: 0.2\n"));
  EXPECT_EQ(mask_values(map.free), (std::vector<int>{0, 0, 1}));

  write_image("neg.pgm", row_image({50, 51, 52}));
  const sim::StationMap negated = load_station_map(
      write_text("neg.yaml", "image: neg.pgm\nresolution: 1\nfree_thresh: 0.2\nnegate: 1\n"));
  EXPECT_EQ(mask_values(negated.free), (std::vector<int>{1, 0, 0}));
}

TEST_F(MapioTest, SixteenBitPngIsScaledTo8Bit) {
  // 16-bit values map to 8 bits by v / 257: 65535 -> 255 (free), 0 -> 0, 52428 -> 204 (p = .2, not free),
  // 53456 = 208 * 257 -> 208 (p = .184, free).
  cv::Mat1w image(1, 4);
  image(0, 0) = 65535;
  image(0, 1) = 0;
  image(0, 2) = 52428;
  image(0, 3) = 53456;
  write_image("deep.png", image);
  const sim::StationMap map = load_station_map(write_yaml("deep.yaml", "deep.png"));
  EXPECT_EQ(mask_values(map.free), (std::vector<int>{1, 0, 0, 1}));
}

TEST_F(MapioTest, MetadataAndOrigin) {
  write_image("probe.pgm", row_image(kProbePixels));
  const fs::path yaml = write_text("probe.yaml",
                                   "image: probe.pgm\nresolution: 0.25\norigin: [1.5, -2.0, 0.75]\n");
  const MapMetadata meta = load_map_metadata(yaml);
  EXPECT_EQ(meta.image, dir_ / "probe.pgm");
  EXPECT_DOUBLE_EQ(meta.resolution_m, 0.25);
  EXPECT_DOUBLE_EQ(meta.origin_x_m, 1.5);
  EXPECT_DOUBLE_EQ(meta.origin_y_m, -2.0);
  EXPECT_DOUBLE_EQ(meta.origin_yaw_rad, 0.75);
  // Unset keys keep the ROS defaults.
  EXPECT_FALSE(meta.negate);
  EXPECT_DOUBLE_EQ(meta.occupied_thresh, 0.65);
  EXPECT_DOUBLE_EQ(meta.free_thresh, 0.196);
  EXPECT_EQ(meta.mode, "trinary");

  const sim::StationMap map = load_station_map(yaml);
  EXPECT_DOUBLE_EQ(map.origin_x_m, 1.5);
  EXPECT_DOUBLE_EQ(map.origin_y_m, -2.0);
  EXPECT_DOUBLE_EQ(map.origin_yaw_rad, 0.75);
  EXPECT_EQ(mask_values(map.free), kTrinaryMask);
}

TEST_F(MapioTest, ThreeChannelPngAveragesChannels) {
  // Pixels as (B, G, R); the mean of all three decides, not a luma weighting nor a single channel:
  //   (255,255,255): mean 255              p = 0      free
  //   (0,0,0):       mean 0                p = 1      not free
  //   (0,255,255):   mean 170              p = .333   not free  (luma .114B+.587G+.299R = 226 would be free)
  //   (255,110,255): mean 206.67 (206/207) p <= .192 free      (luma 170 would not be free)
  //   (110,255,255): mean 206.67           free      (each channel counts once: B twice would give 158)
  //   (255,255,110): mean 206.67           free
  //   (255,0,255):   mean 170              not free  (dropping or doubling G would make it free)
  cv::Mat3b image(1, 7);
  image(0, 0) = cv::Vec3b(255, 255, 255);
  image(0, 1) = cv::Vec3b(0, 0, 0);
  image(0, 2) = cv::Vec3b(0, 255, 255);
  image(0, 3) = cv::Vec3b(255, 110, 255);
  image(0, 4) = cv::Vec3b(110, 255, 255);
  image(0, 5) = cv::Vec3b(255, 255, 110);
  image(0, 6) = cv::Vec3b(255, 0, 255);
  write_image("colour.png", image);
  const sim::StationMap map = load_station_map(write_yaml("colour.yaml", "colour.png"));
  EXPECT_EQ(mask_values(map.free), (std::vector<int>{1, 0, 0, 1, 1, 1, 0}));
}

TEST_F(MapioTest, FourChannelPngTransparentPixelIsNotFree) {
  // (B, G, R, A):
  //   white, opaque          -> free
  //   white, alpha 0         -> fully transparent: unknown, not free (whatever its colour)
  //   white, alpha 1         -> not fully transparent: the colour decides, free
  //   black, opaque          -> not free
  //   (255,110,255), opaque  -> mean of B, G, R only (206.67), free
  cv::Mat4b image(1, 5);
  image(0, 0) = cv::Vec4b(255, 255, 255, 255);
  image(0, 1) = cv::Vec4b(255, 255, 255, 0);
  image(0, 2) = cv::Vec4b(255, 255, 255, 1);
  image(0, 3) = cv::Vec4b(0, 0, 0, 255);
  image(0, 4) = cv::Vec4b(255, 110, 255, 255);
  write_image("alpha.png", image);
  const sim::StationMap map = load_station_map(write_yaml("alpha.yaml", "alpha.png"));
  EXPECT_EQ(mask_values(map.free), (std::vector<int>{1, 0, 1, 0, 1}));
}

// Regression (common/mapio/map_loader.cpp, load_station_map, the "ROS averages the colour channels" block):
// the channel mean is rounded to 8 bits (sum.convertTo(gray, CV_8U, 1.0 / 3.0)) before the threshold
// is applied, while ROS map_server (ROS 1 image_loader and nav2 map_io) thresholds the exact mean.
// (B, G, R) = (206, 205, 205): exact mean 205.33, p = 49.67/255 = .19477 < .196 -> free in ROS;
// railsan rounds to 205, p = 50/255 = .19608 -> not free. Fixed; kept as a regression test.
TEST_F(MapioTest, ColourMeanIsThresholdedWithoutRounding) {
  cv::Mat3b image(1, 2);
  image(0, 0) = cv::Vec3b(206, 205, 205);
  image(0, 1) = cv::Vec3b(255, 255, 255);
  write_image("colour.png", image);
  const sim::StationMap map = load_station_map(write_yaml("colour.yaml", "colour.png"));
  EXPECT_EQ(mask_values(map.free), (std::vector<int>{1, 1}));
}

TEST_F(MapioTest, GreyPngLoadsLikePgm) {
  write_image("probe.png", row_image(kProbePixels));
  const sim::StationMap map = load_station_map(write_yaml("probe.yaml", "probe.png"));
  EXPECT_EQ(mask_values(map.free), kTrinaryMask);
}

// ---------------------------------------------------------------------------------------------
// Paths

TEST_F(MapioTest, ImagePathIsRelativeToYamlFolder) {
  // The image lives next to the YAML (in sub/img/), not next to the process's working folder.
  write_image("sub/img/probe.pgm", row_image(kProbePixels));
  const fs::path yaml = write_yaml("sub/probe.yaml", "img/probe.pgm");
  ASSERT_FALSE(fs::exists(fs::current_path() / "img/probe.pgm"));
  EXPECT_EQ(load_map_metadata(yaml).image, dir_ / "sub/img/probe.pgm");
  EXPECT_EQ(mask_values(load_station_map(yaml).free), kTrinaryMask);
}

TEST_F(MapioTest, RelativeYamlPathResolvesFromWorkingFolder) {
  // A relative YAML path: the image is then relative to the YAML's own (relative) folder.
  write_image("sub/img/probe.pgm", row_image(kProbePixels));
  write_yaml("sub/probe.yaml", "img/probe.pgm");
  const fs::path old_cwd = fs::current_path();
  fs::current_path(dir_);
  std::vector<int> mask;
  try {
    mask = mask_values(load_station_map("sub/probe.yaml").free);
  } catch (const std::exception& e) {
    ADD_FAILURE() << e.what();
  }
  fs::current_path(old_cwd);
  EXPECT_EQ(mask, kTrinaryMask);
}

TEST_F(MapioTest, AbsoluteImagePathIsKept) {
  const fs::path image = write_image("elsewhere/probe.pgm", row_image(kProbePixels));
  const fs::path yaml = write_yaml("sub/probe.yaml", image.string());
  EXPECT_EQ(load_map_metadata(yaml).image, image);
  EXPECT_EQ(mask_values(load_station_map(yaml).free), kTrinaryMask);
}

// ---------------------------------------------------------------------------------------------
// Errors: a MapError naming the YAML file and the problem

TEST_F(MapioTest, MissingYamlFile) {
  const fs::path yaml = dir_ / "nowhere.yaml";
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("no such")));
  EXPECT_THROW((void)load_map_metadata(yaml), MapError);
}

TEST_F(MapioTest, InvalidYaml) {
  write_good_image();
  const fs::path yaml = write_text("bad.yaml", "image: [good.pgm\nresolution: 1\n");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("not valid YAML")));
}

TEST_F(MapioTest, YamlThatIsNotAMapping) {
  const fs::path yaml = write_text("list.yaml", "- image\n- resolution\n");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("mapping")));
}

TEST_F(MapioTest, MissingImageKey) {
  const fs::path yaml = write_text("noimage.yaml", "resolution: 1.0\n");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("missing 'image'")));
}

TEST_F(MapioTest, ImageFileDoesNotExist) {
  const fs::path yaml = write_yaml("map.yaml", "absent.pgm");
  EXPECT_THAT(load_error(yaml),
              AllOf(HasSubstr(yaml.string()), HasSubstr("absent.pgm"), HasSubstr("does not exist")));
}

// Issue 16 item 13: an image path that is a folder or a device was reported as "does not exist".
TEST_F(MapioTest, AnImagePathThatIsAFolderOrADeviceSaysSo) {
  EXPECT_THAT(load_error(write_yaml("dot.yaml", ".")), AllOf(HasSubstr("image '"), HasSubstr("is a folder, not an image")));
  EXPECT_THAT(load_error(write_yaml("zero.yaml", "/dev/zero")),
              AllOf(HasSubstr("image '/dev/zero'"), HasSubstr("is not a regular file")));
}

TEST_F(MapioTest, ImageFileHoldsGarbage) {
  write_text("garbage.pgm", std::string("this is not an image\x01\x02\x03\xff\xfe", 25));
  const fs::path yaml = write_yaml("map.yaml", "garbage.pgm");
  // Either "cannot be read as PGM or PNG" or "cannot be decoded", depending on how OpenCV fails.
  EXPECT_THAT(load_error(yaml),
              AllOf(HasSubstr(yaml.string()), HasSubstr("garbage.pgm"), HasSubstr("cannot be")));
}

TEST_F(MapioTest, GarbageBehindPngExtension) {
  write_text("garbage.png", std::string("\x89PNG\r\n\x1a\n then nothing useful", 29));
  const fs::path yaml = write_yaml("map.yaml", "garbage.png");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("cannot be")));
}

TEST_F(MapioTest, ResolutionZeroOrNegative) {
  write_good_image();
  for (const char* value : {"0", "-1", "0.0"}) {
    const fs::path yaml = write_text("map.yaml", std::string("image: good.pgm\nresolution: ") + value + "\n");
    EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("resolution"), HasSubstr("> 0")))
        << "resolution " << value;
  }
}

TEST_F(MapioTest, ResolutionNotANumber) {
  write_good_image();
  for (const char* value : {"abc", ".nan", ".inf"}) {
    const fs::path yaml = write_text("map.yaml", std::string("image: good.pgm\nresolution: ") + value + "\n");
    EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("resolution")))
        << "resolution " << value;
  }
}

TEST_F(MapioTest, MissingResolution) {
  write_good_image();
  const fs::path yaml = write_text("map.yaml", "image: good.pgm\norigin: [0, 0, 0]\n");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("missing 'resolution'")));
}

TEST_F(MapioTest, OccupiedThreshAboveOne) {
  write_good_image();
  const fs::path yaml = write_text("map.yaml", "image: good.pgm\nresolution: 1\noccupied_thresh: 1.5\n");
  EXPECT_THAT(load_error(yaml),
              AllOf(HasSubstr(yaml.string()), HasSubstr("occupied_thresh"), HasSubstr("outside [0, 1]")));
}

TEST_F(MapioTest, FreeThreshNegative) {
  write_good_image();
  const fs::path yaml = write_text("map.yaml", "image: good.pgm\nresolution: 1\nfree_thresh: -0.1\n");
  EXPECT_THAT(load_error(yaml),
              AllOf(HasSubstr(yaml.string()), HasSubstr("free_thresh"), HasSubstr("outside [0, 1]")));
}

TEST_F(MapioTest, FreeThreshAboveOccupiedThresh) {
  write_good_image();
  const fs::path yaml =
      write_text("map.yaml", "image: good.pgm\nresolution: 1\noccupied_thresh: 0.4\nfree_thresh: 0.6\n");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("free_thresh"),
                                      HasSubstr("above occupied_thresh")));
}

TEST_F(MapioTest, NegateMustBeZeroOrOne) {
  write_good_image();
  const fs::path yaml = write_text("map.yaml", "image: good.pgm\nresolution: 1\nnegate: 2\n");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("negate"), HasSubstr("0 or 1")));
}

TEST_F(MapioTest, UnknownKey) {
  write_good_image();
  const fs::path yaml = write_text("map.yaml", "image: good.pgm\nresolution: 1\nressolution: 1\n");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("unknown key 'ressolution'")));
}

TEST_F(MapioTest, UnknownMode) {
  write_good_image();
  const fs::path yaml = write_text("map.yaml", "image: good.pgm\nresolution: 1\nmode: 'foo'\n");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("mode 'foo'")));
}

// Regression (common/mapio/map_loader.cpp, load_map_metadata: `meta.mode = mode.as<std::string>();`):
// a mode that is not a scalar lets YAML::TypedBadConversion escape instead of a MapError naming the
// file. Fixed; kept as a regression test.
TEST_F(MapioTest, ModeThatIsNotAScalar) {
  write_good_image();
  for (const char* mode : {"[trinary]", "{a: 1}"}) {
    const fs::path yaml = write_text("map.yaml", std::string("image: good.pgm\nresolution: 1\nmode: ") + mode + "\n");
    EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("mode"))) << "mode " << mode;
  }
}

// Regression (common/mapio/map_loader.cpp, load_map_metadata: `const auto key = kv.first.as<std::string>();`):
// a key that is not a scalar (YAML complex key) lets YAML::TypedBadConversion escape instead of a
// MapError. Fixed; kept as a regression test.
TEST_F(MapioTest, KeyThatIsNotAScalar) {
  write_good_image();
  const fs::path yaml = write_text("map.yaml", "image: good.pgm\nresolution: 1\n? [a, b]\n: 1\n");
  EXPECT_THAT(load_error(yaml), HasSubstr(yaml.string()));
}

TEST_F(MapioTest, OriginNotAThreeSequence) {
  write_good_image();
  for (const char* origin : {"[0.0, 0.0]", "[0, 0, 0, 0]", "5", "{x: 0, y: 0, yaw: 0}"}) {
    const fs::path yaml = write_text("map.yaml", std::string("image: good.pgm\nresolution: 1\norigin: ") + origin + "\n");
    EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("origin"))) << "origin " << origin;
  }
}

TEST_F(MapioTest, OriginWithNonNumber) {
  write_good_image();
  const fs::path yaml = write_text("map.yaml", "image: good.pgm\nresolution: 1\norigin: [0, north, 0]\n");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("origin[1]")));
}

TEST_F(MapioTest, ImageWiderThanLimit) {
  // One row of kMaxMapSide + 1 free pixels: one pixel too wide.
  write_image("wide.pgm", cv::Mat1b(1, sim::kMaxMapSide + 1, static_cast<unsigned char>(254)));
  const fs::path yaml = write_yaml("wide.yaml", "wide.pgm");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("larger than the limit")));
}

TEST_F(MapioTest, ImageAtSideLimitLoads) {
  // Exactly kMaxMapSide wide is still accepted (the limit is inclusive).
  write_image("edge.pgm", cv::Mat1b(1, sim::kMaxMapSide, static_cast<unsigned char>(254)));
  const sim::StationMap map = load_station_map(write_yaml("edge.yaml", "edge.pgm"));
  EXPECT_EQ(map.cols(), sim::kMaxMapSide);
  EXPECT_EQ(map.free_cells(), static_cast<std::size_t>(sim::kMaxMapSide));
}

TEST_F(MapioTest, ImageWithTooManyCells) {
  // 4097 x 4097 = 16'785'409 > 2^24 = 16'777'216 cells, while each side is below kMaxMapSide.
  static_assert(std::size_t{4097} * 4097 > sim::kMaxMapCells && 4097 <= sim::kMaxMapSide);
  write_image("big.pgm", cv::Mat1b(4097, 4097, static_cast<unsigned char>(254)));
  const fs::path yaml = write_yaml("big.yaml", "big.pgm");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("larger than the limit")));
}

// A header announcing a huge image is refused before OpenCV allocates it (tests/fuzz, map_image:
// 57 bytes of PNG cost an 8 GB allocation, 20 bytes of PGM 1.8 GB and seconds of work).
TEST_F(MapioTest, HugeImageIsRefusedFromItsHeader) {
  const std::string ihdr = std::string("IHDR") + std::string("\x00\x00\x7d\x00\x00\x00\x7d\x00\x10\x06\x00\x00\x00", 13);
  write_text("huge.png", std::string("\x89PNG\r\n\x1a\n\x00\x00\x00\x0d", 12) + ihdr + std::string("\0\0\0\0", 4));
  fs::path yaml = write_yaml("huge-png.yaml", "huge.png");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("32000 x 32000"), HasSubstr("larger than the limit")));
  write_text("huge.pgm", "P5\n# a comment\n30000 30000\n65535\n\xff\xff");
  yaml = write_yaml("huge-pgm.yaml", "huge.pgm");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("30000 x 30000"), HasSubstr("larger than the limit")));
  write_text("ascii.pgm", "P2 9000 1 255 0 0");
  yaml = write_yaml("ascii.yaml", "ascii.pgm");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr("1 x 9000"), HasSubstr("larger than the limit")));
}

TEST_F(MapioTest, OnlyPgmAndPngAreRead) {
  write_image("map.bmp", cv::Mat1b(2, 3, static_cast<unsigned char>(254)));
  const fs::path yaml = write_yaml("bmp.yaml", "map.bmp");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("neither a PGM nor a PNG")));
}

TEST_F(MapioTest, AllOccupiedImageHasNoFreeCell) {
  write_image("black.pgm", cv::Mat1b(3, 4, static_cast<unsigned char>(0)));
  const fs::path yaml = write_yaml("black.yaml", "black.pgm");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("no free cell")));
}

TEST_F(MapioTest, AllUnknownImageHasNoFreeCell) {
  // 205 is what map_saver writes for unknown: p = 50/255 = .196 is not below free_thresh .196.
  write_image("grey.pgm", cv::Mat1b(2, 2, static_cast<unsigned char>(205)));
  const fs::path yaml = write_yaml("grey.yaml", "grey.pgm");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("no free cell")));
}

TEST_F(MapioTest, AKeyGivenTwiceIsAnError) {
  write_good_image();
  const fs::path yaml = write_text("map.yaml", "image: good.pgm\nresolution: 1\nresolution: -5\n");
  EXPECT_THAT(load_error(yaml), AllOf(HasSubstr(yaml.string()), HasSubstr("'resolution' is given twice")));
}

}  // namespace
}  // namespace railsan::mapio
