// railsan-dashboard's page in a real browser, during a real run: Debian's chromium (headless,
// driven over the DevTools protocol, tests/browser_support.h) opens the page while a paced
// railsan-server and two greedy railsan-agents play Termini over DDS. What a person would see is
// checked against the run folder: the numbers in the page's header against timeline.csv's row for
// the step the page shows, the robots' table against steps.csv, and the screenshot's station
// canvas against the map's PGM (not blank: its black is the station's walls, its colours the
// heatmap and the robots).
#include <chrono>
#include <cmath>
#include <memory>
#include <regex>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "browser_support.h"
#include "process_support.h"

namespace railsan::test {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

const std::string kProfile =
    "FASTRTPS_DEFAULT_PROFILES_FILE=" + std::string(RAILSAN_SOURCE_DATA_DIR) + "/deploy/fastdds/shm.xml";

std::vector<std::vector<std::string>> csv_rows(const fs::path& file) {
  std::vector<std::vector<std::string>> rows;
  const auto lines = split_lines(read_file(file));
  for (std::size_t i = 1; i < lines.size(); ++i) rows.push_back(split_csv(lines[i]));
  return rows;
}

// What the page shows, read in one script run (the page updates all of it in one handler).
constexpr const char* kReadPage = R"JS(JSON.stringify({
  map: document.getElementById("map-name").textContent,
  episode: document.getElementById("episode").textContent,
  step: document.getElementById("step").textContent,
  clean: document.getElementById("clean-fraction").textContent,
  priority: document.getElementById("priority-left").textContent,
  alive: document.getElementById("agents-alive").textContent,
  robots: [...document.querySelectorAll("#robots tr")].map(r => [r.dataset.agent, r.children[1].textContent, r.children[2].textContent, r.children[3].textContent]),
  canvas: (() => { const c = document.getElementById("map"), b = c.getBoundingClientRect();
                   return [c.width, c.height, b.left, b.top, b.width, b.height]; })(),
  ratio: window.devicePixelRatio }))JS";

// The share of Termini's cells that are not free floor, from its PGM as the map YAML reads it
// (trinary, negate 0: free where (255 - v) / 255 < free_thresh 0.196).
double not_free_share() {
  const cv::Mat pgm = cv::imread(std::string(RAILSAN_SOURCE_DATA_DIR) + "/maps/termini/termini.pgm", cv::IMREAD_GRAYSCALE);
  if (pgm.empty()) return std::nan("");
  int not_free = 0;
  for (int r = 0; r < pgm.rows; ++r) {
    for (int c = 0; c < pgm.cols; ++c) not_free += (255.0 - pgm.at<unsigned char>(r, c)) / 255.0 >= 0.196;
  }
  return static_cast<double>(not_free) / (pgm.rows * pgm.cols);
}

TEST(DashboardInChromium, ThePageShowsTheStationAndTheNumbersOfTheRunFolderForItsStep) {
  ShmGuard shm;
  ScratchDir scratch("railsan_browser");
  const fs::path dir = scratch.path();
  const int domain = test_domain(33);
  Process dashboard({bin("railsan-dashboard"), "--domain", std::to_string(domain), "--port", "0"}, dir / "dashboard.out",
                    dir / "dashboard.log", {kProfile});
  std::smatch m;
  std::string printed;
  const std::regex url("http://127\\.0\\.0\\.1:[0-9]+/");
  ASSERT_TRUE(eventually([&] { printed = read_file(dir / "dashboard.out"); return std::regex_search(printed, m, url); }, 10s))
      << read_file(dir / "dashboard.log");
  const std::string page = m[0];
  // A paced episode (150 steps of 100 ms): the browser looks while the robots play. The run starts
  // once the page has loaded: a cold headless Chromium can take longer to start than the episode
  // lasts, and the page would then only ever show the run's end.
  std::unique_ptr<Process> server, a0, a1;
  fs::create_directories(dir / "chromium");
  nlohmann::json shown;
  std::vector<unsigned char> png;
  {
    HeadlessChromium browser(dir / "chromium", 1280, 900, dir / "chromium.log");
    browser.open(page);
    auto read_page = [&] {
      try {
        shown = nlohmann::json::parse(browser.evaluate(kReadPage).get<std::string>());
        return true;
      } catch (const std::runtime_error&) {
        return false;  // the page is still loading (its elements are not there yet)
      }
    };
    ASSERT_TRUE(eventually(read_page, 60s)) << "the page never loaded: " << read_file(dir / "chromium.log");
    server = std::make_unique<Process>(
        std::vector<std::string>{bin("railsan-server"), "--domain", std::to_string(domain), "--map", default_map(), "--out",
                                 (dir / "run").string(), "--agents", "2", "--episodes", "1", "--seed", "11", "--mode",
                                 "realtime", "--tick-ms", "100", "--set", "episode.max_steps=150", "--set",
                                 "episode.goal_clean_fraction=1", "--frame-every", "0", "--join-timeout", join_timeout()},
        dir / "server.out", dir / "server.log", std::vector<std::string>{kProfile});
    // The robots start once the page shows the server's map: on a loaded host the dashboard once
    // discovered the server only as the 15-second episode ended.
    ASSERT_TRUE(eventually([&] { return read_page() && shown["map"] == "termini"; }, 60s))
        << shown.dump() << "\n" << read_file(dir / "dashboard.log");
    for (int k = 0; k < 2; ++k) {
      (k == 0 ? a0 : a1) = std::make_unique<Process>(
          std::vector<std::string>{bin("railsan-agent"), "--id", std::to_string(k), "--domain", std::to_string(domain),
                                   "--policy", "greedy"},
          dir / fmt::format("a{}.out", k), dir / fmt::format("a{}.log", k), std::vector<std::string>{kProfile});
    }
    // Until the page shows a step of the episode with both robots in its table.
    ASSERT_TRUE(eventually([&] {
      if (!read_page()) return false;
      const std::string step = shown["step"];
      return step != "-" && std::stoi(step) >= 5 && shown["robots"].size() == 2;
    }, 60s)) << shown.dump() << "\n" << read_file(dir / "server.log");
    shown = nlohmann::json::parse(browser.evaluate(kReadPage).get<std::string>());
    png = browser.screenshot();
  }
  ASSERT_TRUE(server->wait_for(60s)) << read_file(dir / "server.log");
  ASSERT_EQ(server->status(), 0) << read_file(dir / "server.log");
  EXPECT_TRUE(a0->wait_for(20s));
  EXPECT_TRUE(a1->wait_for(20s));
  dashboard.signal(SIGINT);
  EXPECT_TRUE(dashboard.wait_for(10s));

  // The header against timeline.csv: clean fraction shown to 4 decimals, priority left to 2.
  EXPECT_EQ(shown["map"], "termini");
  EXPECT_EQ(shown["episode"], "1");
  EXPECT_EQ(shown["alive"], "2");
  const int step = std::stoi(shown["step"].get<std::string>());
  bool found = false;
  for (const auto& row : csv_rows(dir / "run" / "timeline.csv")) {
    if (row[0] != "1" || std::stoi(row[1]) != step) continue;
    found = true;
    EXPECT_NEAR(std::stod(shown["clean"].get<std::string>()), std::stod(row[2]), 0.5e-4 + 1e-6) << shown.dump();
    EXPECT_NEAR(std::stod(shown["priority"].get<std::string>()), std::stod(row[3]), 0.5e-2 + 1e-6) << shown.dump();
  }
  EXPECT_TRUE(found) << "no timeline.csv row for the step the page shows: " << shown.dump();
  // The robots' table: each robot's cell is where the frame of the step shown has it, steps.csv's
  // row and col (after the action) for that step; its reward is steps.csv's for the step of the
  // robot's last result (its own column), to the page's 4 decimals.
  const auto steps = csv_rows(dir / "run" / "steps.csv");
  const auto header = split_csv(split_lines(read_file(dir / "run" / "steps.csv"))[0]);
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const std::size_t c_step = column("step"), c_agent = column("agent"), c_row = column("row"), c_col = column("col"),
                    c_reward = column("reward");
  ASSERT_LT(std::max({c_step, c_agent, c_row, c_col, c_reward}), header.size())
      << "steps.csv header: " << read_file(dir / "run" / "steps.csv").substr(0, 200);
  const auto row_of = [&](const std::string& agent, int at) -> const std::vector<std::string>* {
    for (const auto& row : steps) {
      if (row[0] == "1" && std::stoi(row[c_step]) == at && row[c_agent] == agent) return &row;
    }
    return nullptr;
  };
  for (const auto& robot : shown["robots"]) {
    const std::string agent = robot[0], cell = robot[1];
    const int result_step = std::stoi(robot[2].get<std::string>());
    const auto* at_frame = row_of(agent, step);
    ASSERT_NE(at_frame, nullptr) << "no steps.csv row for agent " << agent << " step " << step;
    EXPECT_EQ(cell, (*at_frame)[c_row] + "," + (*at_frame)[c_col]) << "agent " << agent << " at step " << step;
    const auto* at_result = row_of(agent, result_step);
    ASSERT_NE(at_result, nullptr) << "no steps.csv row for agent " << agent << " step " << result_step;
    EXPECT_NEAR(std::stod(robot[3].get<std::string>()), std::stod((*at_result)[c_reward]), 0.5e-4 + 1e-6)
        << "agent " << agent << "'s reward at step " << result_step;
  }

  // The screenshot: the station canvas is drawn, its walls where the PGM's are.
  const cv::Mat shot = cv::imdecode(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(shot.empty()) << "the screenshot is not a PNG (" << png.size() << " bytes)";
  const auto& cv_box = shown["canvas"];
  EXPECT_EQ(cv_box[0], 172 * 4);  // Termini is 100 x 172 cells, drawn 4 pixels a cell
  EXPECT_EQ(cv_box[1], 100 * 4);
  const double ratio = shown["ratio"];
  const cv::Rect box(static_cast<int>(cv_box[2].get<double>() * ratio) + 2, static_cast<int>(cv_box[3].get<double>() * ratio) + 2,
                     static_cast<int>(cv_box[4].get<double>() * ratio) - 4, static_cast<int>(cv_box[5].get<double>() * ratio) - 4);
  ASSERT_TRUE(box.width > 100 && box.height > 50 && (box & cv::Rect(0, 0, shot.cols, shot.rows)) == box)
      << "the canvas is not on the screenshot: " << cv_box.dump() << " in " << shot.cols << "x" << shot.rows;
  const cv::Mat canvas = shot(box);
  int black = 0, heat = 0, robot_blue = 0;
  for (int r = 0; r < canvas.rows; ++r) {
    for (int c = 0; c < canvas.cols; ++c) {
      const cv::Vec3b p = canvas.at<cv::Vec3b>(r, c);  // B, G, R
      black += p[0] < 8 && p[1] < 8 && p[2] < 8;
      heat += p[2] >= 110 && p[2] > p[1] && p[0] <= 40;  // the priority ramp: red to yellow, little blue
      robot_blue += p[0] > 200 && p[1] > 130 && p[1] < 200 && p[2] < 110;  // robot 0's #3fa7ff
    }
  }
  const double pixels = static_cast<double>(canvas.rows) * canvas.cols;
  const double walls = not_free_share();
  EXPECT_NEAR(black / pixels, walls, 0.05) << "black share of the canvas against the PGM's non-free share";
  EXPECT_GT(heat / pixels, 0.2) << "the heatmap is not drawn";
  EXPECT_GT(robot_blue, 20) << "robot 0 is not drawn";
}

}  // namespace
}  // namespace railsan::test
