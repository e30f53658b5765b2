// common/wifi on hand-made recordings, stations and crowds: parsing, anonymisation, the frame
// transform, the accounting of bad input, and clustering.
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include "scratch_dir.h"
#include "sim_test_support.h"
#include "wifi/updates.h"
#include "wifi/wifi.h"

namespace railsan::wifi {
namespace {

using test::drawn_map;
using test::open_map;

constexpr const char* kSalt = "test-salt";

struct Replay {
  Accounting accounting;
  std::vector<Position> positions;
};

Replay replay(const std::string& text, const StationFrame& frame, const sim::StationMap& map,
              std::string_view salt = kSalt) {
  std::istringstream in(text);
  Replay r;
  r.accounting = read_recording(in, frame, map, salt, [&](const Position& p) { r.positions.push_back(p); });
  return r;
}

using Counts = std::map<std::string, std::uint64_t>;

// ---------------------------------------------------------------- anonymisation

TEST(Anonymize, IsTheFirstHalfOfHmacSha256) {
  // RFC 4231 test case 2: key "Jefe", data "what do ya want for nothing?"
  // -> 5bdcc146bf60754e6a042426089575c7 5a003f089d2739839dec58b964ec3843.
  EXPECT_EQ(anonymize("what do ya want for nothing?", "Jefe"), "5bdcc146bf60754e6a042426089575c7");
  // RFC 4231 test case 1: key 20 x 0x0b, data "Hi There".
  EXPECT_EQ(anonymize("Hi There", std::string(20, '\x0b')), "b0344c61d8db38535ca8afceaf0bf12b");
}

TEST(Anonymize, IsStableForASaltAndDiffersAcrossSalts) {
  const std::string a = anonymize("aa:bb:cc:dd:ee:ff", "salt-1");
  EXPECT_EQ(a, anonymize("aa:bb:cc:dd:ee:ff", "salt-1"));
  EXPECT_NE(a, anonymize("aa:bb:cc:dd:ee:ff", "salt-2"));
  EXPECT_NE(a, anonymize("aa:bb:cc:dd:ee:fe", "salt-1"));
  ASSERT_EQ(a.size(), 32u);
  EXPECT_EQ(a.find_first_not_of("0123456789abcdef"), std::string::npos) << a;
}

// Every form in which a raw id could leak: as given, lower/upper case, without colons.
std::vector<std::string> leak_forms(const std::string& raw) {
  std::string lower = raw, upper = raw, bare_lower, bare_upper;
  for (auto& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (auto& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  for (char c : lower)
    if (c != ':') bare_lower += c;
  for (char c : upper)
    if (c != ':') bare_upper += c;
  return {raw, lower, upper, bare_lower, bare_upper};
}

TEST(Anonymize, NoRawIdReachesPositionsAccountingOrErrors) {
  const auto map = drawn_map({".....",
                              ".....",
                              "..#..",
                              ".....",
                              "....."});
  const std::vector<std::string> raw_ids{"AA:BB:CC:00:00:01", "aa:bb:cc:00:00:02", "Aa:Bb:Cc:00:00:03",
                                         "aa:bb:cc:00:00:04", "aa:bb:cc:00:00:05", "aa:bb:cc:00:00:06"};
  const std::string csv = "timestamp,id,x,y,accuracy\n"
                          "10," + raw_ids[0] + ",0.5,0.5,3\n"
                          "11," + raw_ids[1] + ",nan,0.5,3\n"           // not_a_number
                          "12," + raw_ids[2] + ",2.5,2.5,3\n"           // in_obstacle
                          "13," + raw_ids[3] + ",9,9,3\n"               // outside_station
                          "14," + raw_ids[4] + ",x,1,3\n"               // malformed
                          "9," + raw_ids[5] + ",1.5,1.5,3\n"            // out_of_order
                          "10," + raw_ids[0] + ",0.5,0.5,3\n"           // duplicate
                          "15," + raw_ids[5] + ",1.5,1";                // truncated
  // JSON Lines: one post a line, the last one cut short.
  const std::string json =
      R"({"version":"2.0","type":"DevicesSeen","data":{"observations":[)"
      R"({"clientMac":")" + raw_ids[1] + R"(","seenEpoch":20,"location":{"x":[1.5],"y":[1.5],"unc":3}},)"
      R"({"clientMac":")" + raw_ids[2] + R"(","seenEpoch":21,"location":null},)"               // no_location
      R"({"clientMac":")" + raw_ids[3] + R"(","seenEpoch":"later","location":{"x":1,"y":1,"unc":3}},)"  // malformed
      R"({"clientMac":")" + raw_ids[4] + R"(","seenEpoch":22,"location":{"lat":41.9,"lng":12.5,"unc":3}}]}})"  // no_location
      "\n" R"({"data":{"observations":[{"clientMac":")" + raw_ids[5] + R"(","seenEpoch":23,"locat)";  // truncated

  std::vector<std::string> texts;
  for (const std::string* input : {&csv, &json}) {
    try {
      const Replay r = replay(*input, StationFrame{}, *map);
      for (const auto& p : r.positions) texts.push_back(p.anon_id);
      for (const auto& [reason, count] : r.accounting.rejected) texts.push_back(reason);
      texts.push_back(describe(r.accounting));
      EXPECT_GT(r.accounting.rejected_total(), 0u);
      EXPECT_GT(r.accounting.used, 0u);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "read_recording threw on bad input";
      texts.push_back(e.what());
    }
  }
  try {
    std::ostringstream out;
    write_csv_record(out, 1.0, "aa:bb:cc:00:00:07,", 1, 1, 1);
    ADD_FAILURE() << "an id with a comma was written";
  } catch (const std::invalid_argument& e) {
    texts.push_back(e.what());
  }
  auto all_ids = raw_ids;
  all_ids.push_back("aa:bb:cc:00:00:07");
  for (const auto& raw : all_ids)
    for (const auto& form : leak_forms(raw))
      for (const auto& text : texts) EXPECT_EQ(text.find(form), std::string::npos) << "'" << form << "' in '" << text << "'";
}

// ---------------------------------------------------------------- frames and cells

TEST(StationFrame, RotatesThenShiftsIntoTheMapAndRowZeroIsTheTop) {
  // 6 rows x 5 cols of 0.5 m whose lower-left corner is at (10, 20): the map covers
  // x in [10, 12.5), y in [20, 23).
  auto map = std::make_shared<sim::StationMap>(*open_map(6, 5));
  map->resolution_m = 0.5;
  map->origin_x_m = 10.0;
  map->origin_y_m = 20.0;
  // WiFi (x, y) -> rotate 90 deg CCW -> (-y, x) -> shift (12, 21) -> map (12 - y, 21 + x).
  const StationFrame frame{12.0, 21.0, std::numbers::pi / 2};
  // (1.1, 0.6) -> map (11.4, 22.1) -> (1.4, 2.1) from the corner -> col 2, row 4 from the bottom -> row 1.
  // Unrotated it would be map (13.1, 21.6), off the map; rotated clockwise, (12.6, 19.9), off too.
  EXPECT_EQ(to_cell(frame, *map, 1.1, 0.6), (sim::Cell{1, 2}));
  // (0.2, 1.7) -> map (10.3, 21.2) -> (0.3, 1.2) -> col 0, row from bottom 2 -> row 3.
  EXPECT_EQ(to_cell(frame, *map, 0.2, 1.7), (sim::Cell{3, 0}));
  // (1.75, 0.2) -> map (11.8, 22.75) -> (1.8, 2.75) -> col 3, row from bottom 5 -> row 0, the top.
  EXPECT_EQ(to_cell(frame, *map, 1.75, 0.2), (sim::Cell{0, 3}));
  // (-0.9, 1.9) -> map (10.1, 20.1) -> the lower-left cell, the last row.
  EXPECT_EQ(to_cell(frame, *map, -0.9, 1.9), (sim::Cell{5, 0}));
  // (0, 3) -> map (9, 21): left of the map. (2.1, 1) -> map (11, 23.1): above it.
  EXPECT_EQ(to_cell(frame, *map, 0.0, 3.0), std::nullopt);
  EXPECT_EQ(to_cell(frame, *map, 2.1, 1.0), std::nullopt);
  EXPECT_EQ(to_cell(frame, *map, NAN, 1.0), std::nullopt);
  const MapPoint p = to_map_frame(frame, 1.1, 0.6);
  EXPECT_NEAR(p.x_m, 11.4, 1e-12);
  EXPECT_NEAR(p.y_m, 22.1, 1e-12);
}

TEST(StationFrame, AMapOriginWithYawTurnsTheGrid) {
  // ROS origin yaw 90 deg: the image's columns run along map +y and its rows (bottom up) along -x.
  auto map = std::make_shared<sim::StationMap>(*open_map(3, 4));
  map->origin_yaw_rad = std::numbers::pi / 2;
  // Map (-0.2, 1.3): 1.3 along the columns (col 1), 0.2 up the rows (the bottom row, 2).
  EXPECT_EQ(map_point_to_cell(*map, {-0.2, 1.3}), (sim::Cell{2, 1}));
  // Map (-2.5, 3.9): col 3, row from bottom 2 -> row 0.
  EXPECT_EQ(map_point_to_cell(*map, {-2.5, 3.9}), (sim::Cell{0, 3}));
  EXPECT_EQ(map_point_to_cell(*map, {0.2, 1.3}), std::nullopt);  // below the bottom row once turned
}

TEST(StationFrame, LatLngBecomeMetresEastAndNorthOfTheReference) {
  StationFrame frame;
  EXPECT_EQ(lat_lng_to_metres(frame, 41.9, 12.5), std::nullopt);
  frame.ref_lat_deg = 41.9;
  frame.ref_lng_deg = 12.5;
  // 0.001 deg of latitude = 6 371 008.8 m x 0.001 x pi/180 = 111.195 m; 0.0005 deg of longitude at
  // 41.9 deg = 111.195 / 2 x cos(41.9 deg) = 55.598 x 0.74431 = 41.382 m.
  const auto en = lat_lng_to_metres(frame, 41.901, 12.5005);
  ASSERT_TRUE(en);
  EXPECT_NEAR(en->north_m, 111.195, 0.001);
  EXPECT_NEAR(en->east_m, 41.382, 0.001);
  const auto west_south = lat_lng_to_metres(frame, 41.899, 12.4995);
  EXPECT_NEAR(west_south->north_m, -111.195, 0.001);
  EXPECT_NEAR(west_south->east_m, -41.382, 0.001);
}

TEST(StationFrame, LoadsTheWifiSectionAndNamesTheFileAndKeyOnErrors) {
  test::ScratchDir dir("wifi");
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  const auto full = load_station_frame(write("full.yaml", "name: termini\nwifi:\n  origin_x_m: 12.5\n  origin_y_m: -3\n"
                                                          "  rotation_rad: 1.5\n  ref_lat_deg: 41.9\n  ref_lng_deg: 12.5\n"));
  EXPECT_EQ(full.origin_x_m, 12.5);
  EXPECT_EQ(full.origin_y_m, -3.0);
  EXPECT_EQ(full.rotation_rad, 1.5);
  EXPECT_EQ(full.ref_lat_deg, 41.9);
  EXPECT_EQ(full.ref_lng_deg, 12.5);

  const auto defaults = load_station_frame(write("defaults.yaml", "wifi:\n  origin_x_m: 2\n"));
  EXPECT_EQ(defaults.origin_x_m, 2.0);
  EXPECT_EQ(defaults.origin_y_m, 0.0);
  EXPECT_EQ(defaults.rotation_rad, 0.0);
  EXPECT_FALSE(defaults.has_geo_reference());
  EXPECT_FALSE(load_station_frame(write("none.yaml", "other: 1\n")).has_geo_reference());

  auto error_of = [&](const std::string& name, const std::string& text) -> std::string {
    const auto path = write(name, text);
    try {
      load_station_frame(path);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "no error";
  };
  const std::string bad = error_of("bad.yaml", "wifi:\n  origin_y_m: north\n");
  EXPECT_NE(bad.find("bad.yaml"), std::string::npos) << bad;
  EXPECT_NE(bad.find("wifi.origin_y_m"), std::string::npos) << bad;
  const std::string nan = error_of("nan.yaml", "wifi:\n  rotation_rad: .nan\n");
  EXPECT_NE(nan.find("wifi.rotation_rad"), std::string::npos) << nan;
  const std::string unknown = error_of("unknown.yaml", "wifi:\n  rotation_deg: 90\n");
  EXPECT_NE(unknown.find("wifi.rotation_deg"), std::string::npos) << unknown;
  const std::string half = error_of("half.yaml", "wifi:\n  ref_lat_deg: 41.9\n");
  EXPECT_NE(half.find("wifi.ref_lng_deg"), std::string::npos) << half;
  const std::string range = error_of("range.yaml", "wifi:\n  ref_lat_deg: 91\n  ref_lng_deg: 12\n");
  EXPECT_NE(range.find("wifi.ref_lat_deg"), std::string::npos) << range;
  const std::string missing = error_of("x.yaml", "");
  EXPECT_EQ(missing, "no error");  // an empty file: every default
  std::filesystem::remove(dir / "x.yaml");
  try {
    load_station_frame((dir / "x.yaml").string());
    ADD_FAILURE() << "a missing file loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("x.yaml"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------- CSV

TEST(ReadRecording, CsvInTheDefaultColumnOrder) {
  auto map = std::make_shared<sim::StationMap>(*open_map(10, 20));
  map->resolution_m = 0.5;  // 10 m x 5 m
  const StationFrame frame{1.0, 0.5, 0.0};  // WiFi (x, y) -> map (x + 1, y + 0.5)
  const auto r = replay("timestamp,id,x,y,accuracy\n"
                        "36000.250,client-a,2.2,3.0,3.5\n"
                        "36001,client-b,0,0,2\n",
                        frame, *map);
  EXPECT_EQ(r.accounting.read, 2u);
  EXPECT_EQ(r.accounting.used, 2u);
  EXPECT_EQ(r.accounting.rejected, Counts{});
  ASSERT_EQ(r.positions.size(), 2u);
  const Position& a = r.positions[0];
  EXPECT_EQ(a.time_s, 36000.25);
  EXPECT_EQ(a.anon_id, anonymize("client-a", kSalt));
  EXPECT_NEAR(a.x_m, 3.2, 1e-12);
  EXPECT_NEAR(a.y_m, 3.5, 1e-12);
  EXPECT_EQ(a.accuracy_m, 3.5);
  // (3.2, 3.5) / 0.5 m -> col 6, row from bottom 7 -> row 10-1-7 = 2.
  EXPECT_EQ(a.cell, (sim::Cell{2, 6}));
  // (1, 0.5) -> col 2, row from bottom 1 -> row 8.
  EXPECT_EQ(r.positions[1].cell, (sim::Cell{8, 2}));
  EXPECT_EQ(r.positions[1].anon_id, anonymize("client-b", kSalt));
}

TEST(ReadRecording, CsvColumnsInTheOrderTheHeaderGives) {
  const auto map = open_map(10, 10);
  const auto r = replay("\xEF\xBB\xBF" "Accuracy, ID ,y,floor,x,Timestamp\r\n"
                        "2.5,client-a,7.25,1,1.5,100\r\n"
                        "\n"
                        "1.0,client-b,0.5,2,9.5,2020-12-03T12:00:00Z\r\n",
                        StationFrame{}, *map);
  EXPECT_EQ(r.accounting.rejected, Counts{});
  ASSERT_EQ(r.positions.size(), 2u);
  EXPECT_EQ(r.positions[0].time_s, 100.0);
  EXPECT_EQ(r.positions[0].x_m, 1.5);
  EXPECT_EQ(r.positions[0].y_m, 7.25);
  EXPECT_EQ(r.positions[0].accuracy_m, 2.5);
  EXPECT_EQ(r.positions[0].cell, (sim::Cell{2, 1}));  // row 10-1-7
  EXPECT_EQ(r.positions[0].anon_id, anonymize("client-a", kSalt));
  // 2020-12-03 is day 18 599 of the Unix epoch: 18 599 x 86 400 + 12 h.
  EXPECT_EQ(r.positions[1].time_s, 1606996800.0);
  EXPECT_EQ(r.positions[1].cell, (sim::Cell{9, 9}));
}

TEST(ReadRecording, ALastLineWithoutNewlineThatParsesIsUsed) {
  const auto map = open_map(4, 4);
  const auto r = replay("timestamp,id,x,y,accuracy\n1,a,1,1,3", StationFrame{}, *map);
  EXPECT_EQ(r.accounting.used, 1u);
  EXPECT_EQ(r.accounting.rejected, Counts{});
}

TEST(CsvFormat, WritesTheHeaderAndRecordsThatReadBackExactly) {
  std::ostringstream out;
  write_csv_header(out);
  write_csv_record(out, 36000.25, "3f9c", 12.5, 4.25, 3.0);
  write_csv_record(out, 36001.0004, "b", 0.1, 1.0 / 3.0, 2.75);
  EXPECT_EQ(out.str().substr(0, out.str().find('\n', 26) + 1),
            "timestamp,id,x,y,accuracy\n36000.250,3f9c,12.5,4.25,3\n");
  EXPECT_NE(out.str().find("\n36001.000,b,0.1,"), std::string::npos) << out.str();
  auto map = std::make_shared<sim::StationMap>(*open_map(20, 20));
  const auto r = replay(out.str(), StationFrame{}, *map);
  ASSERT_EQ(r.positions.size(), 2u);
  EXPECT_EQ(r.positions[1].time_s, 36001.0);
  EXPECT_EQ(r.positions[1].x_m, 0.1);
  EXPECT_EQ(r.positions[1].y_m, 1.0 / 3.0);  // the shortest round-trip form reads back bit for bit
  EXPECT_EQ(r.positions[1].accuracy_m, 2.75);
  std::ostringstream ignored;
  EXPECT_THROW(write_csv_record(ignored, 1, "", 1, 1, 1), std::invalid_argument);
  EXPECT_THROW(write_csv_record(ignored, 1, "a\nb", 1, 1, 1), std::invalid_argument);
}

// ---------------------------------------------------------------- JSON

TEST(ReadRecording, MerakiV2WithXyArraysAndSeenTime) {
  const auto map = open_map(20, 20);
  const auto r = replay(R"({"version":"2.0","secret":"s","type":"DevicesSeen","data":{"apMac":"00:18:0a:13:dd:b0",
    "observations":[
      {"clientMac":"aa:bb:cc:dd:ee:01","seenEpoch":1607000000,"seenTime":"2020-12-03T12:53:20Z",
       "location":{"lat":41.9,"lng":12.5,"x":[12.3, 99],"y":[4.5, 99],"unc":3.2}},
      {"clientMac":"aa:bb:cc:dd:ee:02","seenTime":"2020-12-03T12:53:21.5Z",
       "location":{"x":7,"y":8.5,"unc":1}}]}})",
                        StationFrame{}, *map);
  EXPECT_EQ(r.accounting.read, 2u);
  EXPECT_EQ(r.accounting.rejected, Counts{});
  ASSERT_EQ(r.positions.size(), 2u);
  EXPECT_EQ(r.positions[0].time_s, 1607000000.0);
  EXPECT_EQ(r.positions[0].anon_id, anonymize("aa:bb:cc:dd:ee:01", kSalt));
  EXPECT_EQ(r.positions[0].x_m, 12.3);  // x/y preferred over lat/lng, first floor plan
  EXPECT_EQ(r.positions[0].y_m, 4.5);
  EXPECT_EQ(r.positions[0].accuracy_m, 3.2);
  EXPECT_EQ(r.positions[0].cell, (sim::Cell{15, 12}));  // row 20-1-4
  // No seenEpoch: 1607000000 (12:53:20) + 1.5 s.
  EXPECT_EQ(r.positions[1].time_s, 1607000001.5);
  EXPECT_EQ(r.positions[1].cell, (sim::Cell{11, 7}));
}

TEST(ReadRecording, MerakiV2WithLatLngAndAReference) {
  const auto map = open_map(120, 100);  // 1 m cells, lower-left corner at (0, 0)
  StationFrame frame;
  frame.ref_lat_deg = 41.9;
  frame.ref_lng_deg = 12.5;
  const std::string doc = R"({"version":"2.0","type":"DevicesSeen","data":{"observations":[
      {"clientMac":"aa:bb:cc:dd:ee:01","seenEpoch":10,"location":{"lat":41.901,"lng":12.5005,"unc":4,"x":[],"y":[]}}]}})";
  const auto r = replay(doc, frame, *map);
  ASSERT_EQ(r.positions.size(), 1u);
  // 111.195 m north, 41.382 m east (see LatLngBecomeMetresEastAndNorthOfTheReference).
  EXPECT_NEAR(r.positions[0].y_m, 111.195, 0.001);
  EXPECT_NEAR(r.positions[0].x_m, 41.382, 0.001);
  EXPECT_EQ(r.positions[0].cell, (sim::Cell{120 - 1 - 111, 41}));
  EXPECT_EQ(r.positions[0].accuracy_m, 4.0);
  // Without the reference the same observation cannot be placed.
  const auto unplaced = replay(doc, StationFrame{}, *map);
  EXPECT_EQ(unplaced.accounting.rejected, (Counts{{"no_location", 1}}));
}

TEST(ReadRecording, JsonLinesPrettyDocumentsAndArraysOfDocuments) {
  const auto map = open_map(10, 10);
  auto post = [](const std::string& mac, int epoch, double x) {
    return R"({"version":"2.0","data":{"observations":[{"clientMac":")" + mac + R"(","seenEpoch":)" +
           std::to_string(epoch) + R"(,"location":{"x":[)" + std::to_string(x) + R"(],"y":[1],"unc":3}}]}})";
  };
  const auto lines = replay(post("m1", 1, 1.5) + "\n\n" + post("m2", 2, 2.5) + "\r\n" + post("m3", 3, 3.5) + "\n",
                            StationFrame{}, *map);
  EXPECT_EQ(lines.accounting.read, 3u);
  EXPECT_EQ(lines.accounting.used, 3u);
  ASSERT_EQ(lines.positions.size(), 3u);
  EXPECT_EQ(lines.positions[2].anon_id, anonymize("m3", kSalt));
  EXPECT_EQ(lines.positions[2].cell, (sim::Cell{8, 3}));

  const auto pretty = replay("{\n  \"version\": \"2.0\",\n  \"data\": {\n    \"observations\": [\n"
                             "      {\"clientMac\": \"m1\", \"seenEpoch\": 5,\n"
                             "       \"location\": {\"x\": 4.5, \"y\": 5.5, \"unc\": 2}}\n    ]\n  }\n}\n",
                             StationFrame{}, *map);
  EXPECT_EQ(pretty.accounting.read, 1u);
  ASSERT_EQ(pretty.positions.size(), 1u);
  EXPECT_EQ(pretty.positions[0].cell, (sim::Cell{4, 4}));

  const auto array = replay("[\n" + post("m1", 1, 1.5) + ",\n" + post("m2", 2, 2.5) + "\n]\n", StationFrame{}, *map);
  EXPECT_EQ(array.accounting.used, 2u);
  EXPECT_EQ(array.accounting.rejected, Counts{});

  // JSON Lines whose first line is broken: the rest still counts.
  const auto broken_first = replay("{\"data\": [\n" + post("m1", 1, 1.5) + "\n", StationFrame{}, *map);
  EXPECT_EQ(broken_first.accounting.read, 2u);
  EXPECT_EQ(broken_first.accounting.used, 1u);
  EXPECT_EQ(broken_first.accounting.rejected, (Counts{{"malformed", 1}}));
}

TEST(ReadRecording, MerakiV3TakesTheLatestLocation) {
  const auto map = open_map(10, 10);
  const auto r = replay(R"({"version":"3.0","type":"WiFi","data":{"networkId":"N_1","observations":[
      {"clientMac":"aa:bb:cc:dd:ee:01","locations":[
         {"x":8.5,"y":8.5,"variance":9,"time":"2021-03-01T08:30:05Z"},
         {"x":"2.5","y":"3.5","variance":2.5,"time":"2021-03-01T08:30:15Z","lat":"41.9","lng":"12.5"},
         {"x":0.5,"y":0.5,"variance":9,"time":"2021-03-01T08:30:10Z"}]},
      {"clientMac":"aa:bb:cc:dd:ee:02","latestRecord":{"time":"2021-03-01T08:30:16Z","nearestApMac":"00:11"}}]}})",
                        StationFrame{}, *map);
  EXPECT_EQ(r.accounting.read, 2u);
  EXPECT_EQ(r.accounting.rejected, (Counts{{"no_location", 1}}));  // latestRecord without a position
  ASSERT_EQ(r.positions.size(), 1u);
  EXPECT_EQ(r.positions[0].time_s, 1614587415.0);  // 2021-03-01: day 18 687; + 8:30:15
  EXPECT_EQ(r.positions[0].x_m, 2.5);
  EXPECT_EQ(r.positions[0].y_m, 3.5);
  EXPECT_EQ(r.positions[0].accuracy_m, 2.5);
  EXPECT_EQ(r.positions[0].cell, (sim::Cell{6, 2}));
}

// ---------------------------------------------------------------- accounting

TEST(ReadRecording, CountsEveryBadCsvRecordUnderItsReason) {
  // 5 x 5 cells of 1 m; the obstacle (row 2, col 2) covers x in [2, 3), y in [2, 3).
  const auto map = drawn_map({".....",
                              ".....",
                              "..#..",
                              ".....",
                              "....."});
  const auto r = replay("timestamp,id,x,y,accuracy\n"
                        "10.000,id-01,0.5,0.5,3\n"        // used
                        "11.000,id-02,1.5,1.5,3\n"        // used
                        "11.000,id-02,3.5,3.5,3\n"        // duplicate: id-02 at 11 again
                        "9.000,id-03,1.5,1.5,3\n"         // out_of_order: older than 11
                        "this is not a record\n"          // malformed
                        "12.000,id-04,nan,1.5,3\n"        // not_a_number
                        "12.000,id-05,1.5,1.5,-inf\n"     // not_a_number
                        "13.000,id-06,7.5,1.5,3\n"        // outside_station
                        "13.000,id-07,2.5,2.5,3\n"        // in_obstacle
                        "14.000,id-08,1.5\n"              // malformed: too few fields
                        "15.000,id-09,1.5,1.5,3,4\n"      // malformed: too many fields
                        "abc,id-10,1.5,1.5,3\n"           // malformed: the time is not a number
                        "15.000,,1.5,1.5,3\n"             // malformed: no id
                        "15.000,id-11,1.5,1.5,-1\n"       // accuracy_out_of_range: negative
                        "   \n"                           // blank: not a record
                        "16.000,id-12,4.5,0.5,3\n"        // used
                        "17.000,id-13,1.5,2",             // truncated: the file ends mid-line
                        StationFrame{}, *map);
  EXPECT_EQ(r.accounting.rejected, (Counts{{"accuracy_out_of_range", 1}, {"duplicate", 1}, {"in_obstacle", 1},
                                           {"malformed", 5}, {"not_a_number", 2}, {"out_of_order", 1},
                                           {"outside_station", 1}, {"truncated", 1}}));
  EXPECT_EQ(r.accounting.used, 3u);
  EXPECT_EQ(r.accounting.read, 16u);
  EXPECT_EQ(r.accounting.read, r.accounting.used + r.accounting.rejected_total());
  ASSERT_EQ(r.positions.size(), 3u);
  EXPECT_EQ(r.positions[1].cell, (sim::Cell{3, 1}));
  EXPECT_EQ(r.positions[2].cell, (sim::Cell{4, 4}));
  EXPECT_EQ(describe(r.accounting), "read 16, used 3, rejected 13 (accuracy_out_of_range 1, duplicate 1, in_obstacle 1, "
                                    "malformed 5, not_a_number 2, out_of_order 1, outside_station 1, truncated 1)");
}

TEST(ReadRecording, CountsEveryBadJsonObservationUnderItsReason) {
  const auto map = drawn_map({".....",
                              ".....",
                              "..#..",
                              ".....",
                              "....."});
  // JSON Lines: three posts, the last one cut short.
  const std::vector<std::string> observations{
      R"({"clientMac":"m1","seenEpoch":10,"location":{"x":[0.5],"y":[0.5],"unc":3}})",  // used
      R"({"seenEpoch":11,"location":{"x":1,"y":1,"unc":3}})",                            // malformed: no id
      R"({"clientMac":"m3","seenEpoch":11,"location":null})",                            // no_location
      R"({"clientMac":"m4","seenEpoch":11,"location":{"x":[],"y":[],"lat":41.9,"lng":12.5,"unc":3}})",  // no_location: no reference
      R"({"clientMac":"m5","seenEpoch":11,"location":{"x":"abc","y":1,"unc":3}})",       // malformed
      R"({"clientMac":"m6","seenEpoch":11,"location":{"x":"NaN","y":1,"unc":3}})",       // not_a_number
      R"({"clientMac":"m7","seenEpoch":11,"location":{"x":1,"y":1}})",                   // no_location: no uncertainty
      R"({"clientMac":"m8","seenTime":"yesterday","location":{"x":1,"y":1,"unc":3}})",   // malformed
      R"({"clientMac":"m9","seenEpoch":11,"location":{"x":2.5,"y":2.5,"unc":3}})",       // in_obstacle
      R"({"clientMac":"m1","seenEpoch":10,"location":{"x":[1.5],"y":[0.5],"unc":3}})",   // duplicate
      R"("not an observation")",                                                          // malformed
  };
  std::string post = R"({"data":{"observations":[)";
  for (std::size_t i = 0; i < observations.size(); ++i) post += (i ? "," : "") + observations[i];
  post += "]}}";
  const auto r = replay(post + "\n" +
                            R"({"version":"2.0","type":"DevicesSeen"})" "\n" +  // malformed: no observations
                            R"({"data":{"observations":[{"clientMac":"m9","seenEpoch":12,"location":{"x":1.5,"y":)",  // truncated
                        StationFrame{}, *map);
  EXPECT_EQ(r.accounting.rejected, (Counts{{"duplicate", 1}, {"in_obstacle", 1}, {"malformed", 5},
                                           {"no_location", 3}, {"not_a_number", 1}, {"truncated", 1}}));
  EXPECT_EQ(r.accounting.used, 1u);
  EXPECT_EQ(r.accounting.read, 13u);
  EXPECT_EQ(r.accounting.read, r.accounting.used + r.accounting.rejected_total());
}

TEST(ReadRecording, APrettyDocumentCutShortIsTruncated) {
  const auto map = open_map(5, 5);
  const auto r = replay("{\n  \"data\": {\n    \"observations\": [\n      {\"clientMac\": \"m1\", \"seenEpoch\": 5,\n",
                        StationFrame{}, *map);
  EXPECT_EQ(r.accounting.read, 1u);
  EXPECT_EQ(r.accounting.rejected, (Counts{{"truncated", 1}}));
  const auto broken = replay("{\n  \"data\": {\n    \"observations\": [ oops ]\n  }\n}\n", StationFrame{}, *map);
  EXPECT_EQ(broken.accounting.rejected, (Counts{{"malformed", 1}}));
  // A number beyond a double is not a JSON error to nlohmann but an out-of-range one: still malformed.
  const auto huge = replay("{\n  \"data\": {\"observations\": [{\"clientMac\": \"m1\", \"seenEpoch\": 1e400}]}\n}\n",
                           StationFrame{}, *map);
  EXPECT_EQ(huge.accounting.rejected, (Counts{{"malformed", 1}}));
  const auto huge_line = replay(R"({"data": {"observations": [{"clientMac": "m1", "seenEpoch": 1e400}]}})" "\n",
                                StationFrame{}, *map);
  EXPECT_EQ(huge_line.accounting.rejected, (Counts{{"malformed", 1}}));
}

TEST(ReadRecording, AnUnknownFormatIsOneRecordAndNoPositions) {
  const auto map = open_map(5, 5);
  static constexpr char kPngStart[] = "\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\0\x10";
  const std::string png(kPngStart, sizeof kPngStart - 1);
  for (const std::string& input : {std::string("hello\nworld\n"), png, std::string("timestamp,id,x,y\n1,a,1,1\n"),
                                   std::string("timestamp,id,x,x,y,accuracy\n"), std::string("\xEF\xBB\xBF\n")}) {
    const auto r = replay(input, StationFrame{}, *map);
    EXPECT_EQ(r.accounting.read, 1u) << input;
    EXPECT_EQ(r.accounting.used, 0u);
    EXPECT_EQ(r.accounting.rejected, (Counts{{"unknown_format", 1}})) << input;
    EXPECT_TRUE(r.positions.empty());
  }
  const auto empty = replay(" \n\n", StationFrame{}, *map);
  EXPECT_EQ(empty.accounting.read, 0u);
  EXPECT_EQ(empty.accounting.rejected_total(), 0u);
}

TEST(ReadRecording, EveryCutAndEveryGarbleIsAccountedFor) {
  // A file may end anywhere (a copy interrupted, a disk full) or hold any bytes: whatever it is,
  // nothing throws and every record read is used or rejected.
  const auto map = open_map(10, 10);
  StationFrame frame;
  frame.ref_lat_deg = 41.9;
  frame.ref_lng_deg = 12.5;
  const std::vector<std::string> samples{
      "timestamp,id,x,y,accuracy\n1.000,a,1,1,3\n2.000,b,nan,1,3\n3.000,c,1,1\n4.000,d,5.5,5.5,2\n",
      R"({"data":{"observations":[{"clientMac":"m1","seenEpoch":1,"location":{"x":[1],"y":[1],"unc":3}},)"
      R"({"clientMac":"m2","seenTime":"1970-01-01T00:00:02Z","location":{"lat":41.90001,"lng":12.50001,"unc":3}}]}})" "\n"
      R"({"data":{"observations":[{"clientMac":"m3","seenEpoch":3,"location":{"x":2,"y":2,"unc":1}}]}})" "\n",
      "{\n \"data\": {\"observations\": [\n  {\"clientMac\": \"m1\", \"seenEpoch\": 1, \"location\": {\"x\": 1, \"y\": 1, \"unc\": 3}}\n ]}\n}\n"};
  for (const auto& sample : samples) {
    for (std::size_t length = 0; length <= sample.size(); ++length) {
      const std::string cut = sample.substr(0, length);
      Replay r;
      ASSERT_NO_THROW(r = replay(cut, frame, *map)) << cut;
      EXPECT_EQ(r.accounting.read, r.accounting.used + r.accounting.rejected_total()) << cut;
      EXPECT_EQ(r.accounting.used, r.positions.size());
    }
    const Replay whole = replay(sample, frame, *map);
    EXPECT_GT(whole.accounting.used, 0u) << sample;
  }
  std::uint64_t state = 99;
  for (int trial = 0; trial < 200; ++trial) {
    std::string garbled = samples[static_cast<std::size_t>(trial) % samples.size()];
    for (int k = 0; k < 5; ++k) {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      garbled[(state >> 33) % garbled.size()] = static_cast<char>(state >> 17);
    }
    Replay r;
    ASSERT_NO_THROW(r = replay(garbled, frame, *map));
    EXPECT_EQ(r.accounting.read, r.accounting.used + r.accounting.rejected_total());
  }
}

TEST(ReadRecording, AnOverlongLineIsOneRecordTooLarge) {
  // Records padded beyond the 16 MiB a line may hold: they would be valid if read whole, but a
  // line that long is not a record of either format and is not held in memory.
  const auto map = open_map(5, 5);
  const std::string padding(17u << 20, ' ');
  const auto csv = replay("timestamp,id,x,y,accuracy\n1,a,1,1,3\n2,b,2,2,3" + padding + "\n3,c,2,2,3\n", StationFrame{}, *map);
  EXPECT_EQ(csv.accounting.used, 2u);
  EXPECT_EQ(csv.accounting.rejected, (Counts{{"too_large", 1}}));
  auto line = [](const std::string& mac, int epoch) {
    return R"({"data":{"observations":[{"clientMac":")" + mac + R"(","seenEpoch":)" + std::to_string(epoch) +
           R"(,"location":{"x":1,"y":1,"unc":3}}]}})";
  };
  const auto json = replay(line("m1", 1) + "\n" + line("m2", 2) + padding + "\n" + line("m3", 3) + "\n", StationFrame{}, *map);
  EXPECT_EQ(json.accounting.read, 3u);
  EXPECT_EQ(json.accounting.used, 2u);
  EXPECT_EQ(json.accounting.rejected, (Counts{{"too_large", 1}}));
}

// Issue 16 item 6: a timestamp a replay cannot pace (before 1970, after 2100, 1e18 s at which
// adding an update period no longer changes the double) is refused and counted, never used.
TEST(ReadRecording, TimestampsOutsideTheirRangeAreRefusedAndCounted) {
  const auto map = open_map(5, 5);
  const auto csv = replay("timestamp,id,x,y,accuracy\n"
                          "10,a,0.5,0.5,3\n"            // used
                          "1e18,b,0.5,0.5,3\n"          // time_out_of_range: after 2100
                          "-5,c,0.5,0.5,3\n"            // time_out_of_range: before 1970
                          "5e9,d,0.5,0.5,3\n"           // time_out_of_range: 2128
                          "9999-01-01T00:00:00Z,e,0.5,0.5,3\n"  // time_out_of_range
                          "4102444800,f,0.5,0.5,3\n",   // used: 2100-01-01, the last second allowed
                          StationFrame{}, *map);
  EXPECT_EQ(csv.accounting.read, 6u);
  EXPECT_EQ(csv.accounting.used, 2u);
  EXPECT_EQ(csv.accounting.rejected, (Counts{{"time_out_of_range", 4}}));
  ASSERT_EQ(csv.positions.size(), 2u);
  EXPECT_EQ(csv.positions[1].time_s, 4102444800.0);
  const auto json = replay(R"({"data":{"observations":[)"
                           R"({"clientMac":"m1","seenEpoch":1e18,"location":{"x":1,"y":1,"unc":3}},)"
                           R"({"clientMac":"m2","seenEpoch":1700000000,"location":{"x":1,"y":1,"unc":3}}]}})" "\n",
                           StationFrame{}, *map);
  EXPECT_EQ(json.accounting.used, 1u);
  EXPECT_EQ(json.accounting.rejected, (Counts{{"time_out_of_range", 1}}));
}

// Issue 16 item 10: two people with accuracy 1e308 made a cluster's radius infinite, and the server
// then dropped the whole cluster with the real people in it. Accuracy is 0 to 1000 m.
TEST(ReadRecording, AccuracyOutsideItsRangeIsRefusedAndCounted) {
  const auto map = open_map(5, 5);
  const auto r = replay("timestamp,id,x,y,accuracy\n"
                        "10,a,1.5,1.5,3\n"        // used
                        "10,b,1.6,1.5,1e308\n"    // accuracy_out_of_range
                        "10,c,1.7,1.5,1e308\n"    // accuracy_out_of_range
                        "11,d,1.5,1.6,1000\n"     // used: the largest allowed
                        "11,e,1.5,1.7,1000.5\n"   // accuracy_out_of_range
                        "11,f,1.5,1.8,-1\n"       // accuracy_out_of_range
                        "12,g,1.5,1.9,0\n",       // used
                        StationFrame{}, *map);
  EXPECT_EQ(r.accounting.read, 7u);
  EXPECT_EQ(r.accounting.used, 3u);
  EXPECT_EQ(r.accounting.rejected, (Counts{{"accuracy_out_of_range", 4}}));
  const auto clusters = cluster_positions(r.positions, 3.0);
  ASSERT_EQ(clusters.size(), 1u);
  EXPECT_EQ(clusters[0].people, 3u);
  EXPECT_TRUE(std::isfinite(clusters[0].radius_m));
  const auto json = replay(R"({"data":{"observations":[)"
                           R"({"clientMac":"m1","seenEpoch":1,"location":{"x":1,"y":1,"unc":1e308}},)"
                           R"({"clientMac":"m2","seenEpoch":1,"location":{"x":1,"y":1,"unc":2}}]}})" "\n",
                           StationFrame{}, *map);
  EXPECT_EQ(json.accounting.used, 1u);
  EXPECT_EQ(json.accounting.rejected, (Counts{{"accuracy_out_of_range", 1}}));
}

// Issue 16 item 9: JSON Lines whose first two lines were broken were read as one pretty document,
// and every good line after them was lost in one malformed record.
TEST(ReadRecording, JsonLinesWhoseFirstTwoLinesAreBrokenKeepTheirGoodLines) {
  const auto map = open_map(10, 10);
  auto post = [](const std::string& mac, int epoch) {
    return R"({"data":{"observations":[{"clientMac":")" + mac + R"(","seenEpoch":)" + std::to_string(epoch) +
           R"(,"location":{"x":1.5,"y":1.5,"unc":3}}]}})";
  };
  const auto r = replay(R"({"data":{"observations":[{"clientMac":"m0","seenEp)" "\n"
                        "{\"data\": garbage\n" +
                            post("m1", 1) + "\n" + post("m2", 2) + "\n" + post("m3", 3) + "\n",
                        StationFrame{}, *map);
  EXPECT_EQ(r.accounting.read, 5u);
  EXPECT_EQ(r.accounting.used, 3u);
  EXPECT_EQ(r.accounting.rejected, (Counts{{"malformed", 2}}));
}

// Issue 16 item 9: one invalid byte in a single (pretty) document lost the whole recording. The
// document is read as a stream: the observations before the bad byte are used, the rest is one
// malformed record.
TEST(ReadRecording, APrettyDocumentWithAnInvalidByteKeepsTheObservationsBeforeIt) {
  const auto map = open_map(10, 10);
  auto obs = [](const std::string& mac, int epoch) {
    return "      {\"clientMac\": \"" + mac + "\", \"seenEpoch\": " + std::to_string(epoch) +
           ", \"location\": {\"x\": 1.5, \"y\": 1.5, \"unc\": 3}}";
  };
  const auto r = replay("{\n  \"data\": {\n    \"observations\": [\n" + obs("m1", 1) + ",\n" + obs("m2", 2) + ",\n" +
                            obs("m\xff", 3) + ",\n" + obs("m4", 4) + "\n    ]\n  }\n}\n",
                        StationFrame{}, *map);
  EXPECT_EQ(r.accounting.used, 2u);
  EXPECT_EQ(r.accounting.read, 3u);
  EXPECT_EQ(r.accounting.rejected, (Counts{{"malformed", 1}}));
}

// Issue 16 item 12: every rejected record is reported with its line, the field and the allowed
// range or form, and never with the input's text (which could hold a device id).
TEST(ReadRecording, EveryRejectionNamesItsLineAndField) {
  const auto map = drawn_map({".....",
                              ".....",
                              "..#..",
                              ".....",
                              "....."});
  std::vector<RecordError> errors;
  ReadOptions options;
  options.on_reject = [&](const RecordError& e) { errors.push_back(e); };
  auto read = [&](const std::string& text) {
    errors.clear();
    std::istringstream in(text);
    return read_recording(in, StationFrame{}, *map, kSalt, [](const Position&) {}, options);
  };
  const Accounting a = read("timestamp,id,x,y,accuracy\n"
                            "10,aa:01,0.5,0.5,3\n"      // 2: used
                            "\n"                         // 3: blank
                            "11,aa:02,0.5,0.5,1e308\n"  // 4
                            "12,aa:03,abc,0.5,3\n"      // 5
                            "1e18,aa:04,0.5,0.5,3\n"    // 6
                            "13,aa:05,2.5,2.5,3\n"      // 7
                            "14,aa:06,0.5\n");          // 8
  EXPECT_EQ(a.read, 6u);
  ASSERT_EQ(errors.size(), 5u);
  EXPECT_EQ(describe(errors[0], "day.csv"), "day.csv:4: accuracy 1e+308 m is out of range: 0 to 1000 (accuracy_out_of_range)");
  EXPECT_EQ(describe(errors[1], "day.csv"), "day.csv:5: x is not a number (metres) (malformed)");
  EXPECT_EQ(describe(errors[2], "day.csv"),
            "day.csv:6: timestamp 1e+18 s is out of range: 0 to 4102444800 (1970 to 2100 in Unix seconds) (time_out_of_range)");
  EXPECT_EQ(describe(errors[3]), "line 7: position x 2.5, y 2.5 (m, WiFi frame) is on an obstacle (row 2, column 2) (in_obstacle)");
  EXPECT_EQ(describe(errors[4]), "line 8: 3 field(s) where the header has 5 (malformed)");

  // A header missing a column says which; the line is not echoed.
  read("timestamp,id,x,y\n1,aa:07,1,1\n");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(describe(errors[0], "h.csv"), "h.csv:1: the CSV header has no column 'accuracy' (it needs timestamp, id, x, y "
                                          "and accuracy, in any order) (unknown_format)");
  read("10,aa:08,0.5,0.5,3\n");  // no header at all: the first record, with its id, is not repeated
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].reason, Reject::unknown_format);
  EXPECT_EQ(errors[0].message.find("aa:08"), std::string::npos) << errors[0].message;

  // JSON: the line of the observation, the field, and for broken JSON the column, without the input.
  read(R"({"data":{"observations":[{"clientMac":"aa:09","seenEpoch":1,"location":{"x":1,"y":1}}]}})" "\n"
       R"({"data":{"observations":[{"clientMac":"aa:10","seenEpoch":"x"}]}})" "\n"
       R"({"data":{"observations":[{"clientMac":"aa:11",)" "\n");
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_EQ(describe(errors[0]), "line 1: location: no uncertainty (unc or variance) (no_location)");
  EXPECT_EQ(describe(errors[1]), "line 2: no location, locations or latestRecord (no_location)");
  EXPECT_EQ(errors[2].line, 3u);
  EXPECT_EQ(errors[2].reason, Reject::malformed);
  EXPECT_EQ(errors[2].message, "column 47: not valid JSON: unexpected end of input");
  read("{\n \"data\": {\"observations\": [\n  {\"clientMac\": \"aa:\xff\", \"seenEpoch\": 1}\n ]}\n}\n");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].line, 3u);
  EXPECT_NE(errors[0].message.find("ill-formed UTF-8"), std::string::npos) << errors[0].message;
  for (const RecordError& e : errors) EXPECT_EQ(e.message.find("aa:"), std::string::npos) << e.message;
}

// Issue 16 item 7: a stop request ends the reading at the next line (or block of a document),
// instead of reading a large file to its end.
TEST(ReadRecording, AStopRequestEndsTheReadingThere) {
  const auto map = open_map(5, 5);
  std::string csv = "timestamp,id,x,y,accuracy\n";
  for (int i = 0; i < 1000; ++i) csv += std::to_string(10 + i) + ",id-" + std::to_string(i) + ",1.5,1.5,3\n";
  std::uint64_t seen = 0;
  ReadOptions options;
  options.stop = [&] { return seen >= 3; };
  std::istringstream in(csv);
  const Accounting a = read_recording(in, StationFrame{}, *map, kSalt, [&](const Position&) { ++seen; }, options);
  EXPECT_TRUE(a.stopped);
  EXPECT_EQ(a.read, 3u);
  EXPECT_EQ(a.used, 3u);
  // A document: the reading ends at the next block of 64 KiB, with what was read accounted for.
  std::string doc = "{\n\"data\": {\"observations\": [\n";
  for (int i = 0; i < 20000; ++i) {
    doc += (i ? ",\n" : "") + std::string(R"({"clientMac": "m)") + std::to_string(i) + R"(", "seenEpoch": )" +
           std::to_string(10 + i) + R"(, "location": {"x": 1.5, "y": 1.5, "unc": 3}})";
  }
  doc += "\n]}\n}\n";
  seen = 0;
  std::istringstream din(doc);
  const Accounting d = read_recording(din, StationFrame{}, *map, kSalt, [&](const Position&) { ++seen; }, options);
  EXPECT_TRUE(d.stopped);
  EXPECT_GE(d.read, 3u);
  EXPECT_LT(d.read, 20000u);
  EXPECT_EQ(d.read, d.used + d.rejected_total());
  EXPECT_EQ(d.rejected_total(), 0u);
}

TEST(ReadRecording, EveryReasonHasAStableName) {
  std::set<std::string> names;
  for (const Reject reason : kAllRejects) names.insert(name_of(reason));
  EXPECT_EQ(names, (std::set<std::string>{"malformed", "not_a_number", "outside_station", "in_obstacle", "out_of_order",
                                          "duplicate", "truncated", "unknown_format", "no_location", "time_out_of_range",
                                          "accuracy_out_of_range", "too_large", "not_published"}));
  Accounting a;
  a.reject(Reject::in_obstacle);
  a.reject(Reject::in_obstacle);
  a.reject(Reject::no_location);
  EXPECT_EQ(a.rejected, (Counts{{"in_obstacle", 2}, {"no_location", 1}}));
  EXPECT_EQ(a.rejected_total(), 3u);
}

// ---------------------------------------------------------------- updates

Position at(double time_s, const std::string& id, double x_m = 1.5) { return {time_s, id, x_m, 1.5, 3.0, {3, 1}}; }

// Issue 16 item 6: a record at 0 before Unix-time records made the updater emit one update per
// 15 s across 54 years (113 million of them); at 1e18 s it never ended.
TEST(UpdateStream, AStretchWithNobodyInTheWindowIsSkippedAfterOneEmptyUpdate) {
  std::vector<std::pair<double, std::size_t>> seen;  // time, people
  UpdateStream stream(15.0, 60.0, 3.0, [&](const Update& u) {
    EXPECT_EQ(u.seq, seen.size() + 1);
    seen.emplace_back(u.time_s, u.people.size());
    return true;
  });
  stream.add(at(0.0, "a"));
  stream.add(at(1.7e9, "b"));
  stream.finish();
  // 0, 15, 30, 45 hold a; at 60 a is out of the window: one empty update, then the periods from 75
  // to 1699999995 are skipped: (1699999995 - 75) / 15 + 1 = 113 333 329 of them.
  EXPECT_EQ(seen, (std::vector<std::pair<double, std::size_t>>{{0, 1}, {15, 1}, {30, 1}, {45, 1}, {60, 0}, {1700000010, 1}}));
  EXPECT_EQ(stream.updates(), 6u);
  EXPECT_EQ(stream.periods_skipped(), 113333329u);
  EXPECT_EQ(stream.skipped_s(), 113333329.0 * 15.0);
  EXPECT_EQ(stream.unpublished(), 0u);
}

TEST(UpdateStream, WithoutAGapEveryPeriodHasItsUpdate) {
  std::vector<double> times;
  UpdateStream stream(15.0, 60.0, 3.0, [&](const Update& u) {
    times.push_back(u.time_s);
    return true;
  });
  for (double t : {100.0, 110.0, 130.0, 131.0, 170.0}) stream.add(at(t, "a"));
  stream.finish();
  EXPECT_EQ(times, (std::vector<double>{100, 115, 130, 145, 160, 175}));
  EXPECT_EQ(stream.periods_skipped(), 0u);
}

// Issue 16 item 7: an update that a stop request keeps from going out leaves what it would have
// carried unpublished, and no update follows.
TEST(UpdateStream, AStopEndsTheUpdatesAndCountsWhatWasNotPublished) {
  UpdateStream stream(15.0, 60.0, 3.0, [&](const Update& u) { return u.seq < 2; });
  for (const char* id : {"a", "b", "c"}) stream.add(at(0.0, id));
  EXPECT_EQ(stream.unpublished(), 3u);
  stream.add(at(20.0, "d"));  // the update at 0 goes out; the one at 15 is refused
  EXPECT_EQ(stream.updates(), 1u);
  EXPECT_TRUE(stream.stopped());
  EXPECT_EQ(stream.unpublished(), 1u);
  stream.add(at(40.0, "e"));
  stream.finish();
  EXPECT_EQ(stream.updates(), 1u);
  EXPECT_EQ(stream.unpublished(), 2u);
}

// ---------------------------------------------------------------- clustering

Position at(double x, double y, double accuracy = 3.0, std::string id = "", double time_s = 0.0) {
  return Position{time_s, std::move(id), x, y, accuracy, {}};
}

TEST(Clusters, TwoGroupsTenMetresApartAndALoner) {
  const std::vector<Position> crowd{
      at(9, 9, 2), at(19, 10), at(11, 9, 3), at(15, 30, 2.5), at(9, 11, 3), at(21, 10), at(11, 11, 4)};
  const auto clusters = cluster_positions(crowd, 3.0);
  ASSERT_EQ(clusters.size(), 3u);
  // The square of side 2 around (10, 10): corners sqrt(2) from the centre, mean accuracy (2+3+3+4)/4 = 3.
  EXPECT_DOUBLE_EQ(clusters[0].x_m, 10.0);
  EXPECT_DOUBLE_EQ(clusters[0].y_m, 10.0);
  EXPECT_EQ(clusters[0].people, 4u);
  EXPECT_NEAR(clusters[0].radius_m, std::sqrt(2.0) + 3.0, 1e-12);
  // The pair around (20, 10): 1 m from the centre + 3.
  EXPECT_DOUBLE_EQ(clusters[1].x_m, 20.0);
  EXPECT_DOUBLE_EQ(clusters[1].y_m, 10.0);
  EXPECT_EQ(clusters[1].people, 2u);
  EXPECT_NEAR(clusters[1].radius_m, 4.0, 1e-12);
  // The loner: its own accuracy.
  EXPECT_DOUBLE_EQ(clusters[2].x_m, 15.0);
  EXPECT_DOUBLE_EQ(clusters[2].y_m, 30.0);
  EXPECT_EQ(clusters[2].people, 1u);
  EXPECT_NEAR(clusters[2].radius_m, 2.5, 1e-12);
}

TEST(Clusters, AChainLinksWithinTheLinkDistanceAndSplitsBelowIt) {
  std::vector<Position> chain;
  for (int i = 0; i < 10; ++i) chain.push_back(at(2.5 * i, 0.0, 1.0));  // 0, 2.5, ..., 22.5
  const auto linked = cluster_positions(chain, 3.0);
  ASSERT_EQ(linked.size(), 1u);
  EXPECT_EQ(linked[0].people, 10u);
  EXPECT_DOUBLE_EQ(linked[0].x_m, 11.25);
  EXPECT_NEAR(linked[0].radius_m, 11.25 + 1.0, 1e-12);
  EXPECT_EQ(cluster_positions(chain, 2.5).size(), 1u);  // "within" includes exactly link_m
  const auto split = cluster_positions(chain, 2.0);
  ASSERT_EQ(split.size(), 10u);
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(split[static_cast<std::size_t>(i)].x_m, 2.5 * i);  // ordered by x along a row
    EXPECT_EQ(split[static_cast<std::size_t>(i)].people, 1u);
  }
  // The same chain on a diagonal (steps of 2.5 m at 45 degrees) links the same way.
  std::vector<Position> diagonal;
  for (int i = 0; i < 10; ++i) diagonal.push_back(at(2.5 * i / std::sqrt(2.0), 2.5 * i / std::sqrt(2.0)));
  EXPECT_EQ(cluster_positions(diagonal, 3.0).size(), 1u);
  EXPECT_EQ(cluster_positions(diagonal, 2.0).size(), 10u);
}

TEST(Clusters, AgreeWithBruteForceOnALargeCrowd) {
  // A pseudo-random crowd of 3000 over 200 m x 100 m (a fixed LCG, so the test is repeatable).
  std::uint64_t state = 12345;
  auto uniform = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) / static_cast<double>(1ULL << 53);
  };
  std::vector<Position> crowd;
  for (int i = 0; i < 3000; ++i) crowd.push_back(at(-50 + 200 * uniform(), -20 + 100 * uniform()));
  const double link = 3.0;
  // Brute force: connected components by flood fill over all pairs.
  std::vector<int> component(crowd.size(), -1);
  std::multiset<std::uint32_t> expected_sizes;
  for (std::size_t s = 0; s < crowd.size(); ++s) {
    if (component[s] >= 0) continue;
    std::vector<std::size_t> todo{s};
    component[s] = static_cast<int>(s);
    std::uint32_t size = 0;
    while (!todo.empty()) {
      const auto i = todo.back();
      todo.pop_back();
      ++size;
      for (std::size_t j = 0; j < crowd.size(); ++j) {
        if (component[j] >= 0) continue;
        const double dx = crowd[i].x_m - crowd[j].x_m, dy = crowd[i].y_m - crowd[j].y_m;
        if (dx * dx + dy * dy <= link * link) {
          component[j] = static_cast<int>(s);
          todo.push_back(j);
        }
      }
    }
    expected_sizes.insert(size);
  }
  const auto clusters = cluster_positions(crowd, link);
  std::multiset<std::uint32_t> sizes;
  for (const auto& c : clusters) sizes.insert(c.people);
  EXPECT_EQ(sizes, expected_sizes);
  EXPECT_GT(expected_sizes.size(), 100u);  // neither all one group nor all loners
  EXPECT_LT(expected_sizes.size(), 2900u);
  for (std::size_t k = 1; k < clusters.size(); ++k) {
    EXPECT_TRUE(clusters[k - 1].y_m < clusters[k].y_m ||
                (clusters[k - 1].y_m == clusters[k].y_m && clusters[k - 1].x_m <= clusters[k].x_m));
  }
}

TEST(Clusters, RefuseALinkDistanceThatIsNotPositive) {
  EXPECT_THROW(cluster_positions({at(0, 0)}, 0.0), std::invalid_argument);
  EXPECT_THROW(cluster_positions({at(0, 0)}, NAN), std::invalid_argument);
  EXPECT_TRUE(cluster_positions({}, 3.0).empty());
  EXPECT_EQ(cluster_positions({at(NAN, 0), at(1, 1)}, 3.0).size(), 1u);  // a non-finite position is left out
}

TEST(LatestPerPerson, PicksEachIdsMostRecentPositionInTheWindow) {
  const std::vector<Position> seen{
      at(1, 0, 3, "a", 5.0),   // a: exactly now - window, outside (the window is open there)
      at(2, 0, 3, "a", 8.0),   // a: latest in (5, 10]
      at(3, 0, 3, "b", 9.0),   // b: latest
      at(4, 0, 3, "a", 12.0),  // a: after now
      at(5, 0, 3, "b", 3.0),   // b: older
      at(6, 0, 3, "c", 1.0),   // c: before the window
      at(9, 0, 3, "e", 5.0),   // e: only at exactly now - window, so not in it
      at(7, 0, 3, "d", 10.0),  // d: exactly now, inside; ...
      at(8, 0, 3, "d", 10.0),  // ... and at the same time again: the later one wins
  };
  const auto latest = latest_per_person(seen, 5.0, 10.0);
  ASSERT_EQ(latest.size(), 3u);
  EXPECT_EQ(latest[0].anon_id, "a");
  EXPECT_EQ(latest[0].x_m, 2.0);
  EXPECT_EQ(latest[1].anon_id, "b");
  EXPECT_EQ(latest[1].x_m, 3.0);
  EXPECT_EQ(latest[2].anon_id, "d");
  EXPECT_EQ(latest[2].x_m, 8.0);
  EXPECT_TRUE(latest_per_person(seen, 5.0, 0.0).empty());
}

}  // namespace
}  // namespace railsan::wifi
