// One server step of the simulation: 8 robots move and clean, the heatmap spreads (every step here,
// psi = 1, so that each measured step includes the convolution) and the metrics are computed.
// On the default Termini map (100 x 172) and on a 10x finer one (1000 x 1720, each cell split into
// 10 x 10). Goals (issue 2): <= 50 us and <= 5 ms on one core.
//
//   build/bin/railsan-bench-sim --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "mapio/map_loader.h"
#include "sim/episode.h"
#include "sim/rules.h"

namespace {
using namespace railsan;

std::shared_ptr<const sim::StationMap> station(int scale) {
  sim::StationMap map =
      mapio::load_station_map(std::string(RAILSAN_SOURCE_DATA_DIR) + "/maps/termini/termini.yaml");
  if (scale > 1) {
    cv::Mat1b finer;
    cv::resize(map.free, finer, cv::Size(), scale, scale, cv::INTER_NEAREST);
    map.free = finer;
    map.resolution_m /= scale;
  }
  return std::make_shared<const sim::StationMap>(std::move(map));
}

sim::SimConfig bench_config() {
  sim::SimConfig c;
  c.spreading.period_steps = 1;        // every measured step spreads
  c.episode.max_steps = 1'000'000;     // never ends on time...
  c.episode.goal_clean_fraction = 1.0; // ...and hardly on cleanliness (restarted if it does)
  return c;
}

void ServerStep(benchmark::State& state) {
  cv::setNumThreads(1);
  const auto map = station(static_cast<int>(state.range(0)));
  const sim::SimConfig config = bench_config();
  std::uint64_t seed = 1;
  auto episode = std::make_unique<sim::Episode>(map, config, 8, seed);
  base::Rng rng(7);
  std::vector<sim::Action> actions(8);
  for (auto _ : state) {
    if (episode->done()) {
      state.PauseTiming();
      episode = std::make_unique<sim::Episode>(map, config, 8, ++seed);
      state.ResumeTiming();
    }
    for (auto& a : actions) a = static_cast<sim::Action>(rng.below(sim::kActionCount));
    benchmark::DoNotOptimize(episode->step(actions));
  }
  state.counters["cells"] = static_cast<double>(map->rows()) * map->cols();
}
BENCHMARK(ServerStep)->Arg(1)->Arg(10)->Unit(benchmark::kMicrosecond);

// The parts, to see where a step's time goes.
void SpreadOnly(benchmark::State& state) {
  cv::setNumThreads(1);
  const auto map = station(static_cast<int>(state.range(0)));
  sim::Episode episode(map, bench_config(), 0, 1);
  cv::Mat1f priority = episode.priority().clone();
  const cv::Mat1f kernel = sim::spreading_kernel(0.9);
  for (auto _ : state) {
    sim::spread(priority, *map, kernel);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(SpreadOnly)->Arg(1)->Arg(10)->Unit(benchmark::kMicrosecond);

void MeasureOnly(benchmark::State& state) {
  const auto map = station(static_cast<int>(state.range(0)));
  sim::Episode episode(map, bench_config(), 0, 1);
  const std::size_t free_cells = map->free_cells();
  for (auto _ : state) benchmark::DoNotOptimize(sim::measure(episode.priority(), free_cells, 0.05));
}
BENCHMARK(MeasureOnly)->Arg(1)->Arg(10)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
