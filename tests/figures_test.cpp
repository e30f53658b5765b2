// The figures' two paths (tools/railsan/plot_script.h): tools/plot/railsan_plot.py draws the
// learning curve when python3 and matplotlib are there; RAILSAN_PLOT=opencv, a missing or failing
// script fall back to the OpenCV panels; RAILSAN_PLOT=matplotlib makes a failure an error.
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "learning_curve.h"
#include "plot_script.h"
#include "runlog/rows.h"
#include "scratch_dir.h"

namespace railsan::test {
namespace {
namespace fs = std::filesystem;

// The OpenCV learning curve: five panels of 900 x 190 pixels.
const cv::Size kOpenCvSize(900, 5 * 190);
// railsan_plot.py's default: 8 x 11 inches at 110 dpi.
const cv::Size kMatplotlibSize(880, 1210);

class Figures : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* v : {"RAILSAN_PLOT", "RAILSAN_PLOT_SCRIPT", "RAILSAN_PLOT_PYTHON"}) unsetenv(v);
    scratch_ = std::make_unique<ScratchDir>("railsan_figures");
    run_ = scratch_->path() / "run";
    fs::create_directories(run_);
    // Three episodes of two learners; robot 1 trained from episode 2 on (an empty loss before).
    std::ofstream(run_ / "episodes.csv") << runlog::kEpisodesHeader << "\n"
                                         << "1,11,2,dqn,400,0,0.8,90,10\n2,12,2,dqn,350,1,0.98,20,30\n"
                                         << "3,13,2,dqn,300,1,0.98,18,40\n";
    std::ofstream(run_ / "telemetry.csv") << runlog::kTelemetryHeader << "\n"
                                          << "1,0,400,5,0.9,0.5,0.1,400,100\n1,1,400,4,0.9,,,400,0\n"
                                          << "2,0,350,15,0.5,0.3,0.2,750,450\n2,1,350,14,0.5,0.4,0.2,750,350\n"
                                          << "3,1,300,20,0.1,0.2,0.3,1050,650\n3,0,300,21,0.1,0.1,0.3,1050,750\n";
  }
  void TearDown() override {
    for (const char* v : {"RAILSAN_PLOT", "RAILSAN_PLOT_SCRIPT", "RAILSAN_PLOT_PYTHON"}) unsetenv(v);
  }
  cv::Size drawn() {
    const fs::path png = run_ / "learning_curve.png";
    cli::write_learning_curve(run_.string(), png.string());
    const cv::Mat img = cv::imread(png.string(), cv::IMREAD_COLOR);
    return img.empty() ? cv::Size() : img.size();
  }
  // A stand-in for the script that fails the way a broken install would.
  fs::path failing_script() {
    const fs::path f = scratch_->path() / "failing_plot.py";
    std::ofstream(f) << "import sys\nprint('some traceback', file=sys.stderr)\nsys.exit('railsan_plot: boom')\n";
    return f;
  }
  static bool matplotlib_installed() {
    return std::system((cli::plot::python() + " -c 'import matplotlib' >/dev/null 2>&1").c_str()) == 0;
  }

  std::unique_ptr<ScratchDir> scratch_;
  fs::path run_;
};

TEST_F(Figures, RailsanPlotOpencvForcesTheOpenCvPanels) {
  setenv("RAILSAN_PLOT", "opencv", 1);
  EXPECT_EQ(drawn(), kOpenCvSize);
}

TEST_F(Figures, MatplotlibDrawsTheLearningCurveWhereItIsInstalled) {
  if (!matplotlib_installed()) GTEST_SKIP() << "matplotlib is not installed";
  EXPECT_EQ(drawn(), kMatplotlibSize);
  setenv("RAILSAN_PLOT", "matplotlib", 1);
  EXPECT_EQ(drawn(), kMatplotlibSize);
}

TEST_F(Figures, AFailingScriptFallsBackToOpenCv) {
  setenv("RAILSAN_PLOT_SCRIPT", failing_script().c_str(), 1);
  EXPECT_EQ(drawn(), kOpenCvSize);
}

TEST_F(Figures, AMissingInterpreterFallsBackToOpenCv) {
  setenv("RAILSAN_PLOT_PYTHON", (scratch_->path() / "no-python3").c_str(), 1);
  EXPECT_EQ(drawn(), kOpenCvSize);
}

TEST_F(Figures, RailsanPlotMatplotlibMakesAFailureAnErrorWithTheScriptsMessage) {
  setenv("RAILSAN_PLOT", "matplotlib", 1);
  setenv("RAILSAN_PLOT_SCRIPT", failing_script().c_str(), 1);
  try {
    drawn();
    FAIL() << "a failing script was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "learning curve (RAILSAN_PLOT=matplotlib): railsan_plot: boom");
  }
  EXPECT_FALSE(fs::exists(run_ / "learning_curve.png"));
  setenv("RAILSAN_PLOT_SCRIPT", (scratch_->path() / "gone.py").c_str(), 1);
  EXPECT_THROW(drawn(), std::runtime_error);
}

TEST_F(Figures, AnUnknownRailsanPlotIsRefusedNamingTheChoices) {
  setenv("RAILSAN_PLOT", "gnuplot", 1);
  try {
    (void)cli::plot::backend_from_env();
    FAIL() << "RAILSAN_PLOT=gnuplot was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "RAILSAN_PLOT=gnuplot: expected auto, opencv or matplotlib");
  }
}

// The build copies the script beside the binaries, where an installed railsan looks first.
TEST_F(Figures, TheScriptIsFoundBesideTheBinaries) {
  const fs::path want = fs::path(RAILSAN_BIN_DIR).parent_path() / "share" / "railsan" / "railsan_plot.py";
  ASSERT_TRUE(fs::exists(want));
  EXPECT_EQ(fs::weakly_canonical(cli::plot::script_path()), fs::weakly_canonical(want));
}

}  // namespace
}  // namespace railsan::test
