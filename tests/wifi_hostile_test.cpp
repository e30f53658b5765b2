// Hostile WiFi recordings against the real railsan-wifi (issue 16): a generator of recordings with
// time anomalies, huge and tiny values, broken encodings and big files. Every case is replayed by
// the real binary and checked for: no hang (it ends within a generous bound), bounded memory (its
// peak RSS), exact accounting (read = used + rejected, by reason, as computed by hand here), the
// exit status (a recording with no usable record fails), and no raw device id in anything it
// wrote (stdout, its log, its report).
//
// The reduced set runs in the normal suite (a few seconds); the full set (big files: a 192 MB and a
// 300 MB JSON document, a 60 MB CSV, 17 MiB lines) runs with RAILSAN_HOSTILE_FULL=1, which
// tests/hostile_wifi/run.sh sets.
#include <sys/resource.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "dds/node.h"
#include "process_support.h"

// The cases below are aggregates that give only the fields they need; the rest keep their defaults.
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
// GCC 12 at -O3 warns falsely about the strings and maps of the big table of cases (its
// known -Wrestrict and -Wmaybe-uninitialized false positives in inlined std::string/std::map code).
#pragma GCC diagnostic ignored "-Wrestrict"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

namespace railsan::test {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Counts = std::map<std::string, std::uint64_t>;

// The binary under test: RAILSAN_WIFI_BIN when set (to check another build, such as the one before a
// fix), else this build's.
std::string wifi_bin() {
  const char* env = std::getenv("RAILSAN_WIFI_BIN");
  return env != nullptr && *env ? std::string(env) : bin("railsan-wifi");
}

// Under AddressSanitizer (tests/sanitize.sh) every process carries its shadow memory and a
// quarantine of freed blocks (256 MB by default, which tests/sanitize.sh keeps): the bounds on
// peak RSS are 4 times as large there, plus the quarantine. (The clean-clone CI run measured
// 516 MB for the 12 MB document and the 8.6 MB CSV against 4 x 120 MB.)
#if defined(__SANITIZE_ADDRESS__)
constexpr long kRssScale = 4;
constexpr long kRssSlackMb = 256;
#else
constexpr long kRssScale = 1;
constexpr long kRssSlackMb = 0;
#endif

bool full_set() {
  const char* env = std::getenv("RAILSAN_HOSTILE_FULL");
  return env != nullptr && std::string(env) == "1";
}

// ---------------------------------------------------------------- a small open station

// 20 x 20 cells of 1 m, all free, the map origin at (0, 0) and the WiFi frame the map's: a position
// is used exactly when 0 <= x, y < 20.
struct Station {
  fs::path map, station;
};

Station write_station(const fs::path& dir) {
  {
    std::ofstream pgm(dir / "open.pgm", std::ios::binary);
    pgm << "P5\n20 20\n255\n" << std::string(400, '\xfe');
  }
  std::ofstream(dir / "open.yaml") << "image: open.pgm\nresolution: 1.0\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                                      "occupied_thresh: 0.65\nfree_thresh: 0.196\n";
  std::ofstream(dir / "wifi.yaml") << "wifi:\n  origin_x_m: 0\n  origin_y_m: 0\n";
  return {dir / "open.yaml", dir / "wifi.yaml"};
}

// ---------------------------------------------------------------- running railsan-wifi

struct Outcome {
  bool finished = false;
  int status = -1;
  double seconds = 0.0;
  long max_rss_kb = 0;
  std::string out, log;
};

// Starts argv, calls `tick` every few milliseconds while it runs, and kills it (its whole process
// group) after `limit` (times RAILSAN_TEST_TIME_SCALE). wait4 gives the child's peak RSS.
Outcome run_bounded(std::vector<std::string> argv, const fs::path& dir, const std::string& name,
                    std::chrono::milliseconds limit, const std::function<void(pid_t)>& tick = {}) {
  const fs::path out_file = dir / (name + ".out"), log_file = dir / (name + ".log");
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    const int out = open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = open(log_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(out, STDOUT_FILENO);
    dup2(err, STDERR_FILENO);
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  Outcome o;
  const auto deadline = start + scaled(limit);
  int status = 0;
  rusage usage{};
  for (;;) {
    const pid_t r = wait4(pid, &status, WNOHANG, &usage);
    if (r == pid) {
      o.finished = true;
      break;
    }
    if (std::chrono::steady_clock::now() >= deadline) {
      kill(-pid, SIGKILL);
      wait4(pid, &status, 0, &usage);
      break;
    }
    if (tick) tick(pid);
    std::this_thread::sleep_for(5ms);
  }
  o.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  o.max_rss_kb = usage.ru_maxrss;
  o.out = read_file(out_file);
  o.log = read_file(log_file);
  return o;
}

// ---------------------------------------------------------------- the generator

std::string mac(std::uint64_t k) {
  char s[32];
  std::snprintf(s, sizeof s, "02:5e:%02x:%02x:%02x:%02x", static_cast<unsigned>((k >> 24) & 0xff),
                static_cast<unsigned>((k >> 16) & 0xff), static_cast<unsigned>((k >> 8) & 0xff), static_cast<unsigned>(k & 0xff));
  return s;
}

// What a case writes and what its ids were (a sample of them for the big files).
struct Ids {
  std::vector<std::string> raw;
  void add(const std::string& id) {
    if (raw.size() < 400) raw.push_back(id);
  }
};

struct Expected {
  std::uint64_t read = 0, used = 0;
  Counts rejected;
  int status = 0;                          // 1: no usable record
  std::optional<std::uint64_t> updates;    // when the case pins it
  std::optional<std::uint64_t> periods_skipped;
  std::vector<std::string> log_has;        // e.g. the line and field of an error
};

struct Case {
  std::string name;
  std::string file;  // its name, which tells the format only to the reader of this test
  std::function<void(std::ostream&, Ids&)> write;
  Expected expect;
  bool full_only = false;
  std::vector<std::string> extra_args;
  std::chrono::milliseconds limit = 20s;
  long max_rss_mb = 120;
};

const char* kHeader = "timestamp,id,x,y,accuracy\n";

void csv(std::ostream& o, Ids& ids, const std::string& time, const std::string& id, const std::string& x,
         const std::string& y, const std::string& accuracy = "3") {
  ids.add(id);
  o << time << ',' << id << ',' << x << ',' << y << ',' << accuracy << '\n';
}

std::string observation(const std::string& id, const std::string& epoch, double x, double y) {
  return R"({"clientMac": ")" + id + R"(", "seenEpoch": )" + epoch + R"(, "location": {"x": )" + std::to_string(x) +
         R"(, "y": )" + std::to_string(y) + R"(, "unc": 3}})";
}
std::string post(const std::string& id, const std::string& epoch, double x, double y) {
  return R"({"version": "2.0", "data": {"observations": [)" + observation(id, epoch, x, y) + "]}}";
}

// A pretty document of n observations, 100 people a second from 1700000000, all on the station.
void big_document(std::ostream& o, Ids& ids, std::uint64_t n) {
  o << "{\n  \"version\": \"2.0\",\n  \"data\": {\n    \"observations\": [\n";
  for (std::uint64_t k = 0; k < n; ++k) {
    const std::string id = mac(k);
    ids.add(id);
    o << (k ? ",\n      " : "      ")
      << observation(id, std::to_string(1700000000 + k / 100), static_cast<double>(k % 20) + 0.5,
                     static_cast<double>((k / 20) % 20) + 0.5);
  }
  o << "\n    ]\n  }\n}\n";
}

void big_csv(std::ostream& o, Ids& ids, std::uint64_t n) {
  o << kHeader;
  for (std::uint64_t k = 0; k < n; ++k) {
    char time[32];
    std::snprintf(time, sizeof time, "%llu.%02llu", static_cast<unsigned long long>(1700000000 + k / 100),
                  static_cast<unsigned long long>(k % 100));
    csv(o, ids, time, mac(k),
        std::to_string(k % 20) + ".5", std::to_string((k / 20) % 20) + ".5");
  }
}

std::string random_bytes(std::size_t n, std::uint64_t seed) {
  std::string s(n, '\0');
  for (auto& c : s) {
    seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
    c = static_cast<char>(seed >> 56);
  }
  return s;
}

std::vector<Case> cases() {
  std::vector<Case> all;
  // ---- time anomalies
  auto zero_then_unix = [](std::ostream& o, Ids& ids) {
    o << kHeader;
    csv(o, ids, "0", mac(0), "5.5", "5.5");
    for (int k = 0; k < 100; ++k) csv(o, ids, std::to_string(1700000000 + k), mac(k + 1), std::to_string(k % 20) + ".5", "10.5");
  };
  // Updates at 0, 15, 30, 45 hold the person seen at 0; the one at 60 is empty (that person is out
  // of the 60 s window), so the empty periods from 75 to 1699999995 are skipped: 113 333 329 of
  // them. Then 1700000010, ...25, 40, 55, 70, 85, and the last one at ...100: 12 updates.
  all.push_back({"zero_then_unix_time", "t.csv", zero_then_unix, {101, 101, {}, 0, 12, 113333329}});
  all.push_back({"zero_then_unix_time_paced", "t.csv", zero_then_unix, {101, 101, {}, 0, 12, 113333329}, false,
                 {"--speed", "1000"}});
  all.push_back({"jump_to_1e18", "t.csv",
                 [](std::ostream& o, Ids& ids) {
                   o << kHeader;
                   for (int k = 0; k < 5; ++k) csv(o, ids, std::to_string(1000 + k), mac(k), "1.5", "1.5");
                   csv(o, ids, "1e18", mac(5), "1.5", "1.5");
                   for (int k = 0; k < 5; ++k) csv(o, ids, std::to_string(1010 + k), mac(6 + k), "2.5", "1.5");
                 },
                 {11, 10, {{"time_out_of_range", 1}}, 0, 2, std::nullopt, {"t.csv:7: timestamp 1e+18 s is out of range"}}});
  all.push_back({"times_out_of_range_and_not_numbers", "t.csv",
                 [](std::ostream& o, Ids& ids) {
                   o << kHeader;
                   int k = 0;
                   for (const char* t : {"-1", "nan", "inf", "5e9", "1e400", "9999-01-01T00:00:00Z", "2024-01-01T00:00:00Z",
                                         "1970-01-01T00:00:00Z", "2024-01-01T00:00:15Z"}) {
                     csv(o, ids, t, mac(k++), "1.5", "1.5");
                   }
                 },
                 {9, 2, {{"time_out_of_range", 3}, {"not_a_number", 2}, {"malformed", 1}, {"out_of_order", 1}}}});
  all.push_back({"far_future_then_present", "t.csv",
                 [](std::ostream& o, Ids& ids) {
                   o << kHeader;
                   csv(o, ids, "4000000000", mac(0), "1.5", "1.5");
                   for (int k = 0; k < 50; ++k) csv(o, ids, std::to_string(1700000000 + k), mac(k + 1), "1.5", "1.5");
                 },
                 {51, 1, {{"out_of_order", 50}}, 0, 1}});
  // ---- huge and tiny values
  all.push_back({"accuracy_1e308", "a.csv",
                 [](std::ostream& o, Ids& ids) {
                   o << kHeader;
                   csv(o, ids, "10", mac(0), "5.5", "5.5");
                   csv(o, ids, "10", mac(1), "5.6", "5.5", "1e308");
                   csv(o, ids, "11", mac(2), "6.5", "5.5");
                   csv(o, ids, "11", mac(3), "5.7", "5.5", "1e308");
                   csv(o, ids, "12", mac(4), "7.5", "5.5");
                 },
                 {5, 3, {{"accuracy_out_of_range", 2}}, 0, std::nullopt, std::nullopt, {"a.csv:3: accuracy 1e+308 m"}}});
  all.push_back({"huge_and_tiny_coordinates", "c.csv",
                 [](std::ostream& o, Ids& ids) {
                   o << kHeader;
                   csv(o, ids, "1", mac(0), "1e308", "5");
                   csv(o, ids, "2", mac(1), "-1e308", "5");
                   csv(o, ids, "3", mac(2), "5e-324", "5e-324");  // used: the lower-left cell
                   csv(o, ids, "4", mac(3), "19.999999", "0");    // used
                   csv(o, ids, "5", mac(4), "20", "5");           // the map ends at 20
                   csv(o, ids, "6", mac(5), "1e-400", "5");       // below the smallest double
                   csv(o, ids, "7", mac(6), "5", "-0.0");         // used
                   csv(o, ids, "8", mac(7), "nan", "5");
                 },
                 {8, 3, {{"outside_station", 3}, {"malformed", 1}, {"not_a_number", 1}}}});
  all.push_back({"huge_id", "i.csv",
                 [](std::ostream& o, Ids& ids) {
                   o << kHeader;
                   csv(o, ids, "1", mac(0) + std::string(100000, 'f'), "1.5", "1.5");
                   csv(o, ids, "2", mac(1), "1.5", "1.5");
                 },
                 {2, 2, {}}});
  all.push_back({"nul_and_carriage_returns", "n.csv",
                 [](std::ostream& o, Ids& ids) {
                   o << kHeader;
                   csv(o, ids, "1", mac(0) + std::string(1, '\0'), "1.5", "1.5");  // an id with a NUL: an id
                   csv(o, ids, "2", mac(1), std::string("1.\0" "5", 4), "1.5");       // a NUL in a number
                   ids.add(mac(2));
                   o << "3," << mac(2) << ",1.5,1.5,3\r\n";
                 },
                 {3, 2, {{"malformed", 1}}}});
  all.push_back({"bom_and_crlf", "b.csv",
                 [](std::ostream& o, Ids& ids) {
                   o << "\xEF\xBB\xBFtimestamp,id,x,y,accuracy\r\n";
                   for (int k = 0; k < 3; ++k) {
                     ids.add(mac(k));
                     o << 1 + k << ',' << mac(k) << ",1.5,1.5,3\r\n";
                   }
                 },
                 {3, 3, {}}});
  // ---- broken encodings and unusable recordings
  all.push_back({"utf16", "u.csv",
                 [](std::ostream& o, Ids& ids) {
                   ids.add(mac(0));
                   const std::string text = std::string(kHeader) + "1," + mac(0) + ",1.5,1.5,3\n";
                   o << "\xFF\xFE";
                   for (char c : text) o << c << '\0';
                 },
                 {1, 0, {{"unknown_format", 1}}, 1}});
  all.push_back({"random_bytes", "r.bin", [](std::ostream& o, Ids&) { o << 'x' << random_bytes(65536, 7); },
                 {1, 0, {{"unknown_format", 1}}, 1}});
  all.push_back({"brace_then_random_bytes", "r.json", [](std::ostream& o, Ids&) { o << "{x" << random_bytes(65536, 8); },
                 {1, 0, {{"malformed", 1}}, 1}});
  all.push_back({"header_missing_a_column", "h.csv",
                 [](std::ostream& o, Ids& ids) {
                   ids.add(mac(0));
                   o << "timestamp,id,x,y\n1," << mac(0) << ",1.5,1.5\n";
                 },
                 {1, 0, {{"unknown_format", 1}}, 1, std::nullopt, std::nullopt, {"h.csv:1: the CSV header has no column 'accuracy'"}}});
  all.push_back({"empty", "e.csv", [](std::ostream&, Ids&) {}, {0, 0, {}, 1, std::nullopt, std::nullopt, {"no usable record"}}});
  all.push_back({"blank_lines_only", "e.csv", [](std::ostream& o, Ids&) { o << "\n \n\t\r\n"; }, {0, 0, {}, 1}});
  all.push_back({"every_record_outside", "o.csv",
                 [](std::ostream& o, Ids& ids) {
                   o << kHeader;
                   for (int k = 0; k < 10; ++k) csv(o, ids, std::to_string(k), mac(k), "100", "1.5");
                 },
                 {10, 0, {{"outside_station", 10}}, 1, std::nullopt, std::nullopt, {"no usable record", "o.csv:2: position"}}});
  all.push_back({"json_lines_first_two_broken", "l.json",
                 [](std::ostream& o, Ids& ids) {
                   o << R"({"data": {"observations": [{"clientMac": ")" << mac(0) << "\", \"seenEp\n";
                   o << "{\"data\": garbage\n";
                   for (int k = 1; k <= 3; ++k) {
                     ids.add(mac(k));
                     o << post(mac(k), std::to_string(1700000000 + k), 1.5, 1.5) << "\n";
                   }
                 },
                 {5, 3, {{"malformed", 2}}, 0, std::nullopt, std::nullopt, {"l.json:1: column", "l.json:2: column"}}});
  all.push_back({"pretty_document_with_an_invalid_byte", "p.json",
                 [](std::ostream& o, Ids& ids) {
                   o << "{\n  \"data\": {\n    \"observations\": [\n";
                   for (int k = 0; k < 4; ++k) {
                     ids.add(mac(k));
                     o << (k ? ",\n" : "") << "      " << observation(k == 2 ? mac(k) + "\xff" : mac(k), std::to_string(10 + k), 1.5, 1.5);
                   }
                   o << "\n    ]\n  }\n}\n";
                 },
                 {3, 2, {{"malformed", 1}}, 0, std::nullopt, std::nullopt, {"p.json:6: column", "ill-formed UTF-8"}}});
  all.push_back({"pretty_document_cut_short", "p.json",
                 [](std::ostream& o, Ids& ids) {
                   ids.add(mac(0));
                   ids.add(mac(1));
                   o << "{\n \"data\": {\"observations\": [\n  " << observation(mac(0), "1", 1.5, 1.5) << ",\n  {\"clientMac\": \""
                     << mac(1) << "\", \"seenEp";
                 },
                 {2, 1, {{"truncated", 1}}}});
  all.push_back({"deeply_nested_observation", "d.json",
                 [](std::ostream& o, Ids& ids) {
                   ids.add(mac(0));
                   o << "{\n\"data\": {\"observations\": [\n" << observation(mac(0), "1", 1.5, 1.5) << ",\n"
                     << std::string(100000, '[') << std::string(100000, ']') << "\n]}\n}\n";
                 },
                 {2, 1, {{"malformed", 1}}}});
  all.push_back({"deeply_nested_json_line", "d.json",
                 [](std::ostream& o, Ids& ids) {
                   ids.add(mac(0));
                   o << post(mac(0), "1", 1.5, 1.5) << "\n{\"data\": {\"observations\": [" << std::string(100000, '[')
                     << std::string(100000, ']') << "]}}\n";
                 },
                 {2, 1, {{"malformed", 1}}}});
  // ---- big files; the reduced set has smaller ones of the same kind
  all.push_back({"document_of_100k_observations", "big.json", [](std::ostream& o, Ids& ids) { big_document(o, ids, 100000); },
                 {100000, 100000, {}}});
  all.push_back({"csv_of_200k_records", "big.csv", [](std::ostream& o, Ids& ids) { big_csv(o, ids, 200000); },
                 {200000, 200000, {}}});
  // 192 MB: the document that took 1.1 GB; 300 MB: beyond the 256 MiB a document could have.
  all.push_back({"document_of_192_MB", "big.json", [](std::ostream& o, Ids& ids) { big_document(o, ids, 1575000); },
                 {1575000, 1575000, {}}, true, {}, 300s, 200});
  all.push_back({"document_of_300_MB", "big.json", [](std::ostream& o, Ids& ids) { big_document(o, ids, 2460000); },
                 {2460000, 2460000, {}}, true, {}, 400s, 200});
  all.push_back({"csv_of_60_MB", "big.csv", [](std::ostream& o, Ids& ids) { big_csv(o, ids, 1500000); },
                 {1500000, 1500000, {}}, true, {}, 300s, 200});
  all.push_back({"csv_line_of_17_MiB", "long.csv",
                 [](std::ostream& o, Ids& ids) {
                   o << kHeader;
                   csv(o, ids, "1", mac(0), "1.5", "1.5");
                   csv(o, ids, "2", mac(1), "1.5", "1.5", "3" + std::string(17u << 20, ' '));
                   csv(o, ids, "3", mac(2), "1.5", "1.5");
                 },
                 {3, 2, {{"too_large", 1}}}, true, {}, 60s, 200});
  all.push_back({"json_line_of_17_MiB", "long.json",
                 [](std::ostream& o, Ids& ids) {
                   for (int k = 0; k < 3; ++k) {
                     ids.add(mac(k));
                     o << post(mac(k), std::to_string(1 + k), 1.5, 1.5) << (k == 1 ? std::string(17u << 20, ' ') : "") << "\n";
                   }
                 },
                 {3, 2, {{"too_large", 1}}}, true, {}, 60s, 200});
  all.push_back({"json_string_of_40_MiB", "long.json",
                 [](std::ostream& o, Ids& ids) {
                   ids.add(mac(0));
                   o << "{\n\"data\": {\"observations\": [\n" << observation(mac(0), "1", 1.5, 1.5) << ",\n"
                     << observation(mac(1) + std::string(40u << 20, 'f'), "2", 1.5, 1.5) << ",\n"
                     << observation(mac(2), "3", 1.5, 1.5) << "\n]}\n}\n";
                 },
                 {2, 1, {{"too_large", 1}}}, true, {}, 60s, 200});
  return all;
}

// Every form in which a raw id could leak: as written, in other cases, without colons.
std::vector<std::string> leak_forms(const std::string& raw) {
  std::string lower = raw, upper = raw, bare;
  for (auto& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (auto& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  for (char c : lower)
    if (c != ':') bare += c;
  return {raw, lower, upper, bare};
}

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class HostileRecording : public ::testing::TestWithParam<Case> {};

TEST_P(HostileRecording, EndsInBoundedTimeAndMemoryAccountsExactlyAndLeaksNoId) {
  const Case& c = GetParam();
  if (c.full_only && !full_set()) GTEST_SKIP() << "the full set only (tests/hostile_wifi/run.sh)";
  ShmGuard shm;
  ScratchDir dir("railsan_wifi_hostile");
  const Station station = write_station(dir.path());
  const fs::path recording = dir / c.file;
  Ids ids;
  {
    std::ofstream out(recording, std::ios::binary);
    c.write(out, ids);
  }
  const fs::path report = dir / "report.json";
  std::vector<std::string> args{wifi_bin(), "replay", recording.string(), "--map", station.map.string(), "--station",
                                station.station.string(), "--linger-s", "0", "--domain", std::to_string(test_domain(60)),
                                "--report", report.string()};
  if (std::find(c.extra_args.begin(), c.extra_args.end(), "--speed") == c.extra_args.end()) {
    args.insert(args.end(), {"--speed", "0"});  // as fast as it can be read, unless the case paces it
  }
  args.insert(args.end(), c.extra_args.begin(), c.extra_args.end());
  const Outcome o = run_bounded(args, dir.path(), "wifi", c.limit);
  RecordProperty("seconds", std::to_string(o.seconds));
  RecordProperty("max_rss_kb", std::to_string(o.max_rss_kb));
  std::printf("[ figures  ] %s: %.2f s, max RSS %ld MB, file %.1f MB\n", c.name.c_str(), o.seconds, o.max_rss_kb / 1024,
              static_cast<double>(fs::file_size(recording)) / 1e6);
  ASSERT_TRUE(o.finished) << c.name << ": still running after " << o.seconds << " s (a hang); the end of its log:\n"
                          << o.log.substr(o.log.size() > 2000 ? o.log.size() - 2000 : 0);
  EXPECT_EQ(o.status, c.expect.status) << o.log.substr(0, 4000);
  EXPECT_LT(o.max_rss_kb, (c.max_rss_mb * kRssScale + kRssSlackMb) * 1024)
      << c.name << ": peak RSS " << o.max_rss_kb / 1024 << " MB";

  ASSERT_TRUE(fs::exists(report)) << o.log.substr(0, 4000);
  const std::string report_text = read_file(report);
  const auto r = nlohmann::json::parse(report_text);
  const Counts rejected = r["rejected"].get<Counts>();
  EXPECT_EQ(r["read"].get<std::uint64_t>(), c.expect.read);
  EXPECT_EQ(r["used"].get<std::uint64_t>(), c.expect.used);
  EXPECT_EQ(rejected, c.expect.rejected);
  std::uint64_t by_reason = 0;
  for (const auto& [why, n] : rejected) by_reason += n;
  EXPECT_EQ(r["rejected_total"].get<std::uint64_t>(), by_reason);
  EXPECT_EQ(r["read"].get<std::uint64_t>(), r["used"].get<std::uint64_t>() + by_reason);
  if (c.expect.updates) {
    EXPECT_EQ(r["updates"].get<std::uint64_t>(), *c.expect.updates);
  }
  if (c.expect.periods_skipped) {
    EXPECT_EQ(r.value("periods_skipped", std::uint64_t{0}), *c.expect.periods_skipped);
  }
  for (const auto& text : c.expect.log_has) EXPECT_NE(o.log.find(text), std::string::npos) << text << " not in:\n" << o.log.substr(0, 4000);

  const std::string everything = o.out + o.log + report_text;
  for (const auto& raw : ids.raw) {
    for (const auto& form : leak_forms(raw)) {
      ASSERT_EQ(everything.find(form), std::string::npos) << c.name << ": a raw id was written out";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Generated, HostileRecording, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& param) { return param.param.name; });

// ---------------------------------------------------------------- railsan-wifi's own boundary

class RailsanWifi : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = std::make_unique<ScratchDir>("railsan_wifi_boundary");
    dir_ = scratch_->path();
    station_ = write_station(dir_);
  }
  std::vector<std::string> replay_args(const fs::path& recording, const std::vector<std::string>& more = {}) {
    std::vector<std::string> a{wifi_bin(), "replay", recording.string(), "--map", station_.map.string(), "--station",
                               station_.station.string(), "--linger-s", "0", "--domain", std::to_string(test_domain(70))};
    a.insert(a.end(), more.begin(), more.end());
    return a;
  }
  std::unique_ptr<ScratchDir> scratch_;
  fs::path dir_;
  Station station_;
};

// Issue 16 item 7: after SIGINT railsan-wifi read on to the end of its input (5 s on 50 MB), and
// counted as used records that no update ever carried.
TEST_F(RailsanWifi, ASigintMidReplayEndsTheReadingAndCountsWhatWasNotPublished) {
  ShmGuard shm;
  // 1000 people at t = 0, then 200 000 records at t = 20. The update at 0 carries the first 1000;
  // the record at 20 is read, then the update at 15 waits 15 s (--speed 1): SIGINT comes then.
  const fs::path recording = dir_ / "day.csv";
  {
    std::ofstream o(recording);
    Ids ids;
    o << kHeader;
    for (int k = 0; k < 1000; ++k) csv(o, ids, "0", mac(k), std::to_string(k % 20) + ".5", std::to_string((k / 20) % 20) + ".5");
    for (int k = 0; k < 200000; ++k) csv(o, ids, "20", mac(1000 + k), "1.5", "1.5");
  }
  bool sent = false;
  const Outcome o = run_bounded(replay_args(recording, {"--speed", "1", "--report", (dir_ / "report.json").string()}), dir_,
                                "wifi", 60s, [&](pid_t pid) {
                                  if (!sent && contains(dir_ / "wifi.log", "update 1 ")) {
                                    kill(pid, SIGINT);
                                    sent = true;
                                  }
                                });
  ASSERT_TRUE(sent) << o.log;
  ASSERT_TRUE(o.finished);
  EXPECT_EQ(o.status, 130) << o.log;
  ASSERT_TRUE(fs::exists(dir_ / "report.json")) << o.log;
  const auto r = nlohmann::json::parse(read_file(dir_ / "report.json"));
  EXPECT_EQ(r["read"], 1001);
  EXPECT_EQ(r["used"], 1000);
  EXPECT_EQ(r["rejected"], (nlohmann::json{{"not_published", 1}}));
  EXPECT_EQ(r["updates"], 1);
  EXPECT_EQ(r.value("stopped", false), true);
}

// Issue 16 item 13: a directory opened as a recording read nothing and the replay exited 0.
TEST_F(RailsanWifi, ADirectoryOrADeviceIsRefusedAsARecording) {
  ShmGuard shm;
  for (const std::string& path : {dir_.string(), std::string("/dev/zero")}) {
    const Outcome o = run_bounded(replay_args(path, {"--speed", "0"}), dir_, "wifi", 20s);
    ASSERT_TRUE(o.finished) << path;
    EXPECT_EQ(o.status, 1) << path << ": " << o.log;
    EXPECT_NE(o.log.find(path + ": not a recording"), std::string::npos) << o.log;
    EXPECT_EQ(o.out, "") << path;
  }
}

// Issue 16 item 13: a --report path in a missing folder failed only after the whole replay, with a
// raw filesystem error.
TEST_F(RailsanWifi, AReportInAMissingFolderIsRefusedBeforeTheReplay) {
  ShmGuard shm;
  const fs::path recording = dir_ / "day.csv";
  {
    std::ofstream o(recording);
    Ids ids;
    o << kHeader;
    for (int k = 0; k < 100; ++k) csv(o, ids, std::to_string(k), mac(k), "1.5", "1.5");
  }
  const fs::path report = dir_ / "no-such-folder" / "report.json";
  const Outcome o = run_bounded(replay_args(recording, {"--speed", "0", "--report", report.string()}), dir_, "wifi", 20s);
  ASSERT_TRUE(o.finished);
  EXPECT_EQ(o.status, 1) << o.log;
  EXPECT_NE(o.log.find("--report " + report.string() + ": the folder " + (dir_ / "no-such-folder").string() + " does not exist"),
            std::string::npos)
      << o.log;
  EXPECT_EQ(o.log.find("update 1"), std::string::npos) << "the replay ran before the report path was checked:\n" << o.log;
}

// Valid input gives what it gave before issue 16: every cluster of every update of the shipped
// sample, as published, against tests/hostile_wifi/sample-clusters.txt: the clusters that the
// reader and updater before issue 16's change made of it with the salt "golden".
// RAILSAN_WRITE_GOLDEN=1 writes the file from this build instead.
TEST_F(RailsanWifi, TheShippedSampleGivesTheSameClustersAsBefore) {
  ShmGuard shm;
  const int domain = test_domain(75);
  std::mutex mutex;
  std::map<std::uint64_t, std::string> updates;
  dds::Node node(domain, "wifi-golden-listener", [](const std::string&) {});
  dds::Reader<dds::topics::Clusters> reader(node, [&](msg::ClusterObservation&& o, const auto&) {
    char line[160];
    std::snprintf(line, sizeof line, "update %llu at %.17g: %zu clusters\n", static_cast<unsigned long long>(o.seq()), o.time_s(),
                  o.clusters().size());
    std::string text = line;
    for (const auto& k : o.clusters()) {
      std::snprintf(line, sizeof line, "  %.17g %.17g %.17g %u\n", k.x_m(), k.y_m(), k.radius_m(), k.people());
      text += line;
    }
    std::lock_guard<std::mutex> lock(mutex);
    updates[o.seq()] = text;
  });
  const fs::path sample = fs::path(RAILSAN_SOURCE_DATA_DIR) / "maps" / "termini" / "wifi-sample.csv";
  // The real station, at 50x (an update every 0.3 s), so that the listener gets every update.
  // The golden file's salt: the ids' order decides the order of the sums behind each centre.
  std::ofstream(dir_ / "salt") << "golden\n";
  const Outcome o = run_bounded({wifi_bin(), "replay", sample.string(), "--speed", "50", "--linger-s", "1", "--domain",
                                 std::to_string(domain), "--report", (dir_ / "report.json").string(), "--salt-file",
                                 (dir_ / "salt").string()},
                                dir_, "wifi", 60s);
  ASSERT_TRUE(o.finished);
  ASSERT_EQ(o.status, 0) << o.log;
  EXPECT_EQ(o.out, "read 1890, used 1507, rejected 383 (in_obstacle 377, outside_station 6)\n");
  EXPECT_EQ(read_file(dir_ / "report.json"),
            "{\n  \"read\": 1890,\n  \"rejected\": {\n    \"in_obstacle\": 377,\n    \"outside_station\": 6\n  },\n"
            "  \"rejected_total\": 383,\n  \"updates\": 21,\n  \"used\": 1507\n}\n");
  const fs::path golden = fs::path(RAILSAN_SOURCE_DATA_DIR) / "tests" / "hostile_wifi" / "sample-clusters.txt";
  std::lock_guard<std::mutex> lock(mutex);
  if (const char* env = std::getenv("RAILSAN_WRITE_GOLDEN"); env && std::string(env) == "1") {
    ASSERT_EQ(updates.size(), 21u);
    std::ofstream out(golden);
    for (const auto& [seq, text] : updates) out << text;
  }
  // The golden updates by seq. The first updates go out as soon as the replay starts, possibly
  // before the listener has matched (the writer keeps the latest only; on a loaded host discovery
  // can take a second or more): from the first one received on, every one must have arrived, the
  // first no later than the twelfth (3.6 s in); every one that arrived must be the golden one, byte
  // for byte.
  std::map<std::uint64_t, std::string> expected;
  for (const auto& line : split_lines(read_file(golden))) {
    if (line.rfind("update ", 0) == 0) expected[std::stoull(line.substr(7))] = "";
    ASSERT_FALSE(expected.empty());
    expected.rbegin()->second += line + "\n";
  }
  ASSERT_EQ(expected.size(), 21u);
  ASSERT_FALSE(updates.empty()) << "no update arrived";
  EXPECT_LE(updates.begin()->first, 12u) << "the listener matched only at update " << updates.begin()->first;
  for (std::uint64_t seq = updates.begin()->first; seq <= 21; ++seq) {
    EXPECT_TRUE(updates.count(seq)) << "update " << seq << " did not arrive";
  }
  for (const auto& [seq, text] : updates) EXPECT_EQ(text, expected[seq]) << "update " << seq;
}

}  // namespace
}  // namespace railsan::test
