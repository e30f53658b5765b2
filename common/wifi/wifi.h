#pragma once
// WiFi positions of passengers (issue 6): reading recordings, anonymising client ids, mapping the
// positions onto the station grid, and grouping them into clusters. railsan-wifi is built from
// it; like common/sim it holds no process state, no threads and no logging, so every rule here is
// testable on hand-made input.
//
// Privacy: a raw client id (a MAC address in Meraki data) is turned into a keyed hash inside the
// function that parses it. Nothing this library returns, stores or throws contains a raw id: not a
// Position, not the Accounting, not an exception message.
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sim/station_map.h"

namespace railsan::wifi {

// A passenger position after anonymisation and mapping: never holds a raw identifier.
// x_m / y_m are in the ROS map frame of the StationMap (after the StationFrame transform), so that
// clusters of Positions are in map metres without knowing the WiFi system's frame.
struct Position {
  double time_s = 0.0;      // as in the recording: Unix seconds for Meraki JSON, the file's seconds for CSV
  std::string anon_id;      // anonymize(raw id, salt)
  double x_m = 0.0;         // map frame
  double y_m = 0.0;
  double accuracy_m = 0.0;  // the positioning system's uncertainty (Meraki `unc`), >= 0
  sim::Cell cell;           // the free map cell under (x_m, y_m)
};

// Keyed hash of a client id: HMAC-SHA256(salt, raw) as the first 16 bytes in lowercase hex (32
// chars). A keyed hash, not a plain one: the space of MAC addresses is small enough to hash
// exhaustively, so without a secret salt a plain hash could be reversed. Keep the salt secret and
// change it to make yesterday's ids unlinkable to today's.
std::string anonymize(std::string_view raw_id, std::string_view salt);

// Where WiFi coordinates fall on the map. x/y in metres in the WiFi system's frame are rotated by
// rotation_rad (counter-clockwise) about (0,0), then shifted by (origin_x_m, origin_y_m) into the
// ROS map frame of the StationMap. lat/lng are first turned into metres east/north of
// (ref_lat_deg, ref_lng_deg) with an equirectangular approximation (lat_lng_to_metres), then
// treated as x/y. Without a reference (NaN) lat/lng positions cannot be placed.
struct StationFrame {
  double origin_x_m = 0, origin_y_m = 0, rotation_rad = 0;
  double ref_lat_deg = NAN, ref_lng_deg = NAN;
  bool has_geo_reference() const { return std::isfinite(ref_lat_deg) && std::isfinite(ref_lng_deg); }
};

// Loads a station file (YAML). Every key is optional (defaults above); other top-level sections are
// left to their own readers:
//   wifi:
//     origin_x_m: 12.0       # where the WiFi frame's (0,0) is in the map frame
//     origin_y_m: -3.5
//     rotation_rad: 1.5708   # WiFi frame axes rotated counter-clockwise into the map frame
//     ref_lat_deg: 41.9009   # the geographic point that is (0,0) of the WiFi frame; give both or neither
//     ref_lng_deg: 12.5018
// Throws std::runtime_error "<file>: wifi.<key>: <problem>" on a bad value or an unknown key, and
// "<file>: <problem>" when the file cannot be read or is not YAML.
StationFrame load_station_frame(const std::string& path);

// A point in the ROS map frame (metres).
struct MapPoint {
  double x_m = 0.0;
  double y_m = 0.0;
};

// WiFi-frame metres -> map-frame metres (the rotation, then the shift).
MapPoint to_map_frame(const StationFrame& frame, double x_m, double y_m);

// Equirectangular approximation: east = R cos(ref_lat) dlng, north = R dlat, with R = 6 371 008.8 m
// (the mean Earth radius) and angles in radians. Over a station (< 2 km) its error is below a
// centimetre, far under the ~3 m WiFi accuracy. nullopt when the frame has no geographic reference.
struct EastNorth {
  double east_m = 0.0;
  double north_m = 0.0;
};
std::optional<EastNorth> lat_lng_to_metres(const StationFrame& frame, double lat_deg, double lng_deg);

// Map-frame metres -> cell, following ROS map_server: the StationMap's origin is the pose (x, y,
// yaw) of the lower-left corner of the lower-left cell; row 0 is the TOP of the image, so
// row = rows-1 - floor(v/res) and col = floor(u/res), where (u, v) is the point relative to the
// origin, rotated by -yaw. nullopt: outside the map (or not a finite point).
std::optional<sim::Cell> map_point_to_cell(const sim::StationMap& map, MapPoint point);

// WiFi-frame metres -> cell: map_point_to_cell(map, to_map_frame(frame, x_m, y_m)).
std::optional<sim::Cell> to_cell(const StationFrame& frame, const sim::StationMap& map, double x_m, double y_m);

// Why a record was not used. Each has a stable snake_case name (name_of) used as the key of
// Accounting::rejected, in logs and in reports.
enum class Reject {
  malformed,        // not a record of the format: too few/many fields, not a number, no id, bad JSON
  not_a_number,     // a time, coordinate or accuracy that is NaN or infinite
  outside_station,  // the position falls outside the map
  in_obstacle,      // the position falls on an obstacle (or unknown) cell
  out_of_order,     // older than the last used record (beyond kMaxBackstep_s)
  duplicate,        // the same anonymous id at the same timestamp as a used record
  truncated,        // the input ends in the middle of a record
  unknown_format,   // the input is neither CSV nor Meraki-style JSON
  no_location,      // an observation without a usable position (no x/y, no lat/lng or no reference, no uncertainty)
  time_out_of_range,      // a timestamp outside kMinTime_s..kMaxTime_s
  accuracy_out_of_range,  // an accuracy outside 0..kMaxAccuracy_m
  too_large,        // a line, an observation or a JSON token longer than kMaxRecordBytes
  not_published,    // read and accepted, but the replay was stopped before an update carried it
};
inline constexpr std::array kAllRejects{Reject::malformed,         Reject::not_a_number,          Reject::outside_station,
                                        Reject::in_obstacle,       Reject::out_of_order,          Reject::duplicate,
                                        Reject::truncated,         Reject::unknown_format,        Reject::no_location,
                                        Reject::time_out_of_range, Reject::accuracy_out_of_range, Reject::too_large,
                                        Reject::not_published};
const char* name_of(Reject reason);

// The ranges a record's values must fall in. Times are seconds (Unix seconds for JSON; CSV
// timestamps may count from any origin at or after 0): from 1970 to 2100, so that a replay can pace
// and step through them (at 1e18 s adding an update period no longer changes the double).
// Accuracy: a station is under 2 km across; beyond 1 km a position says nothing about where on it.
inline constexpr double kMinTime_s = 0.0;
inline constexpr double kMaxTime_s = 4102444800.0;  // 2100-01-01T00:00:00Z
inline constexpr double kMaxAccuracy_m = 1000.0;
// A line (CSV, JSON Lines), one observation of a JSON document, or a single JSON token longer than
// this is not a record: it is counted too_large without being held in memory. Meraki posts carry
// up to a few thousand observations (~1 MB a post).
inline constexpr std::size_t kMaxRecordBytes = std::size_t{16} << 20;

// What a replay did with its input: read == used + rejected_total(), always.
struct Accounting {
  std::uint64_t read = 0, used = 0;
  std::map<std::string, std::uint64_t> rejected;  // name_of(reason) -> count; reasons never seen are absent
  bool stopped = false;  // the reading ended at a stop request, before the end of the input
  std::uint64_t rejected_total() const;
  void reject(Reject reason);
};

// One rejected record, for the log: where it is and what is wrong with it. The message names the
// field and the allowed range or form ("accuracy 1e+308 m is out of range: 0 to 1000"), never a
// raw device id (nor any text of the input, which could hold one).
struct RecordError {
  std::uint64_t line = 0;  // 1-based line of the input the record ends on
  Reject reason = Reject::malformed;
  std::string message;
};
// "line 12: accuracy 1e+308 m is out of range: 0 to 1000 (accuracy_out_of_range)", prefixed by
// "<source>:" as "<source>:12: ..." when a source is given.
std::string describe(const RecordError& error, std::string_view source = {});

struct ReadOptions {
  std::function<bool()> stop;                          // polled before each line (or block of a document): true ends the reading
  std::function<void(const RecordError&)> on_reject;  // called for every rejected record
};

// One line for logs: "read 12, used 9, rejected 3 (duplicate 1, malformed 2)".
std::string describe(const Accounting& accounting);

// How far back in time a record may be and still be used: 0, so replays see a monotonic clock.
inline constexpr double kMaxBackstep_s = 0.0;

// Reads a recording and calls `on_position` for every record used, in input order. Never throws on
// bad input (only what on_position throws, std::bad_alloc or an OpenSSL failure in anonymize
// escape); every record is either used or counted under one reason. A stream that fails to read
// ends the recording there. Formats, detected from the first non-blank line:
//
// CSV: a header naming the columns timestamp, id, x, y, accuracy in any order (extra columns are
//   ignored; names are case-insensitive), then one record a line: timestamp in seconds (or ISO 8601
//   UTC), an id, x and y in metres in the WiFi frame and the accuracy in metres. No quoting. A file
//   without that header is unknown_format.
//
// JSON (Meraki Scanning API style), as one document (pretty-printed or not), as JSON Lines (one
//   document a line), or as an array of documents. Each element of data.observations is one record:
//   - v2 ("DevicesSeen"): clientMac; location {x, y, lat, lng, unc}, x/y numbers or arrays (the
//     first element; empty arrays mean "no floor-plan position"); time from seenEpoch, else
//     seenTime (ISO 8601 UTC).
//   - v3 ("WiFi"/"BLE"): clientMac; locations[...] {x, y, lat, lng, variance, time}: the entry with
//     the latest time is the record (the others are history the previous posts already gave);
//     without locations, latestRecord {time, lat, lng} (with unc or variance if present).
//     v3's variance is taken as the uncertainty in metres, as Meraki describes it.
//   x/y are preferred over lat/lng; lat/lng need the frame's geographic reference. Numbers given as
//   strings ("41.9") are accepted, as v3 sends some. A position without x/y or lat/lng (or without
//   a reference for lat/lng) or without an uncertainty is no_location. A document without an
//   observations array is one malformed record.
//
// Checks, in this order: the record parses (malformed; truncated when it is the last line and has
// no newline, or a JSON document that the input cuts short), its numbers are finite
// (not_a_number), it has a position (no_location), the position is on the map (outside_station)
// and on a free cell (in_obstacle), it is not older than the last used record (out_of_order), and
// its anonymous id was not already used at that timestamp (duplicate). An empty input reads
// nothing; an input in neither format is read as one record, unknown_format.
Accounting read_recording(std::istream& in, const StationFrame& frame, const sim::StationMap& map,
                          std::string_view salt, const std::function<void(const Position&)>& on_position,
                          const ReadOptions& options = {});

// The CSV format both the reader and the synthetic-recording generator use:
//   timestamp,id,x,y,accuracy
//   36000.250,3f9c...,12.5,4.25,3
// The timestamp has 3 decimals (milliseconds); x, y and accuracy are written in the shortest form
// that reads back to the same double, so a record round-trips exactly. Throws
// std::invalid_argument if the id is empty or holds a comma or a line break (which would break the
// format); the message does not repeat the id.
void write_csv_header(std::ostream& out);
void write_csv_record(std::ostream& out, double time_s, std::string_view anon_id, double x_m, double y_m,
                      double accuracy_m);

// A group of people whose positions are linked, in map-frame metres.
struct Cluster {
  double x_m, y_m;        // mean position of the members
  double radius_m;        // max distance of a member from the centre + the members' mean accuracy
  std::uint32_t people;   // members
};

// Single-linkage grouping: two people are in the same cluster when a chain of people connects them
// in which each step is at most link_m long (connected components of the "within link_m" graph).
// link_m is meant to be about the positioning accuracy (~3 m): people closer than the error cannot
// be told apart anyway. Pass one position a person (latest_per_person). Positions with a non-finite
// x or y are left out. Output ordered by centre y, then x, then size, so it is deterministic. Uses
// a grid of cells smaller than link_m, so a typical crowd (n ~ 20 000) is grouped in about O(n log n).
// Throws std::invalid_argument unless link_m is finite and > 0.
std::vector<Cluster> cluster_positions(const std::vector<Position>& positions, double link_m);

// Each anonymous id's most recent position with time in (now_s - window_s, now_s]; for equal times
// the later one in the input wins. Ordered by anon_id.
std::vector<Position> latest_per_person(const std::vector<Position>& positions, double window_s, double now_s);

}  // namespace railsan::wifi
