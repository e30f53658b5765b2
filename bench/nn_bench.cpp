// The paper-family DQN network on the full 2 x 100 x 172 state (conv 32 8x8/4, conv 64 4x4/2,
// conv 64 3x3/1, FC 512, 8 outputs) and the `fast` preset's network on its 4 x 21 x 21 window,
// one thread: single-state inference and one training step (batch 32: forward, Huber loss,
// backward, Adam), and inference with the dense layer in half precision (acting without
// learning). Issue 4's goals: inference <= 1 ms, train step <= 0.6x PyTorch's time on the
// same machine and thread count (bench/torch_compare.sh runs both).
// Issue 18's whole learner update, per preset (paper, fast):
//   *NetUpdate: what bench/torch_nn.py's update does, on batches already encoded: the target
//     network's forward on s', Double DQN's forward of the online network on s' (fast), the TD
//     targets, the online network's forward and backward on s for the actions taken, Adam, and
//     the target sync every target_sync_every updates;
//   *NetLearnerUpdate: DqnLearner::train_step itself, on Termini with a replay buffer of 2000 stored
//     transitions: the above plus sampling the replay and encoding both batches;
//   *NetEncodeBatches: the encoding of the 64 observations (s and s') alone.
// Where the fast update's time goes, layer by layer at batch 32: FastConv/L (L = 1, 2, 3) and
// FastDense, each as forward, forward + weight gradient, and forward + weight and input gradients.
// And the products' ceiling on this core: Gemm/N, a contiguous N x N x N product (GFLOP/s).
//   build/bin/railsan-bench-nn --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "app/process.h"
#include "dqn/learner.h"
#include "mapio/map_loader.h"
#include "nn/gemm.h"
#include "nn/network.h"

namespace {
using namespace railsan::nn;

Network paper_network(railsan::base::Rng& rng) {
  return railsan::dqn::build_network(railsan::dqn::paper_preset(), {2, 100, 172}, rng);
}
Network fast_network(railsan::base::Rng& rng) {
  const railsan::dqn::DqnConfig c = railsan::dqn::fast_preset();
  return railsan::dqn::build_network(c, {4, 2 * c.window_half + 1, 2 * c.window_half + 1}, rng);
}

Matrix random_batch(int batch, int size, railsan::base::Rng& rng) {
  Matrix x(batch, size);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<float>(rng.uniform01());
  return x;
}

template <Network (*Make)(railsan::base::Rng&)>
void Inference(benchmark::State& state) {
  railsan::base::Rng rng(1);
  Network net = Make(rng);
  const Matrix x = random_batch(1, net.input_shape().size(), rng);
  for (auto _ : state) benchmark::DoNotOptimize(net.forward(x));
  state.counters["params"] = static_cast<double>(net.parameter_count());
}
// Acting without learning, as DqnPolicy does in evaluation: the large dense layer in half precision.
template <Network (*Make)(railsan::base::Rng&)>
void InferenceHalf(benchmark::State& state) {
  railsan::base::Rng rng(1);
  Network net = Make(rng);
  if (net.set_half_inference(true) == 0) {
    state.SkipWithError("no dense layer in half precision (no F16C/AVX2, or none large enough)");
    return;
  }
  const Matrix x = random_batch(1, net.input_shape().size(), rng);
  for (auto _ : state) benchmark::DoNotOptimize(net.forward(x));
}
template <Network (*Make)(railsan::base::Rng&)>
void TrainStep(benchmark::State& state) {
  railsan::base::Rng rng(2);
  Network net = Make(rng);
  Adam adam(net.params(), AdamConfig{});
  const auto batch = static_cast<int>(state.range(0));
  const Matrix x = random_batch(batch, net.input_shape().size(), rng);
  const Matrix target = random_batch(batch, 8, rng);
  for (auto _ : state) {
    const Loss loss = huber(net.forward(x), target);
    net.backward(loss.grad);
    adam.step();
    benchmark::DoNotOptimize(loss.value);
  }
}
railsan::dqn::DqnConfig paper_config() { return railsan::dqn::paper_preset(); }
railsan::dqn::DqnConfig fast_config() { return railsan::dqn::fast_preset(); }

std::shared_ptr<const railsan::sim::StationMap> termini() {
  static const auto map = std::make_shared<const railsan::sim::StationMap>(
      railsan::mapio::load_station_map(std::string(RAILSAN_SOURCE_DATA_DIR) + "/maps/termini/termini.yaml"));
  return map;
}

// Observations as the wire brings them: a 16-bit priority map (one of a few random ones, shared
// between observations like the replay shares consecutive maps) and a free cell.
std::vector<railsan::dqn::RawObservation> random_observations(int count, railsan::base::Rng& rng) {
  const auto map = termini();
  std::vector<railsan::sim::Cell> free;
  for (int r = 0; r < map->free.rows; ++r)
    for (int c = 0; c < map->free.cols; ++c)
      if (map->free(r, c) != 0) free.push_back({r, c});
  std::vector<std::shared_ptr<const std::vector<std::uint16_t>>> maps;
  for (int m = 0; m < 16; ++m) {
    std::vector<std::uint16_t> q(map->free.total());
    for (auto& v : q) v = static_cast<std::uint16_t>(rng.below(65536));
    maps.push_back(std::make_shared<const std::vector<std::uint16_t>>(std::move(q)));
  }
  std::vector<railsan::dqn::RawObservation> out;
  for (int i = 0; i < count; ++i) {
    out.push_back({maps[rng.below(maps.size())], free[rng.below(free.size())]});
  }
  return out;
}

template <railsan::dqn::DqnConfig (*Config)()>
void NetworkUpdate(benchmark::State& state) {
  const railsan::dqn::DqnConfig c = Config();
  railsan::base::Rng rng(3);
  const auto encoder = railsan::dqn::build_encoder(c, termini(), 1);
  Network online = railsan::dqn::build_network(c, encoder->shape(), rng);
  Network target = railsan::dqn::build_network(c, encoder->shape(), rng);
  target.copy_parameters_from(online);
  Adam adam(online.params(), AdamConfig{c.learning_rate});
  const int n = c.batch_size;
  const Matrix s = random_batch(n, encoder->shape().size(), rng);
  const Matrix s2 = random_batch(n, encoder->shape().size(), rng);
  std::vector<int> actions(static_cast<std::size_t>(n));
  std::vector<float> rewards(static_cast<std::size_t>(n));
  std::vector<bool> done(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    actions[static_cast<std::size_t>(i)] = static_cast<int>(rng.below(8));
    rewards[static_cast<std::size_t>(i)] = static_cast<float>(2.0 * rng.uniform01() - 1.0);
    done[static_cast<std::size_t>(i)] = rng.uniform01() < 0.05;
  }
  long updates = 0;
  for (auto _ : state) {
    const Matrix q_next = target.forward(s2);
    const Matrix q_choose = c.double_dqn ? online.forward(s2) : q_next;
    const std::vector<float> y = railsan::dqn::td_targets(q_next, q_choose, rewards, done, c.gamma, c.double_dqn);
    const Matrix q = online.forward(s);
    Matrix q_taken(n, 1), y_taken(n, 1);
    for (int i = 0; i < n; ++i) {
      q_taken(i, 0) = q(i, actions[static_cast<std::size_t>(i)]);
      y_taken(i, 0) = y[static_cast<std::size_t>(i)];
    }
    const Loss loss = huber(q_taken, y_taken, c.huber_delta);
    Matrix grad = Matrix::Zero(q.rows(), q.cols());
    for (int i = 0; i < n; ++i) grad(i, actions[static_cast<std::size_t>(i)]) = loss.grad(i, 0);
    online.backward(grad);
    adam.step();
    if (++updates % c.target_sync_every == 0) target.copy_parameters_from(online);
    benchmark::DoNotOptimize(loss.value);
  }
}

template <railsan::dqn::DqnConfig (*Config)()>
void LearnerUpdate(benchmark::State& state) {
  railsan::dqn::DqnConfig c = Config();
  railsan::base::Rng rng(4);
  railsan::dqn::DqnLearner learner(c, railsan::dqn::build_encoder(c, termini(), 1), 5);
  const auto obs = random_observations(2001, rng);
  for (std::size_t i = 0; i + 1 < obs.size(); ++i) {
    learner.replay().add({obs[i], static_cast<int>(rng.below(8)), static_cast<float>(2.0 * rng.uniform01() - 1.0),
                          obs[i + 1], rng.uniform01() < 0.05});
  }
  for (auto _ : state) benchmark::DoNotOptimize(learner.train_step());
}

template <railsan::dqn::DqnConfig (*Config)()>
void EncodeBatches(benchmark::State& state) {
  const railsan::dqn::DqnConfig c = Config();
  railsan::base::Rng rng(6);
  const auto encoder = railsan::dqn::build_encoder(c, termini(), 1);
  const auto obs = random_observations(2 * c.batch_size, rng);
  Matrix x(static_cast<Eigen::Index>(obs.size()), encoder->shape().size());
  for (auto _ : state) {
    for (std::size_t i = 0; i < obs.size(); ++i) encoder->encode(obs[i], x.row(static_cast<Eigen::Index>(i)).data());
    benchmark::DoNotOptimize(x.data());
  }
}

void Gemm(benchmark::State& state) {
  const auto n = static_cast<int>(state.range(0));
  railsan::base::Rng rng(7);
  const Matrix a = random_batch(n, n, rng), b = random_batch(n, n, rng);
  Matrix c(n, n);
  const auto rows = railsan::nn::gemm::strided(n, n), cols = railsan::nn::gemm::strided(n, 1);
  for (auto _ : state) {
    railsan::nn::gemm::multiply(n, n, n, {a.data(), rows.data(), cols.data()}, {b.data(), rows.data(), cols.data()},
                                {c.data(), rows.data(), cols.data()}, false);
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * n * n * n, benchmark::Counter::kIsIterationInvariantRate,
                                                 benchmark::Counter::kIs1000);
}

// One layer of the fast network at batch 32: range(0) = 1, 2, 3 (its convolutions) or 4 (the
// first dense layer); range(1) = 0 forward, 1 forward + weight gradient, 2 + input gradient too.
void FastLayer(benchmark::State& state) {
  railsan::base::Rng rng(5);
  const int batch = 32, which = static_cast<int>(state.range(0)), pass = static_cast<int>(state.range(1));
  std::unique_ptr<Layer> layer;
  if (which == 1) layer = std::make_unique<Conv2d>(Shape{4, 21, 21}, 16, 3, 1, 1, rng);
  if (which == 2) layer = std::make_unique<Conv2d>(Shape{16, 21, 21}, 32, 3, 2, 0, rng);
  if (which == 3) layer = std::make_unique<Conv2d>(Shape{32, 10, 10}, 32, 3, 2, 0, rng);
  if (which == 4) layer = std::make_unique<Linear>(512, 128, rng);
  const int in = which == 1 ? 4 * 441 : which == 2 ? 16 * 441 : which == 3 ? 32 * 100 : 512;
  const Matrix x = random_batch(batch, in, rng);
  const Matrix dy = random_batch(batch, layer->output_shape().size(), rng);
  for (auto _ : state) {
    Matrix y = layer->forward(x);
    benchmark::DoNotOptimize(y.data());
    if (pass == 1) layer->backward_params(dy);
    if (pass == 2) {
      Matrix dx = layer->backward(dy);
      benchmark::DoNotOptimize(dx.data());
    }
  }
  state.SetLabel(layer->describe());
}

BENCHMARK(Inference<paper_network>)->Name("PaperNetInference")->Unit(benchmark::kMillisecond);
BENCHMARK(InferenceHalf<paper_network>)->Name("PaperNetInferenceHalf")->Unit(benchmark::kMillisecond);
BENCHMARK(TrainStep<paper_network>)->Name("PaperNetTrainStep")->Arg(32)->Unit(benchmark::kMillisecond);
BENCHMARK(Inference<fast_network>)->Name("FastNetInference")->Unit(benchmark::kMillisecond);
BENCHMARK(TrainStep<fast_network>)->Name("FastNetTrainStep")->Arg(32)->Unit(benchmark::kMillisecond);
BENCHMARK(Gemm)->Arg(1024)->Unit(benchmark::kMillisecond);
BENCHMARK(NetworkUpdate<paper_config>)->Name("PaperNetUpdate")->Unit(benchmark::kMillisecond);
BENCHMARK(LearnerUpdate<paper_config>)->Name("PaperNetLearnerUpdate")->Unit(benchmark::kMillisecond);
BENCHMARK(EncodeBatches<paper_config>)->Name("PaperNetEncodeBatches")->Unit(benchmark::kMillisecond);
BENCHMARK(NetworkUpdate<fast_config>)->Name("FastNetUpdate")->Unit(benchmark::kMillisecond);
BENCHMARK(LearnerUpdate<fast_config>)->Name("FastNetLearnerUpdate")->Unit(benchmark::kMillisecond);
BENCHMARK(EncodeBatches<fast_config>)->Name("FastNetEncodeBatches")->Unit(benchmark::kMillisecond);
BENCHMARK(FastLayer)->Name("FastLayer")->ArgsProduct({{1, 2, 3, 4}, {0, 1, 2}})->ArgNames({"layer", "pass"})->Unit(benchmark::kMicrosecond);

}  // namespace

// As every railsan process does (app::init_process): freed memory stays with the allocator.
int main(int argc, char** argv) {
  railsan::app::keep_freed_memory();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
