// railsan-dashboard against a real run: a real railsan-server and greedy railsan-agents on Termini
// over real DDS (shared memory), the real railsan-dashboard beside them, and cpp-httplib's client.
// What the dashboard shows must be what the run folder says, its metrics must parse, and hostile
// HTTP clients must neither change the run nor stop the dashboard answering.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include <cerrno>
#include <atomic>
#include <chrono>
#include <deque>
#include <cmath>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "process_support.h"

namespace railsan::test {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

const std::string kProfile =
    "FASTRTPS_DEFAULT_PROFILES_FILE=" + std::string(RAILSAN_SOURCE_DATA_DIR) + "/deploy/fastdds/shm.xml";
constexpr int kMaxStreams = 3;

// One sample line of Prometheus's text format: name{labels} value.
struct Sample {
  std::string name;
  std::map<std::string, std::string> labels;
  double value = 0.0;
};
// Families with their TYPE; samples in order. A parser of the 0.0.4 format written for this test
// (independent of the dashboard's writer): every line is a comment (# HELP / # TYPE name type), or
// a sample whose name is a valid metric name, whose labels are name="value" pairs and whose value
// is a float (NaN, +Inf, -Inf allowed). Any other line fails the test.
struct Exposition {
  std::map<std::string, std::string> types;
  std::map<std::string, std::string> help;
  std::vector<Sample> samples;

  double value(const std::string& name, const std::map<std::string, std::string>& labels = {}) const {
    for (const Sample& s : samples) {
      if (s.name == name && s.labels == labels) return s.value;
    }
    ADD_FAILURE() << "no sample " << name;
    return std::nan("");
  }
  std::vector<Sample> all(const std::string& name) const {
    std::vector<Sample> out;
    for (const Sample& s : samples) {
      if (s.name == name) out.push_back(s);
    }
    return out;
  }
};

Exposition parse_exposition(const std::string& text) {
  Exposition e;
  static const std::regex kName("[a-zA-Z_:][a-zA-Z0-9_:]*");
  static const std::regex kType("# TYPE ([a-zA-Z_:][a-zA-Z0-9_:]*) (counter|gauge|histogram|summary|untyped)");
  static const std::regex kHelp("# HELP ([a-zA-Z_:][a-zA-Z0-9_:]*) (.+)");
  static const std::regex kLabel("([a-zA-Z_][a-zA-Z0-9_]*)=\"((?:[^\"\\\\]|\\\\.)*)\"(,|$)");
  EXPECT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n') << "the exposition must end with a newline";
  for (const std::string& line : split_lines(text)) {
    std::smatch m;
    if (line.rfind("# TYPE", 0) == 0) {
      EXPECT_TRUE(std::regex_match(line, m, kType)) << line;
      EXPECT_FALSE(e.types.count(m[1])) << "TYPE twice: " << line;
      e.types[m[1]] = m[2];
      continue;
    }
    if (line.rfind("# HELP", 0) == 0) {
      EXPECT_TRUE(std::regex_match(line, m, kHelp)) << line;
      e.help[m[1]] = m[2];
      continue;
    }
    Sample s;
    const std::size_t brace = line.find('{'), space = line.rfind(' ');
    if (space == std::string::npos) {
      ADD_FAILURE() << "not a sample line: " << line;
      continue;
    }
    s.name = line.substr(0, std::min(brace, space));
    EXPECT_TRUE(std::regex_match(s.name, kName)) << line;
    if (brace != std::string::npos && brace < space) {
      const std::size_t close = line.rfind('}');
      if (close == std::string::npos) {
        ADD_FAILURE() << "labels not closed: " << line;
        continue;
      }
      std::string labels = line.substr(brace + 1, close - brace - 1);
      for (std::sregex_iterator it(labels.begin(), labels.end(), kLabel), end; it != end; ++it) s.labels[(*it)[1]] = (*it)[2];
      EXPECT_FALSE(s.labels.empty()) << line;
    }
    const std::string v = line.substr(space + 1);
    if (v == "NaN") {
      s.value = std::nan("");
    } else if (v == "+Inf" || v == "-Inf") {
      s.value = v[0] == '+' ? INFINITY : -INFINITY;
    } else {
      std::size_t used = 0;
      s.value = std::stod(v, &used);
      EXPECT_EQ(used, v.size()) << line;
    }
    e.samples.push_back(s);
  }
  // Every sample belongs to a family declared before it (histograms: name_bucket, _sum, _count).
  for (const Sample& s : e.samples) {
    std::string family = s.name;
    for (const char* suffix : {"_bucket", "_sum", "_count"}) {
      const std::string sx(suffix);
      if (!e.types.count(family) && family.size() > sx.size() && family.compare(family.size() - sx.size(), sx.size(), sx) == 0) {
        family = family.substr(0, family.size() - sx.size());
      }
    }
    EXPECT_TRUE(e.types.count(family)) << s.name << " has no TYPE";
    EXPECT_TRUE(e.help.count(family)) << s.name << " has no HELP";
    if (e.types[family] == "counter") {
      EXPECT_TRUE(family.size() > 6 && family.compare(family.size() - 6, 6, "_total") == 0) << family;
    }
  }
  return e;
}

// A CSV file of the run folder as rows of fields, header dropped.
std::vector<std::vector<std::string>> csv_rows(const fs::path& file) {
  std::vector<std::vector<std::string>> rows;
  const auto lines = split_lines(read_file(file));
  for (std::size_t i = 1; i < lines.size(); ++i) rows.push_back(split_csv(lines[i]));
  return rows;
}

// The CSVs keep 6 decimals.
constexpr double kCsvTolerance = 1.5e-6;

class Dashboard : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = std::make_unique<ScratchDir>("railsan_dash");
    dir_ = scratch_->path();
  }
  void TearDown() override {
    dashboard_.reset();
    scratch_.reset();
  }

  std::unique_ptr<Process> server(int domain, const std::string& out, int episodes = 2, int max_steps = 60) {
    return std::make_unique<Process>(
        std::vector<std::string>{bin("railsan-server"), "--domain", std::to_string(domain), "--map", default_map(), "--out",
                                 (dir_ / out).string(), "--agents", "2", "--episodes", std::to_string(episodes), "--seed",
                                 "7", "--set", "episode.max_steps=" + std::to_string(max_steps), "--frame-every", "0",
                                 "--join-timeout", join_timeout(), "--progress"},
        dir_ / (out + ".out"), dir_ / (out + ".log"), std::vector<std::string>{kProfile});
  }
  std::unique_ptr<Process> agent(int domain, int id, const std::string& tag) {
    return std::make_unique<Process>(
        std::vector<std::string>{bin("railsan-agent"), "--id", std::to_string(id), "--domain", std::to_string(domain),
                                 "--policy", "greedy"},
        dir_ / (tag + "-agent" + std::to_string(id) + ".out"), dir_ / (tag + "-agent" + std::to_string(id) + ".log"),
        std::vector<std::string>{kProfile});
  }
  // Runs server + 2 greedy agents to the end (2 episodes of `max_steps`); `before_agents` is called
  // once the server runs (it waits for them), `during` while they play.
  void play(int domain, const std::string& out, const std::function<void()>& during = {}, int max_steps = 60,
            const std::function<void()>& before_agents = {}) {
    auto s = server(domain, out, 2, max_steps);
    if (before_agents) before_agents();
    auto a0 = agent(domain, 0, out), a1 = agent(domain, 1, out);
    if (during) during();
    ASSERT_TRUE(s->wait_for(60s)) << read_file(dir_ / (out + ".log"));
    ASSERT_EQ(s->status(), 0) << read_file(dir_ / (out + ".log"));
    EXPECT_TRUE(a0->wait_for(20s));
    EXPECT_TRUE(a1->wait_for(20s));
  }
  // Starts railsan-dashboard on a free port; returns the port it printed.
  int start_dashboard(int domain) {
    dashboard_ = std::make_unique<Process>(
        std::vector<std::string>{bin("railsan-dashboard"), "--domain", std::to_string(domain), "--port", "0",
                                 "--max-streams", std::to_string(kMaxStreams), "--workers", "6"},
        dir_ / "dashboard.out", dir_ / "dashboard.log", std::vector<std::string>{kProfile});
    std::smatch m;
    const std::regex url("http://127\\.0\\.0\\.1:([0-9]+)/");
    std::string out;
    EXPECT_TRUE(eventually([&] { out = read_file(dir_ / "dashboard.out"); return std::regex_search(out, m, url); }, 10s))
        << read_file(dir_ / "dashboard.log");
    return std::regex_search(out, m, url) ? std::stoi(m[1]) : 0;
  }
  // SIGINT, its graceful stop: it leaves the domain and exits 130, leaving nothing in /dev/shm.
  void stop_dashboard() {
    dashboard_->signal(SIGINT);
    ASSERT_TRUE(dashboard_->wait_for(10s)) << read_file(dir_ / "dashboard.log");
    EXPECT_EQ(dashboard_->status(), 130) << read_file(dir_ / "dashboard.log");
  }
  nlohmann::json state(int port) {
    httplib::Client c("127.0.0.1", port);
    c.set_read_timeout(5, 0);
    auto r = c.Get("/api/state");
    if (!r || r->status != 200) {
      ADD_FAILURE() << "GET /api/state failed";
      return {};
    }
    return nlohmann::json::parse(r->body);
  }

  std::unique_ptr<ScratchDir> scratch_;
  fs::path dir_;
  std::unique_ptr<Process> dashboard_;
};

// A TCP connection to the dashboard, for clients that misbehave below HTTP. Non-blocking, as a
// flood would be: when the dashboard's accept queue is full, the connection waits in the kernel
// (up to `wait` for it to be established) and the test goes on.
int connect_to(int port, std::chrono::milliseconds wait = 1000ms) {
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 && errno != EINPROGRESS) {
    close(fd);
    return -1;
  }
  pollfd p{fd, POLLOUT, 0};
  poll(&p, 1, static_cast<int>(wait.count()));
  return fd;
}
// Sends what the socket takes now (a client that never reads may find it full).
void send_text(int fd, const std::string& text) { (void)!::send(fd, text.data(), text.size(), MSG_NOSIGNAL | MSG_DONTWAIT); }

TEST_F(Dashboard, ShowsWhatTheRunFolderSays) {
  ShmGuard shm;
  const int domain = test_domain(31);
  const int port = start_dashboard(domain);
  ASSERT_GT(port, 0);
  nlohmann::json mid;  // a state seen while the run plays
  std::string first_event;
  const auto watch = [&] {
    ASSERT_TRUE(eventually([&] {
      mid = state(port);
      return mid.contains("frame") && mid["frame"].is_object() && mid["frame"]["step"].get<int>() > 5 &&
             !mid["robots"].empty() && mid["robots"][0]["result_step"].get<int>() > 0;
    }, 30s)) << mid.dump();
    // The event stream's first event is the whole state, grid included.
    httplib::Client c("127.0.0.1", port);
    c.Get("/events", [&](const char* data, std::size_t n) {
      first_event.append(data, n);
      return first_event.find("\n\n") == std::string::npos;  // stop after the first event
    });
  };
  // The agents start once the dashboard has the server's map, and the episodes are of 300 steps
  // (greedy robots take about 380 to 98%): 600 lockstep steps, 1.5 s here, so that the dashboard
  // sees the run mid-way even when discovery is slow.
  const auto dashboard_has_the_map = [&] {
    ASSERT_TRUE(eventually([&] { return state(port)["map"].is_object(); }, 30s)) << read_file(dir_ / "dashboard.log");
  };
  play(domain, "run", watch, 300, dashboard_has_the_map);
  const fs::path run = dir_ / "run";
  // The mid-run frame is the timeline's row of that episode and step.
  const auto timeline = csv_rows(run / "timeline.csv");
  const auto& f = mid["frame"];
  bool found = false;
  for (const auto& row : timeline) {
    if (std::stoi(row[0]) != f["episode"].get<int>() || std::stoi(row[1]) != f["step"].get<int>()) continue;
    found = true;
    EXPECT_NEAR(std::stod(row[2]), f["clean_fraction"].get<double>(), kCsvTolerance);
    EXPECT_NEAR(std::stod(row[3]), f["priority_left"].get<double>(), kCsvTolerance);
    EXPECT_NEAR(std::stod(row[4]), f["team_reward"].get<double>(), kCsvTolerance);
  }
  EXPECT_TRUE(found) << "no timeline row for " << f.dump();
  // Each robot's reward and return at the step of its last result: steps.csv's rows of its agent.
  const auto steps = csv_rows(run / "steps.csv");
  auto reward_of = [&](int episode, int agent, int up_to_step, double* sum) {
    double last = std::nan("");
    *sum = 0.0;
    for (const auto& row : steps) {
      if (std::stoi(row[0]) == episode && std::stoi(row[2]) == agent && std::stoi(row[1]) <= up_to_step) {
        *sum += std::stod(row[8]);
        if (std::stoi(row[1]) == up_to_step) last = std::stod(row[8]);
      }
    }
    return last;
  };
  for (const auto& r : mid["robots"]) {
    double ret = 0.0;
    const double last = reward_of(mid["episode"], r["agent_id"], r["result_step"], &ret);
    EXPECT_NEAR(last, r["reward"].get<double>(), kCsvTolerance) << r.dump();
    // The server's own sum against the sum of the CSV's rounded rewards.
    EXPECT_NEAR(ret, r["episode_return"].get<double>(), r["result_step"].get<int>() * kCsvTolerance) << r.dump();
  }

  // After the run: the last frame, the finished episodes, the server's counters.
  nlohmann::json end;
  ASSERT_TRUE(eventually([&] { end = state(port); return end.value("run_ended", false) && end["agents_lost"] == 2; }, 10s))
      << end.dump();
  const auto episodes = csv_rows(run / "episodes.csv");
  ASSERT_EQ(episodes.size(), 2u);
  ASSERT_EQ(end["episodes"].size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& e = end["episodes"][i];
    EXPECT_EQ(e["episode"].get<int>(), std::stoi(episodes[i][0]));
    EXPECT_EQ(e["steps"].get<int>(), std::stoi(episodes[i][4]));
    EXPECT_NEAR(e["clean_fraction"].get<double>(), std::stod(episodes[i][6]), kCsvTolerance);
    EXPECT_NEAR(e["total_reward"].get<double>(), std::stod(episodes[i][8]), kCsvTolerance);
  }
  EXPECT_EQ(end["frame"]["episode"], 2);
  EXPECT_EQ(end["frame"]["step"].get<int>(), std::stoi(episodes[1][4]));
  const auto summary = nlohmann::json::parse(read_file(run / "summary.json"));

  // /metrics parses, and says the same as the state and summary.json.
  httplib::Client c("127.0.0.1", port);
  auto m = c.Get("/metrics");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->status, 200);
  EXPECT_NE(m->get_header_value("Content-Type").find("version=0.0.4"), std::string::npos);
  const Exposition x = parse_exposition(m->body);
  EXPECT_EQ(x.types.at("railsan_lockstep_round_trip_seconds"), "histogram");
  EXPECT_EQ(x.value("railsan_episode"), 2);
  EXPECT_EQ(x.value("railsan_step"), std::stoi(episodes[1][4]));
  EXPECT_NEAR(x.value("railsan_clean_fraction"), std::stod(episodes[1][6]), kCsvTolerance);
  EXPECT_NEAR(x.value("railsan_priority_left"), std::stod(episodes[1][7]), kCsvTolerance);
  EXPECT_EQ(x.value("railsan_agents_alive"), 0);  // both agents left after the run
  EXPECT_EQ(x.value("railsan_agents_lost_total"), 2);
  EXPECT_EQ(x.value("railsan_steps_played_total"), summary["steps_played"].get<double>());
  const auto rejected = x.all("railsan_rejected_total");
  EXPECT_EQ(rejected.size(), summary["rejected"].size());
  for (const Sample& s : rejected) EXPECT_EQ(s.value, summary["rejected"][s.labels.at("reason")].get<double>()) << s.labels.at("reason");
  for (int agent : {0, 1}) {
    double ret = 0.0;
    const double last = reward_of(2, agent, std::stoi(episodes[1][4]), &ret);
    EXPECT_NEAR(x.value("railsan_agent_reward", {{"agent", std::to_string(agent)}}), last, kCsvTolerance);
  }
  // The histogram: cumulative buckets, +Inf equal to the count, the count that of summary.json.
  const auto buckets = x.all("railsan_lockstep_round_trip_seconds_bucket");
  ASSERT_GE(buckets.size(), 2u);
  EXPECT_EQ(buckets.back().labels.at("le"), "+Inf");
  for (std::size_t i = 1; i < buckets.size(); ++i) {
    EXPECT_LE(buckets[i - 1].value, buckets[i].value);
    if (i + 1 < buckets.size()) {
      EXPECT_LT(std::stod(buckets[i - 1].labels.at("le")), std::stod(buckets[i].labels.at("le")));
    }
  }
  const double count = x.value("railsan_lockstep_round_trip_seconds_count");
  EXPECT_EQ(buckets.back().value, count);
  EXPECT_EQ(count, summary["lockstep_round_trip_us"]["n"].get<double>());
  EXPECT_GT(x.value("railsan_lockstep_round_trip_seconds_sum"), 0.0);
  // The same round trips as summary.json's median (microseconds): bounds below it hold at most
  // about half of them, bounds above it at least about half.
  const double p50_s = summary["lockstep_round_trip_us"]["p50"].get<double>() * 1e-6;
  for (const Sample& b : buckets) {
    if (b.labels.at("le") == "+Inf") continue;
    if (std::stod(b.labels.at("le")) < p50_s) {
      EXPECT_LE(b.value, count / 2 + 1) << b.labels.at("le");
    } else {
      EXPECT_GE(b.value, count / 2 - 1) << b.labels.at("le");
    }
  }

  // /frame.png: a PNG of the map's size at 4 pixels per cell (Termini: 100 x 172 cells).
  auto png = c.Get("/frame.png");
  ASSERT_TRUE(png);
  EXPECT_EQ(png->status, 200);
  ASSERT_GT(png->body.size(), 24u);
  EXPECT_EQ(png->body.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  auto be32 = [&](std::size_t at) {
    const auto* b = reinterpret_cast<const unsigned char*>(png->body.data() + at);
    return (std::uint32_t{b[0]} << 24) | (std::uint32_t{b[1]} << 16) | (std::uint32_t{b[2]} << 8) | b[3];
  };
  EXPECT_EQ(png->body.substr(12, 4), "IHDR");
  EXPECT_EQ(be32(16), end["map"]["cols"].get<std::uint32_t>() * 4);
  EXPECT_EQ(be32(20), end["map"]["rows"].get<std::uint32_t>() * 4);

  // The first event: the whole state of that moment, grid and histories included.
  ASSERT_EQ(first_event.rfind("event: state\ndata: ", 0), 0u) << first_event.substr(0, 200);
  const auto ev = nlohmann::json::parse(first_event.substr(19, first_event.find("\n\n") - 19));
  EXPECT_EQ(ev["map"]["rows"], end["map"]["rows"]);
  EXPECT_EQ(ev["grid"]["priority"].get<std::string>().size(), (end["map"]["rows"].get<std::size_t>() * end["map"]["cols"].get<std::size_t>() + 2) / 3 * 4);
  EXPECT_TRUE(ev.contains("episodes"));
  EXPECT_EQ(ev["robots"].size(), 2u);
  stop_dashboard();
}

TEST_F(Dashboard, BadClientsChangeNothingInTheRunAndTheDashboardKeepsAnswering) {
  ShmGuard shm;
  const int domain = test_domain(37);
  play(domain, "plain");  // the reference: no dashboard at all

  const int port = start_dashboard(domain);
  ASSERT_GT(port, 0);
  // Streams that never read, up to the limit, held through the run; one more is refused with 503
  // and a reason.
  std::vector<int> streams;
  for (int i = 0; i < kMaxStreams; ++i) {
    const int fd = connect_to(port);
    send_text(fd, "GET /events HTTP/1.1\r\nHost: x\r\n\r\n");
    streams.push_back(fd);
  }
  // Each is counted once the dashboard answers it (its headers and first event).
  for (int fd : streams) {
    pollfd p{fd, POLLIN, 0};
    poll(&p, 1, static_cast<int>(scaled(std::chrono::milliseconds(5000)).count()));
  }
  int refused_streams = 0;
  std::string refusal;
  {
    httplib::Client c("127.0.0.1", port);
    c.set_read_timeout(5, 0);
    if (auto r = c.Get("/events"); r && r->status == 503) {
      ++refused_streams;
      refusal = r->body;
    }
  }
  // For as long as the run plays, round after round: a flood of idle connections, garbage, an
  // oversized header, a huge announced body, a slow loris. At most 400 are open at once.
  std::atomic<bool> run_over{false};
  std::atomic<int> rounds{0};
  const auto hostile_rounds = [&] {
    std::deque<int> held;
    auto hold = [&](int fd) {
      if (fd < 0) return;
      held.push_back(fd);
      while (held.size() > 400) {
        close(held.front());
        held.pop_front();
      }
    };
    while (!run_over) {
      for (int i = 0; i < 100; ++i) hold(connect_to(port, 0ms));
      for (const std::string& junk : {std::string("\x16\x03\x01\x02\x00garbage\r\n\r\n", 16), std::string("GET\r\n\r\n"),
                                      "GET / HTTP/1.1\r\nX: " + std::string(20000, 'a') + "\r\n\r\n",
                                      std::string("POST /metrics HTTP/1.1\r\nContent-Length: 99999999\r\n\r\n")}) {
        const int fd = connect_to(port, 200ms);
        send_text(fd, junk);
        hold(fd);
      }
      const int loris = connect_to(port, 200ms);
      for (char ch : std::string("GET /metrics HTTP/1.1\r\nHost: x\r\n")) {
        if (run_over) break;
        send_text(loris, std::string(1, ch));
        std::this_thread::sleep_for(20ms);
      }
      hold(loris);
      ++rounds;
    }
    for (int fd : held) close(fd);
  };
  // The robots start once the dashboard has the server's map, and the hostile clients with them:
  // on a loaded host (CI) the dashboard saw only the second of the two episodes when the robots
  // did not wait, and when the flood began before the map was asked for, the answer came after
  // the server's join timeout (then 30 s).
  std::thread hostile;
  play(domain, "watched", {}, 60, [&] {
    ASSERT_TRUE(eventually([&] {
      const nlohmann::json now = state(port);
      return now.contains("map") && now["map"].is_object();
    }, 20s)) << read_file(dir_ / "dashboard.log");
    hostile = std::thread(hostile_rounds);
  });
  run_over = true;
  if (hostile.joinable()) hostile.join();
  for (int fd : streams) close(fd);
  std::printf("hostile rounds during the run: %d\n", rounds.load());
  EXPECT_GE(rounds.load(), 1);

  // The run is the run without the dashboard, byte for byte.
  for (const char* file : {"episodes.csv", "steps.csv", "timeline.csv"}) {
    EXPECT_EQ(read_file(dir_ / "watched" / file), read_file(dir_ / "plain" / file)) << file;
  }
  EXPECT_EQ(refused_streams, 1);
  EXPECT_NE(refusal.find("--max-streams"), std::string::npos) << refusal;

  // The dashboard answers again, with the right statuses.
  httplib::Client c("127.0.0.1", port);
  c.set_read_timeout(5, 0);
  ASSERT_TRUE(eventually([&] { auto r = c.Get("/api/state"); return r && r->status == 200; }, 20s))
      << read_file(dir_ / "dashboard.log");
  auto st = nlohmann::json::parse(c.Get("/api/state")->body);
  EXPECT_EQ(st["episodes"].size(), 2u);
  auto missing = c.Get("/nope");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  auto post = c.Post("/metrics", "x", "text/plain");
  ASSERT_TRUE(post);
  EXPECT_EQ(post->status, 405);
  EXPECT_EQ(post->get_header_value("Allow"), "GET, HEAD");
  // Memory stays bounded: the resident size after all this, a figure for the report.
  const std::string status = read_file("/proc/" + std::to_string(dashboard_->pid()) + "/status");
  std::smatch rss;
  ASSERT_TRUE(std::regex_search(status, rss, std::regex("VmRSS:\\s+([0-9]+) kB")));
  std::printf("dashboard resident memory after the hostile clients: %s kB\n", rss[1].str().c_str());
  EXPECT_LT(std::stol(rss[1]), 300 * 1024);
  stop_dashboard();
}

// `railsan run --dashboard 0`: the dashboard starts beside the run, prints its URL on the run's
// stdout, watches the run's domain, and is stopped with the run (nothing of it is left).
TEST_F(Dashboard, RailsanRunStartsOneBesideTheRunWhenAsked) {
  ShmGuard shm;
  const int domain = test_domain(41);
  const fs::path out = dir_ / "launched";
  const std::string command = bin("railsan") + " run --robots 2 --policy greedy --episodes 1 --seed 3 --set "
                              "episode.max_steps=20 --frame-every 0 --no-progress --log-level warn --domain " +
                              std::to_string(domain) + " --dashboard 0 --out " + out.string() + " >" +
                              (dir_ / "launched.out").string() + " 2>" + (dir_ / "launched.err").string();
  ASSERT_EQ(std::system(command.c_str()), 0) << read_file(dir_ / "launched.err");
  const std::string printed = read_file(dir_ / "launched.out");
  EXPECT_TRUE(std::regex_search(printed, std::regex("railsan-dashboard: http://127\\.0\\.0\\.1:[0-9]+/ \\(domain " +
                                                             std::to_string(domain) + "\\)")))
      << printed;
  const std::string commands = read_file(out / "logs" / "commands.txt");
  EXPECT_NE(commands.find("railsan-dashboard --domain " + std::to_string(domain) + " --port 0"), std::string::npos)
      << commands;
  // It was stopped with the run: no process of it is left.
  EXPECT_TRUE(fs::exists(out / "logs" / "dashboard.log"));
  EXPECT_TRUE(eventually([&] {
    for (const auto& e : fs::directory_iterator("/proc")) {
      if (read_file(e.path() / "cmdline").find("railsan-dashboard") != std::string::npos &&
          read_file(e.path() / "environ").find(owner_mark()) != std::string::npos) {
        return false;
      }
    }
    return true;
  }, 5s));
}

}  // namespace
}  // namespace railsan::test
