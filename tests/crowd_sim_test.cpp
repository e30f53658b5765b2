// tools/wifi/crowd_sim: the timetable file, the station file's `timetable:`, the choice of a
// departing passenger's train, arrivals at their time and gate, and the fixed headway's sample.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include "crowd_sim.h"
#include "mapio/map_loader.h"
#include "scratch_dir.h"
#include "sim_test_support.h"
#include "wifi/wifi.h"

namespace railsan::wifi {
namespace {

namespace fs = std::filesystem;

constexpr double kHour_s = 3600.0;
constexpr double kDay_s = 86400.0;

std::vector<TrainEvent> parse(const std::string& text, int gates = 3) {
  std::istringstream in(text);
  return load_timetable(in, "t.csv", gates);
}

std::string error_of(const std::string& text, int gates = 3) {
  try {
    parse(text, gates);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

// ---------------------------------------------------------------- the file

TEST(LoadTimetable, ReadsCommentsBlankLinesAnyColumnOrderAndSortsByTime) {
  const auto trains = parse("# a comment before the header\n"
                            "\n"
                            "Passengers, EVENT ,kind,Time,platform\r\n"
                            "300,departure,x,08:15,2\n"
                            "  # a comment between trains\n"
                            "120,arrival,y,07:05:30,1\r\n"
                            "\n"
                            "40,Arrival,z,7:00,3\n");
  ASSERT_EQ(trains.size(), 3u);
  EXPECT_EQ(trains[0].time_s, 7 * kHour_s);  // 7:00
  EXPECT_EQ(trains[0].gate, 2);              // platform 3 is the third gate
  EXPECT_TRUE(trains[0].arrival);
  EXPECT_EQ(trains[0].passengers, 40);
  EXPECT_EQ(trains[1].time_s, 7 * kHour_s + 5 * 60 + 30);  // 07:05:30
  EXPECT_EQ(trains[1].gate, 0);
  EXPECT_TRUE(trains[1].arrival);
  EXPECT_EQ(trains[1].passengers, 120);
  EXPECT_EQ(trains[2].time_s, 8 * kHour_s + 15 * 60);  // 08:15
  EXPECT_EQ(trains[2].gate, 1);
  EXPECT_FALSE(trains[2].arrival);
  EXPECT_EQ(trains[2].passengers, 300);
}

TEST(LoadTimetable, TheDayRunsFromMidnightTo235959AndTiesKeepTheFileOrder) {
  const auto trains = parse("time,platform,event,passengers\n"
                            "23:59:59,1,departure,5\n"
                            "00:00,2,arrival,6\n"
                            "12:00,3,departure,7\n"
                            "12:00:00,1,arrival,8\n");
  ASSERT_EQ(trains.size(), 4u);
  EXPECT_EQ(trains[0].time_s, 0.0);
  EXPECT_EQ(trains[1].passengers, 7);  // 12:00 and 12:00:00 tie: file order
  EXPECT_EQ(trains[2].passengers, 8);
  EXPECT_EQ(trains[3].time_s, kDay_s - 1.0);
}

TEST(LoadTimetable, EveryBadLineNamesTheFileLineFieldAndValue) {
  const std::string head = "time,platform,event,passengers\n# line 2 is a comment\n";
  struct Case {
    std::string line;                 // line 3
    std::vector<std::string> needles;  // all must be in the message
  };
  const std::vector<Case> cases{
      {"08:00,1,arrival", {"t.csv:3:", "3 field", "header has 4"}},
      {"08:00,1,arrival,5,extra", {"t.csv:3:", "5 field"}},
      {"24:00,1,arrival,5", {"t.csv:3:", "time '24:00'"}},
      {"08:60,1,arrival,5", {"t.csv:3:", "time '08:60'"}},
      {"08:00:60,1,arrival,5", {"t.csv:3:", "time '08:00:60'"}},
      {"08:00:5,1,arrival,5", {"t.csv:3:", "time '08:00:5'"}},
      {"0800,1,arrival,5", {"t.csv:3:", "time '0800'"}},
      {"8h00,1,arrival,5", {"t.csv:3:", "time '8h00'"}},
      {"-1:00,1,arrival,5", {"t.csv:3:", "time '-1:00'"}},
      {",1,arrival,5", {"t.csv:3:", "time ''"}},
      {"08:00,0,arrival,5", {"t.csv:3:", "platform '0'", "1 to 3"}},
      {"08:00,4,arrival,5", {"t.csv:3:", "platform '4'", "1 to 3"}},
      {"08:00,one,arrival,5", {"t.csv:3:", "platform 'one'"}},
      {"08:00,1,arival,5", {"t.csv:3:", "event 'arival'", "arrival or departure"}},
      {"08:00,1,arrival,0", {"t.csv:3:", "passengers '0'", "positive integer"}},
      {"08:00,1,arrival,-5", {"t.csv:3:", "passengers '-5'"}},
      {"08:00,1,arrival,2.5", {"t.csv:3:", "passengers '2.5'"}},
      {"08:00,1,arrival,99999999999", {"t.csv:3:", "passengers '99999999999'"}},
      {"08:00,1,arrival,", {"t.csv:3:", "passengers ''"}},
  };
  for (const Case& c : cases) {
    const std::string message = error_of(head + c.line + "\n");
    for (const std::string& needle : c.needles) {
      EXPECT_NE(message.find(needle), std::string::npos) << c.line << " -> " << message;
    }
  }
  // A good line before the bad one does not save it, and the count goes on past it.
  const std::string later = error_of(head + "08:00,1,arrival,5\n\n08:01,1,departure,x\n");
  EXPECT_NE(later.find("t.csv:5: passengers 'x'"), std::string::npos) << later;
}

TEST(LoadTimetable, AHeaderWithoutAColumnAnEmptyTimetableAndAMissingFileAreErrors) {
  const std::string no_passengers = error_of("# trains\ntime,platform,event,people\n08:00,1,arrival,5\n");
  EXPECT_NE(no_passengers.find("t.csv:2:"), std::string::npos) << no_passengers;
  EXPECT_NE(no_passengers.find("`passengers`"), std::string::npos) << no_passengers;
  const std::string twice = error_of("time,platform,event,passengers,Time\n08:00,1,arrival,5,09:00\n");
  EXPECT_NE(twice.find("t.csv:1:"), std::string::npos) << twice;
  EXPECT_NE(twice.find("`time` twice"), std::string::npos) << twice;

  const std::string header_only = error_of("# nothing runs today\ntime,platform,event,passengers\n\n# really\n");
  EXPECT_NE(header_only.find("t.csv: no trains"), std::string::npos) << header_only;
  const std::string empty = error_of("# only comments\n\n");
  EXPECT_NE(empty.find("t.csv: no header"), std::string::npos) << empty;

  test::ScratchDir dir("crowd");
  const std::string missing = (dir / "missing.csv").string();
  try {
    load_timetable(missing, 3);
    ADD_FAILURE() << "a missing timetable loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing + ": cannot open"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "good.csv") << "time,platform,event,passengers\n08:00,2,departure,5\n";
  const auto trains = load_timetable((dir / "good.csv").string(), 3);
  ASSERT_EQ(trains.size(), 1u);
  EXPECT_EQ(trains[0].gate, 1);
}

TEST(TimetablePathOf, IsTheStationFilesKeyResolvedAgainstItsFolder) {
  test::ScratchDir dir("crowd");
  auto station = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  EXPECT_EQ(fs::path(timetable_path_of(station("rel.yaml", "wifi: {}\ntimetable: sub/trains.csv\n"))),
            dir.path() / "sub" / "trains.csv");
  EXPECT_EQ(timetable_path_of(station("abs.yaml", "timetable: /elsewhere/trains.csv\n")), "/elsewhere/trains.csv");
  EXPECT_EQ(timetable_path_of(station("none.yaml", "wifi:\n  origin_x_m: 1\nplaces: []\n")), "");
  EXPECT_EQ(timetable_path_of(station("null.yaml", "timetable:\n")), "");
  try {
    timetable_path_of(station("list.yaml", "timetable: [a.csv, b.csv]\n"));
    ADD_FAILURE() << "a list was taken for a file name";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("list.yaml: timetable"), std::string::npos) << e.what();
  }
}

// The shipped station: the key does not disturb the WiFi frame, and the timetable fits the gates
// and follows the rule its header gives.
TEST(ShippedTimetable, LoadsAgainstTerminiAndFollowsItsHeaderRule) {
  const fs::path dir = fs::path(RAILSAN_SOURCE_DATA_DIR) / "maps" / "termini";
  const std::string station = (dir / "wifi.yaml").string();
  const sim::StationMap map = mapio::load_station_map((dir / "termini.yaml").string());
  const StationFrame frame = load_station_frame(station);
  EXPECT_EQ(frame.ref_lat_deg, 41.9009);
  const std::vector<Place> places = load_places(station, map);
  int gates = 0;
  for (const Place& p : places) gates += p.kind == "gate";
  ASSERT_EQ(gates, 21);

  const std::string path = timetable_path_of(station);
  EXPECT_EQ(fs::path(path), dir / "timetable.csv");
  const std::vector<TrainEvent> trains = load_timetable(path, gates);
  ASSERT_GT(trains.size(), 100u);
  EXPECT_LT(trains.size(), 600u);
  std::set<int> platforms;
  double last_peak_departure_s = 7 * kHour_s;
  for (const TrainEvent& t : trains) {
    platforms.insert(t.gate);
    EXPECT_FALSE(t.time_s >= 1 * kHour_s && t.time_s < 4.5 * kHour_s) << "a train at night, " << t.time_s << " s";
    EXPECT_GE(t.passengers, 100);
    EXPECT_LE(t.passengers, 700);
    if (!t.arrival && t.time_s >= 7 * kHour_s && t.time_s < 9 * kHour_s) {
      EXPECT_LE(t.time_s - last_peak_departure_s, 5 * 60.0) << "a gap in the morning peak before " << t.time_s << " s";
      last_peak_departure_s = t.time_s;
    }
  }
  EXPECT_EQ(platforms.size(), 21u);
}

// ---------------------------------------------------------------- a departing passenger's train

TrainEvent departure(double time_s, int gate, int passengers = 100) { return {time_s, gate, false, passengers}; }
TrainEvent arrival(double time_s, int gate, int passengers) { return {time_s, gate, true, passengers}; }

TEST(DepartureChoices, AreTheDeparturesTenToFortyMinutesAheadBothEndsIncluded) {
  const double eight = 8 * kHour_s;
  const std::vector<TrainEvent> trains{departure(eight + 9 * 60 + 59, 0), departure(eight + 10 * 60, 1),
                                       arrival(eight + 20 * 60, 2, 50),   departure(eight + 25 * 60, 2),
                                       departure(eight + 40 * 60, 0),     departure(eight + 40 * 60 + 1, 1)};
  EXPECT_EQ(departure_choices(trains, eight), (std::vector<std::size_t>{1, 3, 4}));
  // The same timetable the next day.
  EXPECT_EQ(departure_choices(trains, eight + kDay_s), (std::vector<std::size_t>{1, 3, 4}));
}

TEST(DepartureChoices, WithNoneInTheWindowAreTheFirstAtLeastTenMinutesAheadWrapping) {
  const double eight = 8 * kHour_s;
  const std::vector<TrainEvent> later{departure(eight - 5 * 60, 0), departure(eight + 3 * kHour_s, 1),
                                      departure(eight + 3 * kHour_s, 2), departure(eight + 4 * kHour_s, 0)};
  EXPECT_EQ(departure_choices(later, eight), (std::vector<std::size_t>{1, 2}));  // both at 11:00
  // Only a train that left five minutes ago: tomorrow's.
  const std::vector<TrainEvent> gone{departure(eight - 5 * 60, 0), arrival(eight + 15 * 60, 1, 10)};
  EXPECT_EQ(departure_choices(gone, eight), (std::vector<std::size_t>{0}));
  // A train five minutes ahead is too soon; the one after it, at 10:00, is taken.
  const std::vector<TrainEvent> soon{departure(eight + 5 * 60, 0), departure(eight + 2 * kHour_s, 1)};
  EXPECT_EQ(departure_choices(soon, eight), (std::vector<std::size_t>{1}));
  EXPECT_TRUE(departure_choices({arrival(eight, 0, 10)}, eight).empty());
}

TEST(DepartureChoices, TheWindowWrapsPastMidnight) {
  const std::vector<TrainEvent> trains{departure(15 * 60, 0), departure(23 * kHour_s, 1)};  // 00:15 and 23:00
  EXPECT_EQ(departure_choices(trains, 23 * kHour_s + 50 * 60), (std::vector<std::size_t>{0}));  // 00:00-00:30
  EXPECT_EQ(departure_choices(trains, 23 * kHour_s + 40 * 60), (std::vector<std::size_t>{0}));  // 23:50-00:20
  EXPECT_EQ(departure_choices(trains, 22 * kHour_s + 30 * 60), (std::vector<std::size_t>{1}));  // 22:40-23:10
  // 00:30 after midnight: none until 00:55; the first is 23:00.
  EXPECT_EQ(departure_choices(trains, kDay_s + 30 * 60), (std::vector<std::size_t>{1}));
}

// ---------------------------------------------------------------- the simulated crowd

// A 7 x 61 open hall: one entrance at the bottom middle, platform 1 top left, platform 2 top right.
constexpr sim::Cell kEntrance{6, 30}, kGate1{0, 2}, kGate2{0, 58};
std::vector<Place> hall_places() { return {{"entrance", kEntrance, 1.0}, {"gate", kGate1, 1.0}, {"gate", kGate2, 1.0}}; }

double distance_m(const Sighting& s, sim::Cell c) {  // to the cell's centre; the hall is 7 rows high
  return std::hypot(s.x_m - (c.col + 0.5), s.y_m - (6 - c.row + 0.5));
}

CrowdProfile quiet_profile() {  // nobody but the trains' passengers; seen every second, exactly
  CrowdProfile p;
  p.visitors_per_hour.fill(0.0);
  p.sighting_every_s = 1.0;
  p.error_sd_m = 0.0;
  return p;
}

TEST(CrowdWithTimetable, AnArrivalSpawnsItsPassengersAtItsGateAtItsTime) {
  CrowdSimulator crowd(test::open_map(7, 61), hall_places(), quiet_profile(), 7);
  crowd.set_timetable({arrival(8 * kHour_s, 1, 40), departure(8 * kHour_s + 30, 0)});
  crowd.start_at(8 * kHour_s - 10);
  std::vector<Sighting> seen;
  auto record = [&](const Sighting& s) { seen.push_back(s); };
  crowd.run_until(8 * kHour_s - 1, record);
  EXPECT_EQ(crowd.people(), 0u);
  crowd.run_until(8 * kHour_s, record);
  EXPECT_EQ(crowd.people(), 40u);  // at scale 1, exactly the timetable's 40
  crowd.run_until(8 * kHour_s + 1, record);
  // Seen within a second of alighting, at most two steps (1.3 cells a second) from platform 2's gate.
  std::set<std::string> devices;
  for (const Sighting& s : seen) {
    EXPECT_GE(s.time_s, 8 * kHour_s);
    EXPECT_LE(distance_m(s, kGate2), 2.0 * std::sqrt(2.0) + 1e-9) << s.x_m << ", " << s.y_m;
    devices.insert(s.device);
  }
  EXPECT_EQ(devices.size(), 40u);
  // Out through the entrance (28 steps away) within a minute; the departure at 8:00:30 adds nobody.
  crowd.run_until(8 * kHour_s + 60, record);
  EXPECT_EQ(crowd.people(), 0u);
  EXPECT_LE(distance_m(seen.back(), kEntrance), 3.0 * std::sqrt(2.0) + 1e-9);  // seen at most 3 steps before
}

TEST(CrowdWithTimetable, ArrivingPassengersAreScaledAndRoundedStochastically) {
  auto alighting = [](double scale, int passengers, std::uint64_t seed) {
    CrowdProfile p = quiet_profile();
    p.scale = scale;
    CrowdSimulator crowd(test::open_map(7, 61), hall_places(), p, seed);
    crowd.set_timetable({arrival(100, 0, passengers)});
    crowd.start_at(95);
    crowd.run_until(100, [](const Sighting&) {});
    return crowd.people();
  };
  EXPECT_EQ(alighting(0.5, 40, 1), 20u);
  // 10 x 0.25 = 2.5: 2 or 3, each half the time. 3 in 200 runs is Binomial(200, 0.5): 100 +- 7.
  int threes = 0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    const std::size_t n = alighting(0.25, 10, seed);
    ASSERT_TRUE(n == 2 || n == 3) << n;
    threes += n == 3;
  }
  EXPECT_GE(threes, 70);
  EXPECT_LE(threes, 130);
}

TEST(CrowdWithTimetable, TheTimetableRepeatsDailyAndArrivalsBeforeTheStartAreNotReplayed) {
  CrowdProfile p = quiet_profile();
  p.walk_cells_per_s = 0.0;  // everyone stays where they alighted, to be counted
  p.sighting_every_s = 600.0;
  CrowdSimulator crowd(test::open_map(7, 61), hall_places(), p, 3);
  crowd.set_timetable({arrival(30, 1, 7), arrival(kDay_s - 30, 0, 5)});  // 00:00:30 and 23:59:30
  auto ignore = [](const Sighting&) {};
  crowd.start_at(kDay_s - 60);  // 23:59:00
  crowd.run_until(kDay_s - 31, ignore);
  EXPECT_EQ(crowd.people(), 0u);
  crowd.run_until(kDay_s - 30, ignore);
  EXPECT_EQ(crowd.people(), 5u);
  crowd.run_until(kDay_s + 29, ignore);
  EXPECT_EQ(crowd.people(), 5u);
  crowd.run_until(kDay_s + 30, ignore);  // 00:00:30 on the next day
  EXPECT_EQ(crowd.people(), 12u);
  crowd.run_until(2 * kDay_s + 30, ignore);  // and both again a day later
  EXPECT_EQ(crowd.people(), 24u);

  CrowdSimulator late(test::open_map(7, 61), hall_places(), p, 3);
  late.set_timetable({arrival(30, 1, 7)});
  late.start_at(31);  // just after the train
  late.run_until(kDay_s + 29, ignore);
  EXPECT_EQ(late.people(), 0u);
  late.run_until(kDay_s + 30, ignore);
  EXPECT_EQ(late.people(), 7u);
}

TEST(CrowdWithTimetable, DepartingPassengersWalkToTheGateOfATrainInTheWindow) {
  // One visitor a second from 7:00; the 7:20 train leaves from platform 2, the 8:00 one (outside
  // every window until 7:20) from platform 1. From the entrance, halfway between the two, everyone
  // should walk right.
  auto crowd_towards = [](int gate_in_window) {
    CrowdProfile p = quiet_profile();
    p.visitors_per_hour[7] = 3600.0;
    p.sighting_every_s = 2.0;
    CrowdSimulator crowd(test::open_map(7, 61), hall_places(), p, 11);
    crowd.set_timetable(
        {departure(7 * kHour_s + 20 * 60, gate_in_window, 300), departure(8 * kHour_s, 1 - gate_in_window, 700)});
    crowd.start_at(7 * kHour_s);
    std::map<std::string, std::vector<Sighting>> by_device;
    crowd.run_until(7 * kHour_s + 300, [&](const Sighting& s) { by_device[s.device].push_back(s); });
    return by_device;
  };
  for (const int gate : {1, 0}) {
    const sim::Cell toward = gate == 1 ? kGate2 : kGate1, away = gate == 1 ? kGate1 : kGate2;
    const auto by_device = crowd_towards(gate);
    ASSERT_GT(by_device.size(), 250u);  // about 300 visitors in 5 minutes
    int reached = 0;
    for (const auto& [device, seen] : by_device) {
      for (const Sighting& s : seen) ASSERT_LE(distance_m(s, toward), distance_m(s, away)) << device << " at " << s.time_s;
      if (seen.size() >= 2) {
        EXPECT_LT(distance_m(seen.back(), toward), distance_m(seen.front(), toward)) << device;
      }
      reached += distance_m(seen.back(), toward) < 5.0;  // last seen within 3 steps of it
    }
    EXPECT_GT(reached, 200) << "most should have reached the gate (22 s away) and left";
  }
}

TEST(CrowdWithTimetable, TrainsInTheWindowAreChosenInProportionToTheirPassengers) {
  CrowdProfile p = quiet_profile();
  p.visitors_per_hour[7] = 3600.0;
  CrowdSimulator crowd(test::open_map(7, 61), hall_places(), p, 5);
  // Both in every window from 7:00 to 7:05: a quarter should go left, three quarters right.
  crowd.set_timetable({departure(7 * kHour_s + 20 * 60, 0, 100), departure(7 * kHour_s + 25 * 60, 1, 300)});
  crowd.start_at(7 * kHour_s);
  std::map<std::string, double> last_x;
  crowd.run_until(7 * kHour_s + 300, [&](const Sighting& s) { last_x[s.device] = s.x_m; });
  int left = 0, right = 0;
  for (const auto& [device, x] : last_x) {
    left += x < kEntrance.col + 0.5;
    right += x > kEntrance.col + 0.5;  // not yet off the entrance: neither
  }
  ASSERT_GT(left + right, 250);
  // Binomial(~300, 0.75): 225 +- 7.5 right.
  const double share = static_cast<double>(right) / (left + right);
  EXPECT_GT(share, 0.65);
  EXPECT_LT(share, 0.85);
}

TEST(CrowdWithTimetable, ATrainAtAGateTheStationLacksIsRefused) {
  CrowdSimulator crowd(test::open_map(7, 61), hall_places(), quiet_profile(), 1);
  EXPECT_THROW(crowd.set_timetable({arrival(100, 2, 10)}), std::invalid_argument);
  EXPECT_THROW(crowd.set_timetable({departure(100, -1)}), std::invalid_argument);
}

// Without a timetable the crowd is the fixed headway it always was: `railsan-wifi generate --from-h
// 8 --to-h 8.0834 --scale 0.2 --seed 1 --timetable none`, step by step, is the shipped sample: the
// same rows, times and devices exactly, and the same positions and accuracies to 1e-12 (relative).
// Not byte for byte: the compiler may fuse a multiply and an add (FMA) or not, and the -O3
// x86-64-v3 build that wrote the sample fuses differently from -O1 or an x86-64 build, which
// move the last bit or two of some doubles (2.96e-16 relative at most, over 211 of 5670 fields).
TEST(CrowdWithoutTimetable, StillMakesTheShippedSample) {
  const fs::path dir = fs::path(RAILSAN_SOURCE_DATA_DIR) / "maps" / "termini";
  const auto map = std::make_shared<const sim::StationMap>(mapio::load_station_map((dir / "termini.yaml").string()));
  CrowdProfile profile;
  profile.scale = 0.2;
  CrowdSimulator crowd(map, load_places((dir / "wifi.yaml").string(), *map), profile, 1);
  const double from_s = 8.0 * kHour_s, to_s = 8.0834 * kHour_s;
  crowd.start_at(from_s - 1800.0);  // main.cpp's half hour of unseen warm-up
  crowd.run_until(from_s, [](const Sighting&) {});
  std::ostringstream csv;
  write_csv_header(csv);
  crowd.run_until(to_s, [&](const Sighting& s) { write_csv_record(csv, s.time_s, s.device, s.x_m, s.y_m, s.accuracy_m); });
  const auto expected = test::split_lines(test::read_file(dir / "wifi-sample.csv"));
  const auto made = test::split_lines(csv.str());
  ASSERT_GT(expected.size(), 1000u);
  ASSERT_EQ(made.size(), expected.size());
  int differing = 0;
  for (std::size_t i = 0; i < made.size(); ++i) {
    const auto m = test::split_csv(made[i]), e = test::split_csv(expected[i]);
    bool same = m.size() == e.size() && m.size() == 5 && (i == 0 ? m == e : m[0] == e[0] && m[1] == e[1]);
    for (std::size_t k = 2; same && i > 0 && k < m.size(); ++k) {
      const double a = std::stod(m[k]), b = std::stod(e[k]);
      same = std::abs(a - b) <= 1e-12 * std::max(1.0, std::abs(b));
    }
    if (!same && ++differing <= 5) ADD_FAILURE() << "line " << i + 1 << ": made " << made[i] << "\nshipped " << expected[i];
  }
  EXPECT_EQ(differing, 0) << "lines that differ from the shipped sample";
}

}  // namespace
}  // namespace railsan::wifi
