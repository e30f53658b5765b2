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
#include <variant>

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
    case Reject::time_out_of_range: return "time_out_of_range";
    case Reject::accuracy_out_of_range: return "accuracy_out_of_range";
    case Reject::too_large: return "too_large";
    case Reject::not_published: return "not_published";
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

// Bytes of a document handed to the JSON parser at a time.
constexpr std::size_t kDocumentChunkBytes = std::size_t{64} << 10;
// An observation nested deeper than this is not one (Meraki's are 3 levels deep); refused before
// its tree grows.
constexpr std::size_t kMaxObservationDepth = 64;

struct Line {
  std::string text;        // without the '\n' and a trailing '\r'
  bool complete = false;   // ended with '\n' (false: the input ended in it)
  bool too_long = false;   // longer than kMaxRecordBytes; text holds only the beginning
  std::uint64_t number = 0;  // 1-based
};

// Lines of bounded length, straight from the stream buffer (std::getline cannot be bounded).
class LineReader {
 public:
  LineReader(std::istream& in, const std::function<bool()>& stop) : buf_(in.rdbuf()), stop_(stop) {}

  bool next(Line& line) {
    line.text.clear();
    line.complete = line.too_long = false;
    if (buf_ == nullptr) return false;
    if (stop_ && stop_()) {
      stopped_ = true;
      buf_ = nullptr;
      return false;
    }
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
        if (any) line.number = ++lines_;
        return any;
      }
      any = true;
      if (ch == '\n') {
        line.complete = true;
        strip_cr(line);
        line.number = ++lines_;
        return true;
      }
      if (line.text.size() < kMaxRecordBytes) line.text.push_back(static_cast<char>(ch));
      else line.too_long = true;
    }
  }
  bool stopped() const { return stopped_; }
  std::uint64_t lines() const { return lines_; }
  // The rest of the input, for the document reader; the line reader ends here.
  std::streambuf* release() {
    std::streambuf* b = buf_;
    buf_ = nullptr;
    return b;
  }

 private:
  static void strip_cr(Line& line) {
    if (!line.text.empty() && line.text.back() == '\r') line.text.pop_back();
  }
  std::streambuf* buf_;
  const std::function<bool()>& stop_;
  std::uint64_t lines_ = 0;
  bool stopped_ = false;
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

// Why a record was refused, and what to tell the user about it.
struct Refusal {
  Reject reason;
  std::string message;
};

// What a JSON parse error says, without the input it quotes (which could hold a device id):
// nlohmann's "... at line L, column C: syntax error while parsing value - invalid literal; last
// read: '<input>'" becomes {L, "column C: invalid literal"}.
struct JsonErrorText {
  std::uint64_t line = 1;
  std::string message;
};
JsonErrorText json_error_text(const nlohmann::detail::exception& e) {
  const std::string what = e.what();
  JsonErrorText out;
  std::string column;
  if (const auto at = what.find(" at line "); at != std::string::npos) {
    std::size_t pos = at + 9;
    std::uint64_t line = 0;
    while (pos < what.size() && std::isdigit(static_cast<unsigned char>(what[pos]))) line = line * 10 + static_cast<std::uint64_t>(what[pos++] - '0');
    if (line > 0) out.line = line;
    if (what.compare(pos, 9, ", column ") == 0) {
      pos += 9;
      while (pos < what.size() && std::isdigit(static_cast<unsigned char>(what[pos]))) column += what[pos++];
    }
  }
  std::string problem = "not valid JSON";
  if (e.id == 406) {
    problem = "a number beyond the range of a double";
  } else if (const auto dash = what.find(" - "); dash != std::string::npos) {
    // Up to the first ';': what follows may quote the input ("; last read: '...'").
    const auto end = what.find(';', dash);
    if (end != std::string::npos && end > dash + 3) problem = "not valid JSON: " + what.substr(dash + 3, end - dash - 3);
  }
  out.message = column.empty() ? problem : fmt::format("column {}: {}", column, problem);
  return out;
}

// The rest of the input after the lines already read, for the JSON document parser: first the
// lines read while detecting the format, then the stream, in blocks. It counts lines, ends early
// (as if the input ended) on a stop request or when one token grows beyond kMaxRecordBytes, and
// says which of these happened.
class DocumentBuf : public std::streambuf {
 public:
  DocumentBuf(std::string prefix, std::streambuf* rest, std::uint64_t first_line, const std::function<bool()>& stop)
      : prefix_(std::move(prefix)), rest_(rest), first_line_(first_line), stop_(stop) {}

  bool stopped() const { return stopped_; }
  bool over_limit() const { return over_limit_; }
  bool at_end() const { return at_end_; }
  std::uint64_t offset() const { return base_ + static_cast<std::uint64_t>(gptr() - eback()); }
  // Marks where the parser is: a token may not grow more than kMaxRecordBytes past a mark.
  void mark() { mark_ = offset(); }
  // The line the parser is on.
  std::uint64_t line() {
    for (const char* p = counted_; p < gptr(); ++p) newlines_ += *p == '\n';
    counted_ = gptr();
    return first_line_ + newlines_;
  }

 protected:
  int_type underflow() override {
    if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
    line();  // count what is being left behind
    base_ += static_cast<std::uint64_t>(egptr() - eback());
    if (stop_ && stop_()) {
      stopped_ = true;
      return traits_type::eof();
    }
    if (base_ - mark_ > kMaxRecordBytes) {
      over_limit_ = true;
      return traits_type::eof();
    }
    std::size_t n = 0;
    if (prefix_at_ < prefix_.size()) {
      n = std::min(kDocumentChunkBytes, prefix_.size() - prefix_at_);
      chunk_.assign(prefix_, prefix_at_, n);
      prefix_at_ += n;
      if (prefix_at_ == prefix_.size()) std::string().swap(prefix_), prefix_at_ = 0;
    } else if (rest_ != nullptr) {
      chunk_.resize(kDocumentChunkBytes);
      try {
        n = static_cast<std::size_t>(rest_->sgetn(chunk_.data(), static_cast<std::streamsize>(chunk_.size())));
      } catch (...) {
        n = 0;  // a failing stream ends the recording, like its end
      }
      if (n == 0) rest_ = nullptr;
    }
    if (n == 0) {
      at_end_ = true;
      setg(nullptr, nullptr, nullptr);
      counted_ = nullptr;
      return traits_type::eof();
    }
    setg(chunk_.data(), chunk_.data(), chunk_.data() + n);
    counted_ = chunk_.data();
    return traits_type::to_int_type(*gptr());
  }

 private:
  std::string prefix_;
  std::size_t prefix_at_ = 0;
  std::streambuf* rest_;
  std::uint64_t first_line_;
  const std::function<bool()>& stop_;
  std::string chunk_;
  std::uint64_t base_ = 0, mark_ = 0, newlines_ = 0;
  const char* counted_ = nullptr;
  bool stopped_ = false, over_limit_ = false, at_end_ = false;
};

class RecordingReader;

// nlohmann's SAX interface over a whole document (a Meraki post, or an array of posts): each
// element of an observations array is built as a small tree and read when it closes, so a document
// of any size takes the memory of one observation. The posts' other members are skipped unbuilt.
class PostSax {
 public:
  PostSax(RecordingReader& reader, DocumentBuf& buf) : reader_(reader), buf_(buf) {}

  bool null() { return scalar(nullptr); }
  bool boolean(bool v) { return scalar(v); }
  bool number_integer(json::number_integer_t v) { return scalar(v); }
  bool number_unsigned(json::number_unsigned_t v) { return scalar(v); }
  bool number_float(json::number_float_t v, const std::string&) { return scalar(v); }
  bool string(std::string& v) { return scalar(std::move(v)); }
  bool binary(json::binary_t&) { return scalar(nullptr); }  // never in JSON text
  bool start_object(std::size_t) { return open(true); }
  bool start_array(std::size_t) { return open(false); }
  bool key(std::string& k);
  bool end_object() { return close(); }
  bool end_array() { return close(); }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception& e) {
    error_ = json_error_text(e);
    return false;
  }
  const std::optional<JsonErrorText>& error() const { return error_; }

 private:
  enum class Kind { root_array, post, data, observations };
  enum class Next { skip, data, observations };  // what the next value of a post (or its data) is
  struct Frame {
    Kind kind;
    Next next = Next::skip;
    bool has_observations = false;  // posts: an observations array was seen
  };

  bool scalar(json v);
  bool open(bool object);
  bool close();
  bool build_value(json v, bool container, bool object);
  void observation_done();
  void post_without_observations();
  void not_a_post(const char* what);

  RecordingReader& reader_;
  DocumentBuf& buf_;
  std::vector<Frame> frames_;
  std::uint64_t skip_depth_ = 0;  // > 0: inside a value that is not read (counted levels, not frames)
  // The observation being built.
  bool building_ = false;
  bool refused_ = false;          // too deep or too large: skipped to its end, counted once
  std::uint64_t build_start_ = 0;
  json observation_;
  std::vector<json*> build_stack_;
  std::string build_key_;
  std::optional<JsonErrorText> error_;
};

class RecordingReader {
 public:
  RecordingReader(std::istream& in, const StationFrame& frame, const sim::StationMap& map, std::string_view salt,
                  const std::function<void(const Position&)>& on_position, const ReadOptions& options)
      : options_(options), lines_(in, options_.stop), frame_(frame), map_(map), salt_(salt), on_position_(on_position) {}

  Accounting run() {
    Line first;
    if (next_non_blank(first)) {
      strip_bom(first.text);
      const std::string_view head = trim(first.text);
      if (!head.empty() && (head.front() == '{' || head.front() == '[')) {
        read_json(std::move(first));
      } else if (first.too_long) {
        reject_new(Reject::unknown_format, first.number, "a first line longer than 16 MiB is neither a CSV header nor JSON");
      } else if (const auto problem = read_csv_header(head)) {
        reject_new(Reject::unknown_format, first.number, *problem);
      } else {
        read_csv();
      }
    }
    accounting_.stopped = accounting_.stopped || lines_.stopped();
    return std::move(accounting_);
  }

  // For PostSax: one observation (or a post without any), read at `line`.
  void observation(const json& obs, std::uint64_t line) {
    ++accounting_.read;
    if (auto refusal = read_observation(obs, line)) reject(refusal->reason, line, std::move(refusal->message));
  }
  void reject_new(Reject reason, std::uint64_t line, std::string message) {
    ++accounting_.read;
    reject(reason, line, std::move(message));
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

  void reject(Reject reason, std::uint64_t line, std::string message) {
    accounting_.reject(reason);
    if (options_.on_reject) options_.on_reject(RecordError{line, reason, std::move(message)});
  }

  // A line that is not a record: too long, or truncated if the input ends inside it.
  void reject_unparsed(const Line& line, std::string problem) {
    if (line.too_long) return reject_new(Reject::too_large, line.number, "a line longer than 16 MiB");
    if (!line.complete) return reject_new(Reject::truncated, line.number, "the input ends inside this record: " + problem);
    reject_new(Reject::malformed, line.number, std::move(problem));
  }

  // ---- CSV ----

  // nullopt: a header of the format (the columns are set); otherwise why not.
  std::optional<std::string> read_csv_header(std::string_view header) {
    static constexpr const char* kNames[] = {"timestamp", "id", "x", "y", "accuracy"};
    int* const targets[] = {&col_time_, &col_id_, &col_x_, &col_y_, &col_accuracy_};
    std::size_t column = 0;
    for (std::size_t start = 0;; ++column) {
      const std::size_t comma = header.find(',', start);
      std::string name(trim(header.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
      std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
      for (std::size_t k = 0; k < std::size(kNames); ++k) {
        if (name != kNames[k]) continue;
        if (*targets[k] >= 0) return fmt::format("the CSV header names the column '{}' twice", kNames[k]);
        *targets[k] = static_cast<int>(column);
      }
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    columns_ = column + 1;
    std::string missing;
    for (std::size_t k = 0; k < std::size(kNames); ++k)
      if (*targets[k] < 0) missing += fmt::format("{}'{}'", missing.empty() ? "" : ", ", kNames[k]);
    if (missing.empty()) return std::nullopt;
    // The line itself is not repeated: without a header it would be a record, and hold an id.
    if (columns_ == 1 || missing.size() > 40) {
      return "neither a CSV header naming timestamp, id, x, y and accuracy, nor JSON (a Meraki post)";
    }
    return fmt::format("the CSV header has no column {} (it needs timestamp, id, x, y and accuracy, in any order)", missing);
  }

  void read_csv() {
    Line line;
    std::vector<std::string_view> fields;
    while (lines_.next(line)) {
      if (!line.too_long && is_blank(line.text)) continue;
      if (line.too_long) {
        reject_unparsed(line, "");
        continue;
      }
      if (auto problem = parse_csv_record(line.text, line.number, fields)) reject_unparsed(line, std::move(*problem));
    }
  }

  // Returns why the line is not a record (the caller counts it); otherwise the record is counted
  // here, used or rejected.
  std::optional<std::string> parse_csv_record(std::string_view text, std::uint64_t line, std::vector<std::string_view>& fields) {
    fields.clear();
    for (std::size_t start = 0;;) {
      const std::size_t comma = text.find(',', start);
      fields.push_back(text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (fields.size() != columns_) return fmt::format("{} field(s) where the header has {}", fields.size(), columns_);
    auto time = parse_number(fields[static_cast<std::size_t>(col_time_)]);
    if (!time) time = parse_iso8601(fields[static_cast<std::size_t>(col_time_)]);
    if (!time) return std::string("timestamp is neither a number of seconds nor an ISO 8601 UTC time");
    const auto x = parse_number(fields[static_cast<std::size_t>(col_x_)]);
    if (!x) return std::string("x is not a number (metres)");
    const auto y = parse_number(fields[static_cast<std::size_t>(col_y_)]);
    if (!y) return std::string("y is not a number (metres)");
    const auto accuracy = parse_number(fields[static_cast<std::size_t>(col_accuracy_)]);
    if (!accuracy) return std::string("accuracy is not a number (metres)");
    const std::string_view raw_id = trim(fields[static_cast<std::size_t>(col_id_)]);
    if (raw_id.empty()) return std::string("id is empty");
    // The raw id ends here: from now on only its keyed hash exists.
    Candidate c{*time, anonymize(raw_id, salt_), *x, *y, *accuracy};
    ++accounting_.read;
    if (auto refusal = consider(c)) reject(refusal->reason, line, std::move(refusal->message));
    return std::nullopt;
  }

  // ---- JSON ----

  // A whole JSON value, or why the text is not one.
  static std::variant<json, JsonErrorText> parse_json(std::string_view text) {
    try {
      return json::parse(text);
    } catch (const json::exception& e) {
      return json_error_text(e);
    }
  }
  // A line that is a Meraki post (or an array of them) on its own: an object holding data or
  // observations, or an array of such objects.
  static bool is_post(const json& doc) {
    auto post = [](const json& j) { return j.is_object() && (j.contains("data") || j.contains("observations")); };
    if (doc.is_array()) return !doc.empty() && std::all_of(doc.begin(), doc.end(), post);
    return post(doc);
  }

  // JSON Lines if the first line is a whole document; a (pretty-printed) document if it only
  // opens one ("{" or "["); otherwise JSON Lines if the second line is a whole document or one of
  // the next few is a whole post, and a document if none is.
  void read_json(Line first) {
    if (!first.too_long) {
      auto doc = parse_json(first.text);
      if (auto* whole = std::get_if<json>(&doc)) {
        read_document(*whole, first.number);
        read_json_lines();
        return;
      }
      const std::string_view head = trim(first.text);
      if (head == "{" || head == "[") return read_whole_document({std::move(first)});
    }
    constexpr std::size_t kLookahead = 16;
    constexpr std::size_t kLookaheadBytes = std::size_t{4} << 20;
    std::vector<Line> ahead{std::move(first)};
    std::size_t bytes = ahead.front().text.size();
    bool json_lines = false;
    for (Line line; ahead.size() <= kLookahead && bytes <= kLookaheadBytes && next_non_blank(line);) {
      bytes += line.text.size();
      ahead.push_back(std::move(line));
      const Line& last = ahead.back();
      if (last.too_long) continue;
      auto doc = parse_json(last.text);
      const json* whole = std::get_if<json>(&doc);
      if (whole && (ahead.size() == 2 ? whole->is_object() || whole->is_array() : is_post(*whole))) {
        json_lines = true;
        break;
      }
    }
    if (!json_lines) return read_whole_document(std::move(ahead));
    for (const Line& line : ahead) read_json_line(line);
    read_json_lines();
  }

  void read_json_lines() {
    Line line;
    while (lines_.next(line)) {
      if (!line.too_long && is_blank(line.text)) continue;
      read_json_line(line);
    }
  }

  void read_json_line(const Line& line) {
    if (line.too_long) return reject_unparsed(line, "");
    auto doc = parse_json(line.text);
    if (auto* whole = std::get_if<json>(&doc)) return read_document(*whole, line.number);
    reject_unparsed(line, std::get<JsonErrorText>(doc).message);
  }

  // The lines read so far and the rest of the input, as one document, read as it streams by.
  void read_whole_document(std::vector<Line> lines) {
    std::string prefix;
    for (const Line& line : lines) {
      prefix += line.too_long ? std::string(kMaxRecordBytes + 1, ' ') : line.text;  // an overlong line stays overlong
      if (line.complete) prefix += '\n';
    }
    const std::uint64_t first_line = lines.front().number;
    lines.clear();
    DocumentBuf buf(std::move(prefix), lines_.release(), first_line, options_.stop);
    std::istream in(&buf);
    PostSax sax(*this, buf);
    bool ok = false;
    try {
      ok = json::sax_parse(in, &sax, json::input_format_t::json, /*strict=*/true);
    } catch (const json::exception& e) {
      ok = false;  // the SAX interface reports errors through parse_error; this is a safety net
      if (!sax.error()) sax.parse_error(0, "", e);
    }
    if (ok) return;
    if (buf.stopped()) {
      accounting_.stopped = true;
      return;
    }
    const std::uint64_t line = buf.line();
    if (buf.over_limit()) {
      return reject_new(Reject::too_large, line, "a JSON value longer than 16 MiB; the rest of the document is not read");
    }
    if (buf.at_end()) return reject_new(Reject::truncated, line, "the input ends inside the JSON document");
    const std::string problem = sax.error() ? sax.error()->message : std::string("not valid JSON");
    reject_new(Reject::malformed, line, problem + "; the rest of the document is not read");
  }

  // A Meraki post, or an array of them.
  void read_document(const json& doc, std::uint64_t line) {
    if (doc.is_array()) {
      for (const auto& element : doc) {
        if (element.is_object()) read_post(element, line);
        else reject_new(Reject::malformed, line, "an element of the array is not a Meraki post (an object)");
      }
      return;
    }
    if (doc.is_object()) read_post(doc, line);
    else reject_new(Reject::malformed, line, "not a Meraki post (an object) or an array of them");
  }

  void read_post(const json& post, std::uint64_t line) {
    const auto data = post.find("data");
    const json& body = data != post.end() && data->is_object() ? *data : post;
    const auto observations = body.find("observations");
    if (observations == body.end() || !observations->is_array()) {
      reject_new(Reject::malformed, line, "a post without an observations array");
      return;
    }
    for (const auto& obs : *observations) observation(obs, line);
  }

  // The observation's fix in whichever form it has (v2: location; v3: the latest of locations[],
  // or latestRecord), and `where` it was found.
  std::optional<Refusal> locate(const json& obs, Fix& fix, const char*& where) {
    auto refuse = [](Reject reason, std::string message) { return std::optional<Refusal>(Refusal{reason, std::move(message)}); };
    if (const auto location = obs.find("location"); location != obs.end()) {  // v2
      if (location->is_object()) fix = read_location(*location);
      else if (!location->is_null()) return refuse(Reject::malformed, "location is not an object");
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
      where = "locations[]";
      bool have = false;
      for (const auto& entry : *locations) {
        if (!entry.is_object()) return refuse(Reject::malformed, "an entry of locations is not an object");
        Fix candidate = read_location(entry);
        if (candidate.time.kind != JsonNumber::value) {
          return refuse(Reject::malformed, "an entry of locations has no time (ISO 8601 UTC or seconds)");
        }
        if (!have || candidate.time.v > fix.time.v) fix = candidate;
        have = true;
      }
    } else if (const auto latest = obs.find("latestRecord"); latest != obs.end() && latest->is_object()) {  // v3
      where = "latestRecord";
      fix = read_location(*latest);
    } else {
      return refuse(Reject::no_location, "no location, locations or latestRecord");
    }
    return std::nullopt;
  }

  // Reads one observation and hands it to consider(); returns why if it was not used.
  std::optional<Refusal> read_observation(const json& obs, std::uint64_t) {
    auto refuse = [](Reject reason, std::string message) { return std::optional<Refusal>(Refusal{reason, std::move(message)}); };
    try {
      if (!obs.is_object()) return refuse(Reject::malformed, "an observation is not an object");
      const auto mac = obs.find("clientMac");
      if (mac == obs.end() || !mac->is_string() || trim(mac->get_ref<const std::string&>()).empty()) {
        return refuse(Reject::malformed, "clientMac is missing, empty or not a string");
      }
      // The raw id ends here: from now on only its keyed hash exists.
      std::string anon_id = anonymize(trim(mac->get_ref<const std::string&>()), salt_);

      Fix fix;
      const char* where = "location";
      if (auto refused = locate(obs, fix, where)) return refused;

      // Parsing first: a field of the wrong type is a malformed record whatever else it says.
      const std::pair<const JsonNumber*, const char*> fields[] = {
          {&fix.time, "the time (seenEpoch, seenTime or time)"}, {&fix.x, "x"}, {&fix.y, "y"}, {&fix.lat, "lat"},
          {&fix.lng, "lng"}, {&fix.accuracy, "the uncertainty (unc or variance)"}};
      for (const auto& [n, name] : fields) {
        if (n->kind == JsonNumber::bad) return refuse(Reject::malformed, fmt::format("{}: {} is not a number", where, name));
      }
      if (fix.time.kind == JsonNumber::absent) return refuse(Reject::malformed, "no time (seenEpoch, seenTime or time)");
      if (!std::isfinite(fix.time.v)) return refuse(Reject::not_a_number, "the time is not a finite number");

      const bool has_xy = fix.x.kind == JsonNumber::value && fix.y.kind == JsonNumber::value;
      const bool has_lat_lng = fix.lat.kind == JsonNumber::value && fix.lng.kind == JsonNumber::value;
      if (fix.accuracy.kind != JsonNumber::value) return refuse(Reject::no_location, fmt::format("{}: no uncertainty (unc or variance)", where));
      if (!(has_xy || has_lat_lng)) return refuse(Reject::no_location, fmt::format("{}: neither x and y nor lat and lng", where));
      double x = 0.0, y = 0.0;
      if (has_xy) {
        x = fix.x.v;
        y = fix.y.v;
        if (!std::isfinite(x) || !std::isfinite(y)) return refuse(Reject::not_a_number, fmt::format("{}: x or y is not a finite number", where));
      } else {
        if (!std::isfinite(fix.lat.v) || !std::isfinite(fix.lng.v)) {
          return refuse(Reject::not_a_number, fmt::format("{}: lat or lng is not a finite number", where));
        }
        if (std::fabs(fix.lat.v) > 90.0 || std::fabs(fix.lng.v) > 180.0) {
          return refuse(Reject::malformed, fmt::format("{}: lat {} / lng {} out of range: -90 to 90 / -180 to 180 degrees", where,
                                                       fix.lat.v, fix.lng.v));
        }
        const auto en = lat_lng_to_metres(frame_, fix.lat.v, fix.lng.v);
        if (!en) return refuse(Reject::no_location, "lat/lng only, and the station file has no ref_lat_deg/ref_lng_deg");
        x = en->east_m;
        y = en->north_m;
      }
      Candidate c{fix.time.v, std::move(anon_id), x, y, fix.accuracy.v};
      return consider(c);
    } catch (const json::exception&) {
      return refuse(Reject::malformed, "not a Meraki observation");  // never reached with the checks above
    }
  }

  // ---- the checks every record goes through ----

  std::optional<Refusal> consider(Candidate& c) {
    auto refuse = [](Reject reason, std::string message) { return std::optional<Refusal>(Refusal{reason, std::move(message)}); };
    const std::pair<double, const char*> numbers[] = {{c.time_s, "timestamp"}, {c.x_m, "x"}, {c.y_m, "y"}, {c.accuracy_m, "accuracy"}};
    for (const auto& [v, name] : numbers) {
      if (!std::isfinite(v)) return refuse(Reject::not_a_number, fmt::format("{} is not a finite number", name));
    }
    if (!(c.time_s >= kMinTime_s && c.time_s <= kMaxTime_s)) {
      return refuse(Reject::time_out_of_range,
                    fmt::format("timestamp {} s is out of range: {} to {} (1970 to 2100 in Unix seconds)", c.time_s, kMinTime_s, kMaxTime_s));
    }
    if (!(c.accuracy_m >= 0.0 && c.accuracy_m <= kMaxAccuracy_m)) {
      return refuse(Reject::accuracy_out_of_range, fmt::format("accuracy {} m is out of range: 0 to {}", c.accuracy_m, kMaxAccuracy_m));
    }
    const MapPoint point = to_map_frame(frame_, c.x_m, c.y_m);
    const auto cell = map_point_to_cell(map_, point);
    if (!cell) return refuse(Reject::outside_station, fmt::format("position x {}, y {} (m, WiFi frame) is outside the map", c.x_m, c.y_m));
    if (!map_.is_free(*cell)) {
      return refuse(Reject::in_obstacle, fmt::format("position x {}, y {} (m, WiFi frame) is on an obstacle (row {}, column {})",
                                                     c.x_m, c.y_m, cell->row, cell->col));
    }
    if (have_used_ && c.time_s < last_used_time_s_ - kMaxBackstep_s) {
      return refuse(Reject::out_of_order, fmt::format("timestamp {} s is before the last record used ({} s)", c.time_s, last_used_time_s_));
    }
    const auto seen = last_time_of_.find(c.anon_id);
    if (seen != last_time_of_.end() && seen->second == c.time_s) {
      return refuse(Reject::duplicate, fmt::format("the same device at the same timestamp {} s as a record used before", c.time_s));
    }
    ++accounting_.used;
    last_used_time_s_ = have_used_ ? std::max(last_used_time_s_, c.time_s) : c.time_s;
    have_used_ = true;
    remember(c.anon_id, c.time_s);
    on_position_(Position{c.time_s, std::move(c.anon_id), point.x_m, point.y_m, c.accuracy_m, *cell});
    return std::nullopt;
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

  const ReadOptions& options_;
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

// ---- PostSax ----

bool PostSax::key(std::string& k) {
  buf_.mark();
  if (skip_depth_ > 0) return true;
  if (building_) {
    if (!refused_) build_key_ = std::move(k);
    return true;
  }
  Frame& top = frames_.back();  // a key is always inside an object: a post or its data
  top.next = k == "observations" ? Next::observations : (k == "data" && top.kind == Kind::post) ? Next::data : Next::skip;
  return true;
}

bool PostSax::scalar(json v) {
  buf_.mark();
  if (skip_depth_ > 0) return true;
  if (building_) return build_value(std::move(v), false, false);
  if (frames_.empty()) return not_a_post("not a Meraki post (an object) or an array of them"), true;
  Frame& top = frames_.back();
  switch (top.kind) {
    case Kind::root_array: not_a_post("an element of the array is not a Meraki post (an object)"); break;
    case Kind::observations:
      observation_ = std::move(v);
      observation_done();
      break;
    case Kind::post:
    case Kind::data: top.next = Next::skip; break;  // a member that is not read (or an observations that is not an array)
  }
  return true;
}

bool PostSax::open(bool object) {
  buf_.mark();
  if (skip_depth_ > 0) {
    ++skip_depth_;
    return true;
  }
  if (building_) return build_value(object ? json::object() : json::array(), true, object);
  if (frames_.empty()) {
    frames_.push_back({object ? Kind::post : Kind::root_array});
    return true;
  }
  Frame& top = frames_.back();
  switch (top.kind) {
    case Kind::root_array:
      if (object) frames_.push_back({Kind::post});
      else not_a_post("an element of the array is not a Meraki post (an object)"), skip_depth_ = 1;
      return true;
    case Kind::observations:
      building_ = true;
      refused_ = false;
      build_start_ = buf_.offset();
      observation_ = object ? json::object() : json::array();
      build_stack_.assign(1, &observation_);
      return true;
    case Kind::post:
    case Kind::data: {
      const Next next = top.next;
      top.next = Next::skip;
      if (next == Next::data && object) {
        frames_.push_back({Kind::data});
      } else if (next == Next::observations && !object) {
        for (auto it = frames_.rbegin(); it != frames_.rend(); ++it) {
          if (it->kind == Kind::post) {
            it->has_observations = true;
            break;
          }
        }
        frames_.push_back({Kind::observations});
      } else {
        skip_depth_ = 1;
      }
      return true;
    }
  }
  return true;
}

bool PostSax::build_value(json v, bool container, bool object) {
  if (!refused_ && buf_.offset() - build_start_ > kMaxRecordBytes) {
    refused_ = true;
    reader_.reject_new(Reject::too_large, buf_.line(), "an observation longer than 16 MiB");
  }
  if (refused_) {
    if (container) build_stack_.push_back(nullptr);  // depth only: nothing is built
    return true;
  }
  json* parent = build_stack_.back();
  json* slot = nullptr;
  if (parent->is_object()) {
    slot = &(*parent)[build_key_];
    *slot = std::move(v);
  } else {
    parent->push_back(std::move(v));
    slot = &parent->back();
  }
  if (container) {
    if (build_stack_.size() >= kMaxObservationDepth) {
      refused_ = true;
      reader_.reject_new(Reject::malformed, buf_.line(), fmt::format("an observation nested deeper than {} levels", kMaxObservationDepth));
      build_stack_.push_back(nullptr);
      return true;
    }
    (void)object;
    build_stack_.push_back(slot);
  }
  return true;
}

bool PostSax::close() {
  buf_.mark();
  if (skip_depth_ > 0) {
    --skip_depth_;
    return true;
  }
  if (building_) {
    build_stack_.pop_back();
    if (build_stack_.empty()) {
      building_ = false;
      if (refused_) observation_ = json();
      else observation_done();
    }
    return true;
  }
  const Frame frame = frames_.back();
  frames_.pop_back();
  if (frame.kind == Kind::post && !frame.has_observations) post_without_observations();
  return true;
}

void PostSax::observation_done() {
  reader_.observation(observation_, buf_.line());
  observation_ = json();
}

void PostSax::post_without_observations() { reader_.reject_new(Reject::malformed, buf_.line(), "a post without an observations array"); }

void PostSax::not_a_post(const char* what) { reader_.reject_new(Reject::malformed, buf_.line(), what); }

}  // namespace

Accounting read_recording(std::istream& in, const StationFrame& frame, const sim::StationMap& map,
                          std::string_view salt, const std::function<void(const Position&)>& on_position,
                          const ReadOptions& options) {
  return RecordingReader(in, frame, map, salt, on_position, options).run();
}

std::string describe(const RecordError& error, std::string_view source) {
  const std::string where = source.empty() ? fmt::format("line {}", error.line) : fmt::format("{}:{}", source, error.line);
  return fmt::format("{}: {} ({})", where, error.message, name_of(error.reason));
}

}  // namespace railsan::wifi
