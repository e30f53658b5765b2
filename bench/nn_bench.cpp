// The paper-family DQN network on the full 2 x 100 x 172 state (conv 32 8x8/4, conv 64 4x4/2,
// conv 64 3x3/1, FC 512, 8 outputs) and the `fast` preset's network on its 4 x 21 x 21 window,
// one thread: single-state inference and one training step (batch 32: forward, Huber loss,
// backward, Adam), and inference with the dense layer in half precision (acting without
// learning). Issue 4's goals: inference <= 1 ms, train step <= 0.6x PyTorch's time on the
// same machine and thread count (bench/torch_compare.sh runs both).
//   build/bin/railsan-bench-nn --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "dqn/learner.h"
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
BENCHMARK(Inference<paper_network>)->Name("PaperNetInference")->Unit(benchmark::kMillisecond);
BENCHMARK(InferenceHalf<paper_network>)->Name("PaperNetInferenceHalf")->Unit(benchmark::kMillisecond);
BENCHMARK(TrainStep<paper_network>)->Name("PaperNetTrainStep")->Arg(32)->Unit(benchmark::kMillisecond);
BENCHMARK(Inference<fast_network>)->Name("FastNetInference")->Unit(benchmark::kMillisecond);
BENCHMARK(TrainStep<fast_network>)->Name("FastNetTrainStep")->Arg(32)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
