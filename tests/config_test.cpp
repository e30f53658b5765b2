// Tests of the simulation config schema (common/sim/sim_config) and its YAML form (common/config).
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "config/config_io.h"
#include "sim/sim_config.h"

namespace railsan::config {
namespace {
namespace fs = std::filesystem;
using sim::ConfigError;
using sim::SimConfig;
using ::testing::AllOf;
using ::testing::HasSubstr;

// Every field of `a` equals the same field of `b` (same keys in the same order, same type, same
// value bit for bit); one failure per differing field, naming it.
void expect_same_fields(const SimConfig& a_in, const SimConfig& b_in) {
  SimConfig a = a_in;
  SimConfig b = b_in;
  const auto fa = sim::config_fields(a);
  const auto fb = sim::config_fields(b);
  ASSERT_EQ(fa.size(), fb.size());
  for (std::size_t i = 0; i < fa.size(); ++i) {
    ASSERT_EQ(fa[i].key, fb[i].key);
    ASSERT_EQ(fa[i].value.index(), fb[i].value.index()) << fa[i].key;
    std::visit(
        [&](auto* pa, auto* pb) {
          using A = std::remove_pointer_t<decltype(pa)>;
          using B = std::remove_pointer_t<decltype(pb)>;
          if constexpr (std::is_same_v<A, B>) {
            EXPECT_EQ(*pa, *pb) << fa[i].key;
          } else {
            ADD_FAILURE() << fa[i].key << ": different types";
          }
        },
        fa[i].value, fb[i].value);
  }
}

// Parses `text` expecting a ConfigError; returns its message.
std::string parse_error(const std::string& text, const std::string& origin = "test.yaml") {
  try {
    (void)parse_sim_config(text, origin);
  } catch (const ConfigError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected ConfigError for:\n" << text << "\ngot another exception: " << e.what();
    return "";
  }
  ADD_FAILURE() << "expected ConfigError for:\n" << text << "\nnothing was thrown";
  return "";
}

std::string override_error(SimConfig& config, const std::string& assignment) {
  try {
    apply_override(config, assignment);
  } catch (const ConfigError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected ConfigError for " << assignment << ", got another exception: " << e.what();
    return "";
  }
  ADD_FAILURE() << "expected ConfigError for " << assignment << ", nothing was thrown";
  return "";
}

// ---------------------------------------------------------------------------------------------
// Defaults

TEST(SimConfigDefaults, AreValid) {
  const SimConfig config;
  EXPECT_TRUE(sim::config_errors(config).empty());
  EXPECT_NO_THROW(sim::require_valid(config));
}

TEST(SimConfigDefaults, PaperValues) {
  const SimConfig c;
  EXPECT_DOUBLE_EQ(c.clusters.probability, 0.02);        // each free cell starts a cluster with p = 0.02
  EXPECT_DOUBLE_EQ(c.spreading.sigma_cells, 0.9);        // N(0, sigma^2), sigma = 0.9
  EXPECT_DOUBLE_EQ(c.cleaning.penalty, -2.0);            // Eq. (2)
  EXPECT_DOUBLE_EQ(c.episode.goal_clean_fraction, 0.98);  // 98% of the map clean
  EXPECT_EQ(c.episode.max_steps, 400);
  EXPECT_EQ(c.crowd.update_period_steps, 15);  // WiFi update every 15 steps
  EXPECT_DOUBLE_EQ(c.crowd.max_reduction, 0.3);  // counts reduced by up to 30%
  EXPECT_FALSE(c.crowd.moving);                   // case study 1 by default
  EXPECT_EQ(c.clusters.count, 0);                 // draw with the probability
}

TEST(SimConfigDefaults, CalibratedValuesDocumentedInHeader) {
  const SimConfig c;
  EXPECT_EQ(c.spreading.period_steps, 2);
  EXPECT_DOUBLE_EQ(c.clusters.sigma_cells, 1.25);
  EXPECT_DOUBLE_EQ(c.clusters.radius_cells, 5.0);  // the paper's 5 m
}

TEST(SimConfigSchema, KeysAreUniqueAndPointIntoTheConfig) {
  SimConfig c;
  const auto fields = sim::config_fields(c);
  EXPECT_EQ(fields.size(), 22u);  // 5 + 2 + 3 + 2 + 10 members of the five sections
  for (std::size_t i = 0; i < fields.size(); ++i) {
    EXPECT_NE(fields[i].key.find('.'), std::string_view::npos) << fields[i].key;
    EXPECT_LE(fields[i].min, fields[i].max) << fields[i].key;
    EXPECT_FALSE(fields[i].doc.empty()) << fields[i].key;
    for (std::size_t j = i + 1; j < fields.size(); ++j) EXPECT_NE(fields[i].key, fields[j].key);
  }
  // The table points at the struct members, not at copies.
  std::get<double*>(fields[5].value)[0] = 4.5;
  EXPECT_EQ(fields[5].key, "spreading.sigma_cells");
  EXPECT_DOUBLE_EQ(c.spreading.sigma_cells, 4.5);
}

TEST(SimConfigErrors, ReportEveryOutOfRangeField) {
  SimConfig c;
  c.spreading.sigma_cells = -1.0;
  c.episode.max_steps = 0;
  c.clusters.probability = std::numeric_limits<double>::quiet_NaN();
  const auto errors = sim::config_errors(c);
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_THAT(errors[0], HasSubstr("clusters.probability"));
  EXPECT_THAT(errors[1], AllOf(HasSubstr("spreading.sigma_cells = -1"), HasSubstr("[0.1, 10]")));
  EXPECT_THAT(errors[2], AllOf(HasSubstr("episode.max_steps = 0"), HasSubstr("[1, 1000000]")));
  try {
    sim::require_valid(c);
    ADD_FAILURE() << "require_valid accepted an invalid config";
  } catch (const ConfigError& e) {
    EXPECT_THAT(std::string(e.what()),
                AllOf(HasSubstr("clusters.probability"), HasSubstr("spreading.sigma_cells"), HasSubstr("episode.max_steps")));
  }
}

// ---------------------------------------------------------------------------------------------
// to_yaml / parse_sim_config round trip

TEST(ConfigYaml, DefaultsRoundTrip) {
  const SimConfig defaults;
  const std::string yaml = to_yaml(defaults);
  expect_same_fields(parse_sim_config(yaml, "defaults"), defaults);
}

TEST(ConfigYaml, NonDefaultValuesRoundTrip) {
  SimConfig c;
  c.clusters.probability = 0.1234567890123;  // needs all 17 significant digits
  c.clusters.count = 321;
  c.clusters.sigma_cells = 1.0 / 3.0;
  c.spreading.sigma_cells = 2.5;
  c.spreading.period_steps = 7;
  c.cleaning.footprint_radius_cells = 3;
  c.cleaning.penalty = -7.25;
  c.cleaning.clean_threshold = 1e-7;  // printed in exponent form
  c.episode.goal_clean_fraction = 0.5;
  c.episode.max_steps = 999'999;
  c.crowd.moving = true;
  c.crowd.update_period_steps = 30;
  c.crowd.turn_probability = 0.0;
  ASSERT_TRUE(sim::config_errors(c).empty());

  const std::string yaml = to_yaml(c);
  const SimConfig back = parse_sim_config(yaml, "roundtrip");
  expect_same_fields(back, c);
  // The changes really were carried, not lost to the defaults.
  EXPECT_TRUE(back.crowd.moving);
  EXPECT_EQ(back.clusters.count, 321);
  EXPECT_EQ(back.clusters.sigma_cells, 1.0 / 3.0);
  EXPECT_EQ(back.cleaning.clean_threshold, 1e-7);
}

// Regression (common/config/config_io.cpp, set_field: std::stod): a subnormal double is inside its range
// (config_errors accepts it) and to_yaml prints it ("5e-324"), but std::stod throws out_of_range for
// it (glibc strtod sets ERANGE on underflow), so parse_sim_config reports "'5e-324' is not a number"
// and to_yaml's promise "load_sim_config reads back to the same values" was broken. Fixed (strtod);
// kept as a regression test.
TEST(ConfigYaml, SubnormalValueRoundTrips) {
  SimConfig c;
  c.cleaning.clean_threshold = std::numeric_limits<double>::denorm_min();
  ASSERT_TRUE(sim::config_errors(c).empty());
  SimConfig back;
  EXPECT_NO_THROW(back = parse_sim_config(to_yaml(c), "subnormal"));
  EXPECT_EQ(back.cleaning.clean_threshold, c.cleaning.clean_threshold);
}

// Every field at the bottom, then at the top of its range.
TEST(ConfigYaml, RangeEndsRoundTrip) {
  for (const bool top : {false, true}) {
    SimConfig c;
    for (const auto& f : sim::config_fields(c)) {
      const double v = top ? f.max : f.min;
      std::visit([v](auto* p) { *p = static_cast<std::remove_pointer_t<decltype(p)>>(v); }, f.value);
    }
    ASSERT_TRUE(sim::config_errors(c).empty()) << (top ? "max" : "min");
    SCOPED_TRACE(top ? "max" : "min");
    expect_same_fields(parse_sim_config(to_yaml(c), "ends"), c);
  }
}

TEST(ConfigYaml, LoadSimConfigReadsWhatToYamlWrote) {
  const fs::path path = fs::temp_directory_path() /
                        ("railsan_config_test_" + std::to_string(static_cast<long long>(::getpid())) + ".yaml");
  SimConfig c;
  c.spreading.period_steps = 9;
  c.crowd.max_reduction = 0.125;
  {
    std::ofstream out(path);
    out << to_yaml(c);
  }
  SimConfig back;
  EXPECT_NO_THROW(back = load_sim_config(path));
  std::error_code ec;
  fs::remove(path, ec);
  expect_same_fields(back, c);
}

// ---------------------------------------------------------------------------------------------
// Parsing

TEST(ConfigParse, EmptyTextGivesDefaults) {
  expect_same_fields(parse_sim_config("", "empty"), SimConfig{});
  expect_same_fields(parse_sim_config("# only a comment\n", "comment"), SimConfig{});
}

TEST(ConfigParse, PartialFileOverlaysDefaults) {
  const SimConfig c = parse_sim_config("spreading:\n  period_steps: 4\ncrowd:\n  moving: true\n", "partial");
  SimConfig expected;
  expected.spreading.period_steps = 4;
  expected.crowd.moving = true;
  expect_same_fields(c, expected);
}

TEST(ConfigParse, UnknownSection) {
  EXPECT_THAT(parse_error("nosuchsection:\n  probability: 0.1\n", "my.yaml"),
              AllOf(HasSubstr("my.yaml"), HasSubstr("nosuchsection")));
}

TEST(ConfigParse, UnknownKey) {
  EXPECT_THAT(parse_error("spreading:\n  sigma: 0.9\n", "my.yaml"),
              AllOf(HasSubstr("my.yaml"), HasSubstr("unknown key 'spreading.sigma'")));
}

TEST(ConfigParse, OutOfRange) {
  EXPECT_THAT(parse_error("spreading:\n  sigma_cells: -1\n", "my.yaml"),
              AllOf(HasSubstr("my.yaml"), HasSubstr("spreading.sigma_cells"), HasSubstr("outside")));
  EXPECT_THAT(parse_error("episode:\n  max_steps: 0\n", "my.yaml"),
              AllOf(HasSubstr("my.yaml"), HasSubstr("episode.max_steps"), HasSubstr("outside")));
  EXPECT_THAT(parse_error("clusters:\n  probability: 1.0000001\n", "my.yaml"),
              AllOf(HasSubstr("my.yaml"), HasSubstr("clusters.probability"), HasSubstr("outside")));
  // The moving crowd's group deposit (case study 2).
  EXPECT_THAT(parse_error("crowd:\n  deposit_per_person: 2\n", "my.yaml"),
              AllOf(HasSubstr("my.yaml"), HasSubstr("crowd.deposit_per_person = 2 is outside [0, 1]")));
  EXPECT_THAT(parse_error("crowd:\n  max_people: 0\n", "my.yaml"),
              AllOf(HasSubstr("my.yaml"), HasSubstr("crowd.max_people = 0 is outside [1, 100000]")));
  // An integer far beyond int (and beyond long long) is an error, not a wrap-around.
  EXPECT_THAT(parse_error("episode:\n  max_steps: 4294967697\n", "my.yaml"),
              AllOf(HasSubstr("my.yaml"), HasSubstr("episode.max_steps")));
  EXPECT_THAT(parse_error("episode:\n  max_steps: 99999999999999999999999\n", "my.yaml"),
              AllOf(HasSubstr("my.yaml"), HasSubstr("episode.max_steps")));
}

TEST(ConfigParse, RangeEndsAreAccepted) {
  const SimConfig c = parse_sim_config("spreading:\n  sigma_cells: 0.1\nepisode:\n  max_steps: 1\n", "ends");
  EXPECT_DOUBLE_EQ(c.spreading.sigma_cells, 0.1);
  EXPECT_EQ(c.episode.max_steps, 1);
}

TEST(ConfigParse, WrongType) {
  EXPECT_THAT(parse_error("episode:\n  max_steps: 2.5\n", "my.yaml"),
              AllOf(HasSubstr("my.yaml"), HasSubstr("episode.max_steps"), HasSubstr("integer")));
  EXPECT_THAT(parse_error("spreading:\n  sigma_cells: abc\n", "my.yaml"),
              AllOf(HasSubstr("my.yaml"), HasSubstr("spreading.sigma_cells"), HasSubstr("number")));
  EXPECT_THAT(parse_error("crowd:\n  moving: maybe\n", "my.yaml"),
              AllOf(HasSubstr("my.yaml"), HasSubstr("crowd.moving"), HasSubstr("true or false")));
  EXPECT_THAT(parse_error("spreading:\n  sigma_cells: 1.5x\n", "my.yaml"),
              AllOf(HasSubstr("my.yaml"), HasSubstr("spreading.sigma_cells")));
  EXPECT_THAT(parse_error("spreading:\n  period_steps: [1, 2]\n", "my.yaml"),
              AllOf(HasSubstr("my.yaml"), HasSubstr("spreading.period_steps")));
}

TEST(ConfigParse, NotANumberIsRejected) {
  for (const char* nan : {".nan", "nan", ".NaN", "inf", ".inf", "-.inf"}) {
    EXPECT_THAT(parse_error(std::string("spreading:\n  sigma_cells: ") + nan + "\n", "my.yaml"),
                AllOf(HasSubstr("my.yaml"), HasSubstr("spreading.sigma_cells")))
        << nan;
  }
}

TEST(ConfigParse, SectionThatIsAScalar) {
  EXPECT_THAT(parse_error("spreading: 4\n", "my.yaml"), AllOf(HasSubstr("my.yaml"), HasSubstr("spreading")));
  EXPECT_THAT(parse_error("crowd: [1, 2]\n", "my.yaml"), AllOf(HasSubstr("my.yaml"), HasSubstr("crowd")));
}

TEST(ConfigParse, TopLevelThatIsNotAMapping) {
  EXPECT_THAT(parse_error("- clusters\n- spreading\n", "my.yaml"), HasSubstr("my.yaml"));
  EXPECT_THAT(parse_error("42\n", "my.yaml"), HasSubstr("my.yaml"));
}

// Regression (common/config/config_io.cpp, from_node: `section.first.as<std::string>()` and
// `kv.first.as<std::string>()`): a section or key name that is not a scalar (YAML complex key) lets
// YAML::TypedBadConversion escape instead of a ConfigError naming the origin. This test fails until
// that is fixed.
TEST(ConfigParse, NameThatIsNotAScalar) {
  EXPECT_THAT(parse_error("? [a, b]\n: {x: 1}\n", "my.yaml"), HasSubstr("my.yaml"));
  EXPECT_THAT(parse_error("spreading:\n  ? [a]\n  : 1\n", "my.yaml"), HasSubstr("my.yaml"));
}

TEST(ConfigParse, InvalidYaml) {
  EXPECT_THAT(parse_error("spreading:\n  period_steps: [1, 2\n", "my.yaml"),
              AllOf(HasSubstr("my.yaml"), HasSubstr("not valid YAML")));
}

// ---------------------------------------------------------------------------------------------
// apply_override (--set)

TEST(ConfigOverride, SetsTheField) {
  SimConfig c;
  apply_override(c, "spreading.period_steps=6");
  EXPECT_EQ(c.spreading.period_steps, 6);
  apply_override(c, "crowd.moving=true");
  EXPECT_TRUE(c.crowd.moving);
  apply_override(c, "clusters.probability=0.5");
  EXPECT_DOUBLE_EQ(c.clusters.probability, 0.5);
  // Nothing else changed.
  SimConfig expected;
  expected.spreading.period_steps = 6;
  expected.crowd.moving = true;
  expected.clusters.probability = 0.5;
  expect_same_fields(c, expected);
}

TEST(ConfigOverride, Errors) {
  SimConfig c;
  EXPECT_THAT(override_error(c, "nonsense"), HasSubstr("nonsense"));
  EXPECT_THAT(override_error(c, "no.such=1"), HasSubstr("no.such"));
  EXPECT_THAT(override_error(c, "spreading.period_steps=-3"), HasSubstr("spreading.period_steps"));
  EXPECT_THAT(override_error(c, "spreading.period_steps="), HasSubstr("spreading.period_steps"));
  EXPECT_THAT(override_error(c, "spreading.period_steps=2.5"), HasSubstr("spreading.period_steps"));
  EXPECT_THAT(override_error(c, "crowd.moving=maybe"), HasSubstr("crowd.moving"));
  // A failed override leaves the config as it was.
  expect_same_fields(c, SimConfig{});
}

// ---------------------------------------------------------------------------------------------
// load_sim_config

TEST(ConfigLoad, MissingFileNamesTheFile) {
  const fs::path path = fs::temp_directory_path() /
                        ("railsan_config_test_missing_" + std::to_string(static_cast<long long>(::getpid())) + ".yaml");
  ASSERT_FALSE(fs::exists(path));
  try {
    (void)load_sim_config(path);
    ADD_FAILURE() << "no error for a missing file";
  } catch (const ConfigError& e) {
    EXPECT_THAT(std::string(e.what()), AllOf(HasSubstr(path.string()), HasSubstr("no such")));
  }
}

TEST(ConfigLoad, FolderIsNotAConfigFile) {
  const fs::path dir = fs::temp_directory_path();
  EXPECT_THROW((void)load_sim_config(dir), ConfigError);
}

TEST(ConfigLoad, ErrorsInAFileNameTheFile) {
  const fs::path path = fs::temp_directory_path() /
                        ("railsan_config_test_bad_" + std::to_string(static_cast<long long>(::getpid())) + ".yaml");
  {
    std::ofstream out(path);
    out << "episode:\n  max_steps: 0\n";
  }
  std::string message;
  try {
    (void)load_sim_config(path);
  } catch (const ConfigError& e) {
    message = e.what();
  }
  std::error_code ec;
  fs::remove(path, ec);
  EXPECT_THAT(message, AllOf(HasSubstr(path.string()), HasSubstr("episode.max_steps")));
}

}  // namespace
}  // namespace railsan::config

namespace railsan::config {
namespace {
TEST(ConfigParse, AKeyGivenTwiceIsAnError) {
  // yaml-cpp would silently keep one of the two; a config must say which value it means.
  std::string message;
  try {
    parse_sim_config("spreading:\n  period_steps: 2\n  period_steps: 6\n", "dup.yaml");
  } catch (const sim::ConfigError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("dup.yaml"), std::string::npos) << message;
  EXPECT_NE(message.find("spreading.period_steps is given twice"), std::string::npos) << message;
}
}  // namespace
}  // namespace railsan::config
