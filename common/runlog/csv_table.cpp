#include "runlog/csv_table.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <system_error>

#include <fmt/format.h>

namespace railsan::runlog {
namespace fs = std::filesystem;

std::string csv_field(std::string_view text) {
  const bool plain = text.find_first_of(",\"\r\n") == std::string_view::npos &&
                     (text.empty() || (text.front() != ' ' && text.back() != ' '));
  if (plain) return std::string(text);
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + '"';
}

std::vector<std::string> parse_csv_line(std::string_view line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c != '"') {
        fields.back() += c;
      } else if (i + 1 < line.size() && line[i + 1] == '"') {
        fields.back() += '"';
        ++i;
      } else {
        quoted = false;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  if (quoted) throw RunFolderError("a CSV line ends inside a quoted field");
  return fields;
}

namespace csv_detail {
namespace {

// A field as an error message shows it: printable ASCII, at most 40 characters.
std::string shown(std::string_view text) {
  std::string out;
  for (char c : text.substr(0, 40)) {
    const auto u = static_cast<unsigned char>(c);
    out += (u >= 0x20 && u < 0x7f) ? std::string(1, c) : fmt::format("\\x{:02x}", u);
  }
  return text.size() > 40 ? out + "..." : out;
}

RunFolderError at(const fs::path& file, std::uint64_t line, const std::string& what) {
  return RunFolderError(fmt::format("{}:{}: {}", file.string(), line, what));
}

template <typename T>
bool parse_whole(std::string_view text, T& v) {
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, v);
  return ec == std::errc() && ptr == end && !text.empty();
}

std::string join(const std::vector<std::string_view>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) (out += i ? "," : "") += names[i];
  return out;
}

void check_header(const fs::path& file, std::string_view line, const std::vector<std::string_view>& names) {
  std::vector<std::string> got;
  try {
    got = parse_csv_line(line);
  } catch (const RunFolderError&) {
    got.clear();
  }
  std::string why;
  for (std::size_t i = 0; why.empty() && i < std::max(got.size(), names.size()); ++i) {
    if (i >= got.size()) why = fmt::format("column {} '{}' is missing", i + 1, names[i]);
    else if (i >= names.size()) why = fmt::format("column {} '{}' is not one of this version's", i + 1, shown(got[i]));
    else if (got[i] != names[i]) why = fmt::format("column {} is '{}', expected '{}'", i + 1, shown(got[i]), names[i]);
  }
  if (!why.empty()) {
    throw at(file, 1, fmt::format("not the header this version writes ({}); expected '{}'", why, join(names)));
  }
}

// Where the row starting at `pos` ends: its first line end outside double quotes (npos: none).
std::size_t row_end(const std::string& text, std::size_t pos) {
  bool quoted = false;
  for (std::size_t i = pos; i < text.size(); ++i) {
    if (text[i] == '"') quoted = !quoted;
    else if (text[i] == '\n' && !quoted) return i;
  }
  return std::string::npos;
}

std::string read_whole(const fs::path& file) {
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(file, ec);
  if (ec) throw RunFolderError(fmt::format("{}: cannot read: {}", file.string(), ec.message()));
  if (size > kMaxCsvBytes) {
    throw RunFolderError(fmt::format("{}: {} bytes, more than the {} a run file may have; not read", file.string(),
                                     size, kMaxCsvBytes));
  }
  std::ifstream in(file, std::ios::binary);
  std::string text(static_cast<std::size_t>(size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(size));
  if (in.bad() || (!in && !in.eof())) throw RunFolderError(fmt::format("{}: cannot read", file.string()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  return text;
}

}  // namespace

void append(std::string& out, int v, Decimals) { fmt::format_to(std::back_inserter(out), "{}", v); }
void append(std::string& out, std::uint32_t v, Decimals) { fmt::format_to(std::back_inserter(out), "{}", v); }
void append(std::string& out, std::uint64_t v, Decimals) { fmt::format_to(std::back_inserter(out), "{}", v); }
void append(std::string& out, bool v, Decimals) { out += v ? '1' : '0'; }
void append(std::string& out, const std::string& v, Decimals) { out += csv_field(v); }
void append(std::string& out, double v, Decimals d) {
  if (d == Decimals::fixed6) fmt::format_to(std::back_inserter(out), "{:.6f}", v);
  else if (std::isfinite(v)) fmt::format_to(std::back_inserter(out), "{:.9g}", v);
}

const char* parse(std::string_view text, int& v, Decimals) { return parse_whole(text, v) ? nullptr : "an integer"; }
const char* parse(std::string_view text, std::uint32_t& v, Decimals) {
  return parse_whole(text, v) ? nullptr : "a whole number from 0 to 4294967295";
}
const char* parse(std::string_view text, std::uint64_t& v, Decimals) {
  return parse_whole(text, v) ? nullptr : "a whole number from 0 to 18446744073709551615";
}
const char* parse(std::string_view text, bool& v, Decimals) {
  if (text != "0" && text != "1") return "0 or 1";
  v = text == "1";
  return nullptr;
}
const char* parse(std::string_view text, double& v, Decimals d) {
  if (d == Decimals::significant9 && text.empty()) {
    v = std::nan("");  // written for a value that is not finite
    return nullptr;
  }
  if (parse_whole(text, v)) return nullptr;
  return d == Decimals::fixed6 ? "a number" : "a number or empty";
}
const char* parse(std::string_view text, std::string& v, Decimals) {
  v = std::string(text);
  return nullptr;
}

std::uint64_t for_each_line(const fs::path& file, const std::vector<std::string_view>& names, LastLine last,
                            const LineHandler& handle) {
  const std::string text = read_whole(file);
  if (text.empty()) throw at(file, 1, fmt::format("the file is empty; expected the header '{}'", join(names)));
  std::uint64_t number = 1;  // of the line a row starts on; a quoted field may hold line ends
  for (std::size_t pos = 0; pos < text.size();) {
    const std::size_t end = row_end(text, pos);
    const std::string_view line(text.data() + pos, (end == std::string::npos ? text.size() : end) - pos);
    pos = end == std::string::npos ? text.size() : end + 1;
    const std::uint64_t at_line = number;
    number += 1 + static_cast<std::uint64_t>(std::count(line.begin(), line.end(), '\n'));
    if (end == std::string::npos) {
      if (last == LastLine::may_be_cut_off && at_line > 1) return at_line;
      throw at(file, at_line, "the line has no line end (or opens a quote it does not close): the file stops in the "
                              "middle of a row");
    }
    if (!line.empty() && line.back() == '\r') {
      throw at(file, at_line, "the line ends in CR LF; a run file's lines end in LF alone");
    }
    if (at_line == 1) {
      check_header(file, line, names);
      continue;
    }
    if (line.empty()) throw at(file, at_line, "an empty line");
    const std::vector<std::string> fields = parse_csv_line(line);  // its quotes are closed: row_end found them
    if (fields.size() < names.size()) {
      throw at(file, at_line, fmt::format("column '{}' is missing (the line has {} fields, the header {})",
                                          names[fields.size()], fields.size(), names.size()));
    }
    if (fields.size() > names.size()) {
      throw at(file, at_line, fmt::format("the line has {} fields, the header {}", fields.size(), names.size()));
    }
    handle(at_line, fields);
  }
  return 0;
}

void throw_bad_field(const fs::path& file, std::uint64_t line, const char* column, std::string_view text,
                     const char* expected) {
  throw at(file, line, fmt::format("column '{}' is '{}', not {}", column, shown(text), expected));
}

}  // namespace csv_detail
}  // namespace railsan::runlog
