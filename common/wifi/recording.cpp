// Reading WiFi recordings (CSV, Meraki-style JSON, JSON Lines) into anonymous, mapped positions.
// Bad input is counted, never fatal: a recording of a whole day must survive a bad line.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <chrono>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <unordered_map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "wifi/wifi.h"

namespace railsan::wifi {

using nlohmann::json;

const char* name_of(Reject reason) {
  switch (reason) {
    case Reject::malformed: return "malformed";
    case Reject::not_a_number: return "not_a_number";
    case Reject::outside_station: return "outside_station";
    case Reject::in_obstacle: return "in_obstacle";
    case Reject::out_of_order: return "out_of_order";
    case Reject::duplicate: return "duplicate";
    case Reject::truncated: return "truncated";
    case Reject::unknown_format: return "unknown_format";
    case Reject::no_location: return "no_location";
  }
  return "unknown_reason";
}

std::uint64_t Accounting::rejected_total() const {
  std::uint64_t total = 0;
  for (const auto& [reason, count] : rejected) total += count;
  return total;
}

void Accounting::reject(Reject reason) { ++rejected[name_of(reason)]; }

std::string describe(const Accounting& a) {
  std::string out = fmt::format("read {}, used {}, rejected {}", a.read, a.used, a.rejected_total());
  if (!a.rejected.empty()) {
    std::string reasons;
    for (const auto& [reason, count] : a.rejected) reasons += fmt::format("{}{} {}", reasons.empty() ? "" : ", ", reason, count);
    out += " (" + reasons + ")";
  }
  return out;
}

void write_csv_header(std::ostream& out) { out << "timestamp,id,x,y,accuracy\n"; }

void write_csv_record(std::ostream& out, double time_s, std::string_view anon_id, double x_m, double y_m,
                      double accuracy_m) {
  if (anon_id.empty()) throw std::invalid_argument("write_csv_record: the id is empty");
  if (anon_id.find_first_of(",\r\n") != std::string_view::npos) {
    throw std::invalid_argument("write_csv_record: the id holds a comma or a line break, which CSV cannot carry unquoted");
  }
  out << fmt::format("{:.3f},{},{},{},{}\n", time_s, anon_id, x_m, y_m, accuracy_m);
}

namespace {

// A line longer than this is not a record of either format; it is skipped (counted malformed)
// without being held in memory. Meraki posts carry up to a few thousand observations (~1 MB).
constexpr std::size_t kMaxLineBytes = std::size_t{16} << 20;
// A whole (pretty-printed) JSON document larger than this is refused as one malformed record.
constexpr std::size_t kMaxDocumentBytes = std::size_t{256} << 20;

struct Line {
  std::string text;        // without the '\n' and a trailing '\r'
  bool complete = false;   // ended with '\n' (false: the input ended in it)
  bool too_long = false;   // longer than kMaxLineBytes; text holds only the beginning
};

// Lines of bounded length, straight from the stream buffer (std::getline cannot be bounded).
class LineReader {
 public:
  explicit LineReader(std::istream& in) : buf_(in.rdbuf()) {}

  bool next(Line& line) {
    line.text.clear();
    line.complete = line.too_long = false;
    if (buf_ == nullptr) return false;
    bool any = false;
    for (;;) {
      int ch = std::char_traits<char>::eof();
      try {
        ch = buf_->sbumpc();
      } catch (...) {
        ch = std::char_traits<char>::eof();  // a failing stream ends the recording, like its end
      }
      if (ch == std::char_traits<char>::eof()) {
        buf_ = nullptr;
        strip_cr(line);
        return any;
      }
      any = true;
      if (ch == '\n') {
        line.complete = true;
        strip_cr(line);
        return true;
      }
      if (line.text.size() < kMaxLineBytes) line.text.push_back(static_cast<char>(ch));
      else line.too_long = true;
    }
  }

 private:
  static void strip_cr(Line& line) {
    if (!line.text.empty() && line.text.back() == '\r') line.text.pop_back();
  }
  std::streambuf* buf_;
};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

bool is_blank(std::string_view s) { return trim(s).empty(); }

// The whole field must be a number; "nan" and "inf" are numbers here (rejected later as not_a_number).
std::optional<double> parse_number(std::string_view s) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);  // from_chars refuses a leading '+'
  if (s.empty()) return std::nullopt;
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return v;
}

// ISO 8601 in UTC: YYYY-MM-DDTHH:MM:SS[.fraction](Z|+HH:MM|-HH:MM) -> Unix seconds. A time without
// a zone is refused: a local time would silently shift the whole recording.
std::optional<double> parse_iso8601(std::string_view s) {
  s = trim(s);
  std::size_t i = 0;
  auto digits = [&](std::size_t n) -> std::optional<int> {
    if (i + n > s.size()) return std::nullopt;
    int v = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const char c = s[i + k];
      if (c < '0' || c > '9') return std::nullopt;
      v = v * 10 + (c - '0');
    }
    i += n;
    return v;
  };
  auto expect = [&](auto pred) {
    if (i < s.size() && pred(s[i])) {
      ++i;
      return true;
    }
    return false;
  };
  const auto year = digits(4);
  if (!year || !expect([](char c) { return c == '-'; })) return std::nullopt;
  const auto month = digits(2);
  if (!month || !expect([](char c) { return c == '-'; })) return std::nullopt;
  const auto day = digits(2);
  if (!day || !expect([](char c) { return c == 'T' || c == 't' || c == ' '; })) return std::nullopt;
  const auto hour = digits(2);
  if (!hour || !expect([](char c) { return c == ':'; })) return std::nullopt;
  const auto minute = digits(2);
  if (!minute || !expect([](char c) { return c == ':'; })) return std::nullopt;
  const auto second = digits(2);
  if (!second) return std::nullopt;
  double fraction = 0.0;
  if (i < s.size() && (s[i] == '.' || s[i] == ',')) {
    ++i;
    double scale = 0.1;
    const std::size_t first = i;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9') {
      fraction += (s[i] - '0') * scale;
      scale /= 10.0;
      ++i;
    }
    if (i == first) return std::nullopt;
  }
  int offset_s = 0;
  if (expect([](char c) { return c == 'Z' || c == 'z'; })) {
  } else if (i < s.size() && (s[i] == '+' || s[i] == '-')) {
    const int sign = s[i] == '-' ? -1 : 1;
    ++i;
    const auto oh = digits(2);
    if (!oh) return std::nullopt;
    expect([](char c) { return c == ':'; });
    const auto om = digits(2);
    if (!om || *oh > 23 || *om > 59) return std::nullopt;
    offset_s = sign * (*oh * 3600 + *om * 60);
  } else {
    return std::nullopt;
  }
  if (i != s.size()) return std::nullopt;
  using namespace std::chrono;
  const year_month_day date{std::chrono::year{*year}, std::chrono::month{static_cast<unsigned>(*month)},
                            std::chrono::day{static_cast<unsigned>(*day)}};
  if (!date.ok() || *hour > 23 || *minute > 59 || *second > 60) return std::nullopt;  // 60: a leap second
  const auto days = sys_days{date}.time_since_epoch().count();
  return static_cast<double>(days) * 86400.0 + *hour * 3600.0 + *minute * 60.0 + *second + fraction - offset_s;
}

// A JSON field that should hold a number: absent (missing or null), bad (wrong type), or a value.
// Numbers in strings are accepted because Meraki v3 sends some coordinates as strings.
struct JsonNumber {
  enum Kind { absent, bad, value } kind = absent;
  double v = 0.0;
};

JsonNumber json_number(const json& node) {
  if (node.is_null()) return {};
  if (node.is_number()) return {JsonNumber::value, node.get<double>()};
  if (node.is_string()) {
    if (const auto v = parse_number(node.get_ref<const std::string&>())) return {JsonNumber::value, *v};
  }
  return {JsonNumber::bad};
}

JsonNumber json_field(const json& object, const char* key) {
  const auto it = object.find(key);
  return it == object.end() ? JsonNumber{} : json_number(*it);
}

// Meraki v2 gives x/y as arrays (one value per floor plan the AP is on); take the first.
JsonNumber json_coordinate(const json& object, const char* key) {
  const auto it = object.find(key);
  if (it == object.end()) return {};
  if (it->is_array()) return it->empty() ? JsonNumber{} : json_number(it->front());
  return json_number(*it);
}

// What an observation says before validation. The raw client id is not part of it.
struct Fix {
  JsonNumber time, x, y, lat, lng, accuracy;
};

// One location object: v2's `location`, an element of v3's `locations`, or v3's `latestRecord`.
Fix read_location(const json& location) {
  Fix fix;
  fix.x = json_coordinate(location, "x");
  fix.y = json_coordinate(location, "y");
  fix.lat = json_field(location, "lat");
  fix.lng = json_field(location, "lng");
  fix.accuracy = json_field(location, "unc");
  if (fix.accuracy.kind == JsonNumber::absent) fix.accuracy = json_field(location, "variance");
  if (const auto it = location.find("time"); it != location.end() && it->is_string()) {
    const auto t = parse_iso8601(it->get_ref<const std::string&>());
    fix.time = t ? JsonNumber{JsonNumber::value, *t} : JsonNumber{JsonNumber::bad};
  } else if (it != location.end() && !it->is_null()) {
    fix.time = json_number(*it);
  }
  return fix;
}

// Everything a record has after parsing, in the WiFi frame. No raw id in here either.
struct Candidate {
  double time_s;
  std::string anon_id;
  double x_m, y_m;  // WiFi frame
  double accuracy_m;
};

class RecordingReader {
 public:
  RecordingReader(std::istream& in, const StationFrame& frame, const sim::StationMap& map, std::string_view salt,
                  const std::function<void(const Position&)>& on_position)
      : lines_(in), frame_(frame), map_(map), salt_(salt), on_position_(on_position) {}

  Accounting run() {
    Line first;
    if (!next_non_blank(first)) return std::move(accounting_);  // empty input: nothing to read
    strip_bom(first.text);
    const std::string_view head = trim(first.text);
    if (!head.empty() && (head.front() == '{' || head.front() == '[')) {
      read_json(std::move(first));
    } else if (!first.too_long && read_csv_header(head)) {
      read_csv();
    } else {
      ++accounting_.read;
      accounting_.reject(Reject::unknown_format);
    }
    return std::move(accounting_);
  }

 private:
  bool next_non_blank(Line& line) {
    while (lines_.next(line))
      if (line.too_long || !is_blank(line.text)) return true;
    return false;
  }

  static void strip_bom(std::string& text) {
    if (text.size() >= 3 && text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);
  }

  // A record that did not parse: truncated if the input ends inside it.
  void reject_unparsed(const Line& line) {
    ++accounting_.read;
    accounting_.reject(line.complete ? Reject::malformed : Reject::truncated);
  }

  // ---- CSV ----

  bool read_csv_header(std::string_view header) {
    static constexpr const char* kNames[] = {"timestamp", "id", "x", "y", "accuracy"};
    int* const targets[] = {&col_time_, &col_id_, &col_x_, &col_y_, &col_accuracy_};
    std::size_t column = 0;
    for (std::size_t start = 0;; ++column) {
      const std::size_t comma = header.find(',', start);
      std::string name(trim(header.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
      std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
      for (std::size_t k = 0; k < std::size(kNames); ++k) {
        if (name != kNames[k]) continue;
        if (*targets[k] >= 0) return false;  // a column named twice: not our format
        *targets[k] = static_cast<int>(column);
      }
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    columns_ = column + 1;
    return std::all_of(std::begin(targets), std::end(targets), [](const int* t) { return *t >= 0; });
  }

  void read_csv() {
    Line line;
    std::vector<std::string_view> fields;
    while (lines_.next(line)) {
      if (!line.too_long && is_blank(line.text)) continue;
      if (line.too_long || !parse_csv_record(line.text, fields)) {
        reject_unparsed(line);
        continue;
      }
    }
  }

  // Returns false if the line is not a record (the caller counts it); otherwise the record is
  // counted here, used or rejected.
  bool parse_csv_record(std::string_view text, std::vector<std::string_view>& fields) {
    fields.clear();
    for (std::size_t start = 0;;) {
      const std::size_t comma = text.find(',', start);
      fields.push_back(text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (fields.size() != columns_) return false;
    auto time = parse_number(fields[static_cast<std::size_t>(col_time_)]);
    if (!time) time = parse_iso8601(fields[static_cast<std::size_t>(col_time_)]);
    const auto x = parse_number(fields[static_cast<std::size_t>(col_x_)]);
    const auto y = parse_number(fields[static_cast<std::size_t>(col_y_)]);
    const auto accuracy = parse_number(fields[static_cast<std::size_t>(col_accuracy_)]);
    const std::string_view raw_id = trim(fields[static_cast<std::size_t>(col_id_)]);
    if (!time || !x || !y || !accuracy || raw_id.empty()) return false;
    // The raw id ends here: from now on only its keyed hash exists.
    Candidate c{*time, anonymize(raw_id, salt_), *x, *y, *accuracy};
    ++accounting_.read;
    consider(c);
    return true;
  }

  // ---- JSON ----

  static std::optional<json> parse_json(std::string_view text) {
    json doc = json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (doc.is_discarded()) return std::nullopt;
    return doc;
  }

  // JSON Lines if the first line is a whole document, or if it is broken but the next one is a
  // whole document; otherwise one (pretty-printed) document.
  void read_json(Line first) {
    if (!first.too_long) {
      if (auto doc = parse_json(first.text)) {
        read_document(*doc);
        read_json_lines();
        return;
      }
    }
    Line second;
    if (!next_non_blank(second)) {
      reject_unparsed(first);
      return;
    }
    if (!second.too_long) {
      if (auto doc = parse_json(second.text); doc && (doc->is_object() || doc->is_array())) {
        reject_unparsed(first);
        read_document(*doc);
        read_json_lines();
        return;
      }
    }
    read_whole_document(std::move(first), std::move(second));
  }

  void read_json_lines() {
    Line line;
    while (lines_.next(line)) {
      if (!line.too_long && is_blank(line.text)) continue;
      std::optional<json> doc;
      if (!line.too_long) doc = parse_json(line.text);
      if (doc) read_document(*doc);
      else reject_unparsed(line);
    }
  }

  void read_whole_document(Line first, Line second) {
    std::string text = std::move(first.text);
    text += '\n';
    text += second.text;
    bool too_large = first.too_long || second.too_long;
    Line line = std::move(second);
    while (line.complete && lines_.next(line)) {
      text += '\n';
      text += line.text;
      too_large = too_large || line.too_long || text.size() > kMaxDocumentBytes;
      if (too_large) text.clear();  // keep reading to the end, but hold nothing
    }
    ++accounting_.read;
    if (too_large) {
      accounting_.reject(Reject::malformed);
      return;
    }
    try {
      const json doc = json::parse(text);
      --accounting_.read;  // the document was not a record; its observations are
      read_document(doc);
    } catch (const json::parse_error& e) {
      // The message may quote the input (a client id among it): only the position is looked at.
      accounting_.reject(e.byte >= text.size() ? Reject::truncated : Reject::malformed);
    } catch (const json::exception&) {
      accounting_.reject(Reject::malformed);  // e.g. a number too large for a double
    }
  }

  // A Meraki post, or an array of them.
  void read_document(const json& doc) {
    if (doc.is_array()) {
      for (const auto& element : doc) {
        if (element.is_object()) read_post(element);
        else reject_whole(Reject::malformed);
      }
      return;
    }
    if (doc.is_object()) read_post(doc);
    else reject_whole(Reject::malformed);
  }

  void reject_whole(Reject reason) {
    ++accounting_.read;
    accounting_.reject(reason);
  }

  void read_post(const json& post) {
    const auto data = post.find("data");
    const json& body = data != post.end() && data->is_object() ? *data : post;
    const auto observations = body.find("observations");
    if (observations == body.end() || !observations->is_array()) {
      reject_whole(Reject::malformed);
      return;
    }
    for (const auto& observation : *observations) {
      ++accounting_.read;
      const auto reason = read_observation(observation);
      if (reason) accounting_.reject(*reason);
    }
  }

  // Reads one observation and hands it to consider(); returns the reason if it never got there.
  std::optional<Reject> read_observation(const json& obs) {
    try {
      if (!obs.is_object()) return Reject::malformed;
      const auto mac = obs.find("clientMac");
      if (mac == obs.end() || !mac->is_string() || trim(mac->get_ref<const std::string&>()).empty()) {
        return Reject::malformed;
      }
      // The raw id ends here: from now on only its keyed hash exists.
      std::string anon_id = anonymize(trim(mac->get_ref<const std::string&>()), salt_);

      Fix fix;
      if (const auto location = obs.find("location"); location != obs.end()) {  // v2
        if (location->is_object()) fix = read_location(*location);
        else if (!location->is_null()) return Reject::malformed;
        fix.time = json_field(obs, "seenEpoch");
        if (fix.time.kind == JsonNumber::absent) {
          const auto seen = obs.find("seenTime");
          if (seen != obs.end() && seen->is_string()) {
            const auto t = parse_iso8601(seen->get_ref<const std::string&>());
            fix.time = t ? JsonNumber{JsonNumber::value, *t} : JsonNumber{JsonNumber::bad};
          }
        }
      } else if (const auto locations = obs.find("locations"); locations != obs.end() && locations->is_array() &&
                                                              !locations->empty()) {  // v3
        bool have = false;
        for (const auto& entry : *locations) {
          if (!entry.is_object()) return Reject::malformed;
          Fix candidate = read_location(entry);
          if (candidate.time.kind != JsonNumber::value) return Reject::malformed;
          if (!have || candidate.time.v > fix.time.v) fix = candidate;
          have = true;
        }
      } else if (const auto latest = obs.find("latestRecord"); latest != obs.end() && latest->is_object()) {  // v3
        fix = read_location(*latest);
      } else {
        return Reject::no_location;
      }

      // Parsing first: a field of the wrong type is a malformed record whatever else it says.
      for (const JsonNumber* n : {&fix.time, &fix.x, &fix.y, &fix.lat, &fix.lng, &fix.accuracy})
        if (n->kind == JsonNumber::bad) return Reject::malformed;
      if (fix.time.kind == JsonNumber::absent) return Reject::malformed;
      if (!std::isfinite(fix.time.v)) return Reject::not_a_number;

      const bool has_xy = fix.x.kind == JsonNumber::value && fix.y.kind == JsonNumber::value;
      const bool has_lat_lng = fix.lat.kind == JsonNumber::value && fix.lng.kind == JsonNumber::value;
      if (fix.accuracy.kind != JsonNumber::value || !(has_xy || has_lat_lng)) return Reject::no_location;
      double x = 0.0, y = 0.0;
      if (has_xy) {
        x = fix.x.v;
        y = fix.y.v;
        if (!std::isfinite(x) || !std::isfinite(y)) return Reject::not_a_number;
      } else {
        if (!std::isfinite(fix.lat.v) || !std::isfinite(fix.lng.v)) return Reject::not_a_number;
        if (std::fabs(fix.lat.v) > 90.0 || std::fabs(fix.lng.v) > 180.0) return Reject::malformed;
        const auto en = lat_lng_to_metres(frame_, fix.lat.v, fix.lng.v);
        if (!en) return Reject::no_location;
        x = en->east_m;
        y = en->north_m;
      }
      Candidate c{fix.time.v, std::move(anon_id), x, y, fix.accuracy.v};
      consider(c);
      return std::nullopt;
    } catch (const json::exception&) {
      return Reject::malformed;  // never reached with the checks above; the message is not kept
    }
  }

  // ---- the checks every record goes through ----

  void consider(Candidate& c) {
    if (!std::isfinite(c.time_s) || !std::isfinite(c.x_m) || !std::isfinite(c.y_m) || !std::isfinite(c.accuracy_m)) {
      accounting_.reject(Reject::not_a_number);
      return;
    }
    if (c.accuracy_m < 0.0) {
      accounting_.reject(Reject::malformed);
      return;
    }
    const MapPoint point = to_map_frame(frame_, c.x_m, c.y_m);
    const auto cell = map_point_to_cell(map_, point);
    if (!cell) {
      accounting_.reject(Reject::outside_station);
      return;
    }
    if (!map_.is_free(*cell)) {
      accounting_.reject(Reject::in_obstacle);
      return;
    }
    if (have_used_ && c.time_s < last_used_time_s_ - kMaxBackstep_s) {
      accounting_.reject(Reject::out_of_order);
      return;
    }
    const auto seen = last_time_of_.find(c.anon_id);
    if (seen != last_time_of_.end() && seen->second == c.time_s) {
      accounting_.reject(Reject::duplicate);
      return;
    }
    ++accounting_.used;
    last_used_time_s_ = have_used_ ? std::max(last_used_time_s_, c.time_s) : c.time_s;
    have_used_ = true;
    remember(c.anon_id, c.time_s);
    on_position_(Position{c.time_s, std::move(c.anon_id), point.x_m, point.y_m, c.accuracy_m, *cell});
  }

  // Duplicates are looked up by id; an entry older than any record still accepted can never match
  // again, so the table is pruned whenever it doubles, keeping it at about the people seen lately.
  void remember(const std::string& anon_id, double time_s) {
    last_time_of_[anon_id] = time_s;
    if (last_time_of_.size() < prune_at_) return;
    const double oldest_acceptable = last_used_time_s_ - kMaxBackstep_s;
    std::erase_if(last_time_of_, [&](const auto& entry) { return entry.second < oldest_acceptable; });
    prune_at_ = std::max<std::size_t>(1024, 2 * last_time_of_.size());
  }

  LineReader lines_;
  const StationFrame& frame_;
  const sim::StationMap& map_;
  std::string_view salt_;
  const std::function<void(const Position&)>& on_position_;
  Accounting accounting_;

  int col_time_ = -1, col_id_ = -1, col_x_ = -1, col_y_ = -1, col_accuracy_ = -1;
  std::size_t columns_ = 0;

  bool have_used_ = false;
  double last_used_time_s_ = 0.0;
  std::unordered_map<std::string, double> last_time_of_;  // anon id -> time of its last used record
  std::size_t prune_at_ = 1024;
};

}  // namespace

Accounting read_recording(std::istream& in, const StationFrame& frame, const sim::StationMap& map,
                          std::string_view salt, const std::function<void(const Position&)>& on_position) {
  return RecordingReader(in, frame, map, salt, on_position).run();
}

}  // namespace railsan::wifi
