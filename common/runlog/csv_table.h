#pragma once
// A run file's columns, declared once per file (runlog/rows.h): its header, the writing of a row
// and the reading of it back all come from that one list, so the writer and the readers cannot
// drift apart.
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace railsan::runlog {

class RunFolderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One CSV field (RFC 4180): as it is, or in double quotes (inner quotes doubled) when it holds a
// comma, a quote, a line break or leading/trailing blanks. Every text field of a run file goes
// through here, so that no text can split or forge a row.
std::string csv_field(std::string_view text);
// The fields of one CSV line, quotes undone: the inverse of joining csv_field()s with commas.
// Throws RunFolderError on an unterminated quote.
std::vector<std::string> parse_csv_line(std::string_view line);

// How a column's double is written: with 6 decimals (the run folder's own figures), or with 9
// significant digits and an empty field for a value that is not finite (an agent's loss before it
// has trained).
enum class Decimals { fixed6, significant9 };

template <typename Row>
struct Column {
  using Field = std::variant<int Row::*, std::uint32_t Row::*, std::uint64_t Row::*, bool Row::*, double Row::*,
                             std::string Row::*>;
  const char* name;
  Field field;
  Decimals decimals = Decimals::fixed6;
};

// A run file larger than this is refused before it is read (a million episodes take ~80 MB).
inline constexpr std::uintmax_t kMaxCsvBytes = std::uintmax_t{1} << 30;

// What a reader does with a last line that has no line end (the writer was killed in the middle
// of a row): refuse the file, or leave that row out.
enum class LastLine { must_be_complete, may_be_cut_off };

template <typename Row>
struct CsvRead {
  std::vector<Row> rows;
  std::uint64_t dropped_line = 0;  // the number of the cut-off last line left out; 0: none
};

namespace csv_detail {
void append(std::string& out, int v, Decimals);
void append(std::string& out, std::uint32_t v, Decimals);
void append(std::string& out, std::uint64_t v, Decimals);
void append(std::string& out, bool v, Decimals);
void append(std::string& out, double v, Decimals);
void append(std::string& out, const std::string& v, Decimals);
// Each parses the whole of `text` into `v`; nullptr when it did, else what the field should be.
const char* parse(std::string_view text, int& v, Decimals);
const char* parse(std::string_view text, std::uint32_t& v, Decimals);
const char* parse(std::string_view text, std::uint64_t& v, Decimals);
const char* parse(std::string_view text, bool& v, Decimals);
const char* parse(std::string_view text, double& v, Decimals);
const char* parse(std::string_view text, std::string& v, Decimals);

using LineHandler = std::function<void(std::uint64_t number, const std::vector<std::string>& fields)>;
// Reads `file`, checks its header line against `names`, and hands each data line to `handle` with
// exactly names.size() fields. Returns the number of a cut-off last line it left out (0: none).
// Throws RunFolderError naming the file and the line.
std::uint64_t for_each_line(const std::filesystem::path& file, const std::vector<std::string_view>& names,
                            LastLine last, const LineHandler& handle);
[[noreturn]] void throw_bad_field(const std::filesystem::path& file, std::uint64_t line, const char* column,
                                  std::string_view text, const char* expected);
}  // namespace csv_detail

template <typename Row, std::size_t N>
std::string header_of(const std::array<Column<Row>, N>& columns) {
  std::string out;
  for (std::size_t i = 0; i < N; ++i) (out += i ? "," : "") += columns[i].name;
  return out;
}

// One line of the file, without its line end.
template <typename Row, std::size_t N>
std::string format_row(const std::array<Column<Row>, N>& columns, const Row& row) {
  std::string out;
  for (std::size_t i = 0; i < N; ++i) {
    if (i) out += ',';
    std::visit([&](auto member) { csv_detail::append(out, row.*member, columns[i].decimals); }, columns[i].field);
  }
  return out;
}

// Every row of `file`. Throws RunFolderError naming the file, the line and the column of the first
// thing wrong: no file, more than kMaxCsvBytes, no header or another header, CR LF line ends, a
// line with too few or too many fields, a field that is not of its column's kind, a cut-off last
// line (unless `last` allows it).
template <typename Row, std::size_t N>
CsvRead<Row> read_table(const std::filesystem::path& file, const std::array<Column<Row>, N>& columns,
                        LastLine last) {
  std::vector<std::string_view> names;
  for (const auto& c : columns) names.emplace_back(c.name);
  CsvRead<Row> out;
  out.dropped_line = csv_detail::for_each_line(file, names, last, [&](std::uint64_t n, const std::vector<std::string>& f) {
    Row row{};
    for (std::size_t i = 0; i < N; ++i) {
      std::visit(
          [&](auto member) {
            if (const char* expected = csv_detail::parse(f[i], row.*member, columns[i].decimals)) {
              csv_detail::throw_bad_field(file, n, columns[i].name, f[i], expected);
            }
          },
          columns[i].field);
    }
    out.rows.push_back(std::move(row));
  });
  return out;
}

}  // namespace railsan::runlog
