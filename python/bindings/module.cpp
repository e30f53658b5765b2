// railsan._core: the thin pybind11 layer under the `railsan` package (python/railsan). Every rule
// of the world stays in common/: this file converts arguments and arrays and releases the GIL
// around the work.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <chrono>
#include <mutex>

#include "base/rng.h"
#include "checkpoint/checkpoint_error.h"
#include "dqn/learner.h"
#include "env/vector_core.h"
#include "mapio/map_loader.h"
#include "runner/policies.h"
#include "sim/seeds.h"
#include "team.h"
#include "team_file.h"
#include "world.h"

namespace py = pybind11;
using railsan::env::EnvCore;
using railsan::env::EnvSpec;
using railsan::env::StepBatch;
using railsan::env::VectorCore;

namespace {

// What Python holds: a core and the lock that makes one object safe to use from several Python
// threads. The GIL is released first and the lock taken second, and the lock is let go before the
// GIL is taken back, so a thread that holds the GIL while it waits for the lock never blocks one
// that holds the lock (calls on one object take turns; calls on different objects run together).
struct Env {
  explicit Env(EnvSpec spec) : core(std::move(spec)) {}
  EnvCore core;
  std::mutex mutex;
};

struct Vector {
  Vector(const EnvSpec& spec, int num_envs, int threads) : core(spec, num_envs, threads) {}
  VectorCore core;
  std::mutex mutex;
};

struct Team {
  explicit Team(railsan::py::PolicyTeam t) : team(std::move(t)) {}
  railsan::py::PolicyTeam team;
  std::mutex mutex;
};

// Runs f on the object's core without the GIL, under its lock.
template <typename Holder, typename F>
decltype(auto) unlocked(Holder& h, F&& f) {
  py::gil_scoped_release release;
  std::lock_guard lock(h.mutex);
  return f(h.core);
}

// Runs f with the GIL held, under the object's lock (a read of a few values).
template <typename Holder, typename F>
decltype(auto) locked(Holder& h, F&& f) {
  std::lock_guard lock(h.mutex);
  return f(h.core);
}

template <typename T>
py::array_t<T> array_of(std::vector<py::ssize_t> shape) {
  return py::array_t<T>(shape);
}

py::array_t<float> observations_of(Env& env) {
  const railsan::nn::Shape s = env.core.observation_shape();
  auto out = array_of<float>({env.core.robots(), s.channels, s.rows, s.cols});
  float* data = out.mutable_data();
  unlocked(env, [&](const EnvCore& core) { core.observations(data); });
  return out;
}

py::array_t<float> state_of(Env& env) {
  const railsan::nn::Shape s = env.core.state_shape();
  auto out = array_of<float>({s.channels, s.rows, s.cols});
  float* data = out.mutable_data();
  unlocked(env, [&](const EnvCore& core) { core.state(data); });
  return out;
}

py::array_t<std::uint8_t> rgb_of(Env& env, int cell_px) {
  if (cell_px < 1 || cell_px > 32) throw std::invalid_argument("cell_px must be 1..32");
  const cv::Mat3b bgr = unlocked(env, [&](const EnvCore& core) { return core.render(cell_px); });
  auto out = array_of<std::uint8_t>({bgr.rows, bgr.cols, 3});
  auto view = out.mutable_unchecked<3>();
  for (int r = 0; r < bgr.rows; ++r) {
    for (int c = 0; c < bgr.cols; ++c) {
      const cv::Vec3b& p = bgr(r, c);
      view(r, c, 0) = p[2];
      view(r, c, 1) = p[1];
      view(r, c, 2) = p[0];
    }
  }
  return out;
}

py::array_t<std::int32_t> cells_of(Env& env) {
  const std::vector<railsan::sim::Cell> robots = locked(env, [](const EnvCore& core) { return core.episode().robots(); });
  auto out = array_of<std::int32_t>({static_cast<py::ssize_t>(robots.size()), 2});
  auto view = out.mutable_unchecked<2>();
  for (std::size_t k = 0; k < robots.size(); ++k) {
    view(static_cast<py::ssize_t>(k), 0) = robots[k].row;
    view(static_cast<py::ssize_t>(k), 1) = robots[k].col;
  }
  return out;
}

// The arrays of one batched step, allocated with the GIL held and filled without it.
struct BatchArrays {
  py::dict fields;
  StepBatch batch;
};

BatchArrays batch_arrays(const VectorCore& v) {
  const py::ssize_t n = v.num_envs(), k = v.robots();
  const railsan::nn::Shape s = v.observation_shape();
  BatchArrays b;
  auto put = [&](const char* name, auto array) {
    b.fields[name] = array;
    return array.mutable_data();
  };
  b.batch.observations = put("observations", array_of<float>({n, k, s.channels, s.rows, s.cols}));
  b.batch.rewards = put("rewards", array_of<double>({n, k}));
  b.batch.terminated = put("terminations", array_of<bool>({n, k}));
  b.batch.truncated = put("truncations", array_of<bool>({n, k}));
  b.batch.cells = put("cell", array_of<std::int32_t>({n, k, 2}));
  b.batch.clean_fraction = put("clean_fraction", array_of<double>({n}));
  b.batch.priority_left = put("priority_left", array_of<double>({n}));
  b.batch.steps = put("step", array_of<std::int32_t>({n}));
  b.batch.episodes = put("episode", array_of<std::int64_t>({n}));
  b.batch.reset = put("reset", array_of<bool>({n}));
  b.batch.final_clean_fraction = put("final_clean_fraction", array_of<double>({n}));
  b.batch.final_steps = put("final_step", array_of<std::int32_t>({n}));
  b.batch.final_priority_left = put("final_priority_left", array_of<double>({n}));
  return b;
}

py::dict team_file_of(const std::filesystem::path& dir) {
  const auto team = railsan::cli::read_team(dir);  // std::invalid_argument naming the file
  if (!team) {
    throw std::invalid_argument(
        dir.string() + ": not a team folder (no team.json; `railsan train --team DIR` makes one, teams/ holds the shipped ones)");
  }
  py::dict d;
  d["preset"] = team->preset;
  d["robots"] = team->robots;
  d["station"] = team->station;
  d["seed"] = team->seed;
  d["episodes"] = team->episodes;
  d["heterogeneous"] = !team->bodies.empty();
  return d;
}

// Robot-steps per second of EnvCore stepped from C++ with uniformly random actions (the
// benchmark's floor: no Python in the loop); `observe` also encodes every observation each step.
double bench_steps(const EnvSpec& spec, long steps, std::uint64_t seed, bool observe) {
  py::gil_scoped_release release;
  EnvCore env(spec);
  railsan::base::Rng rng(seed);
  std::vector<int> actions(static_cast<std::size_t>(env.robots()));
  std::vector<float> obs(env.observation_size() * static_cast<std::size_t>(env.robots()));
  std::uint64_t episode = 0;
  env.reset(railsan::sim::episode_seed(seed, static_cast<int>(++episode)));
  const auto start = std::chrono::steady_clock::now();
  for (long t = 0; t < steps; ++t) {
    for (int& a : actions) a = static_cast<int>(rng.next() % railsan::sim::kActionCount);
    env.step(actions);
    if (observe) env.observations(obs.data());
    if (env.done()) env.reset(railsan::sim::episode_seed(seed, static_cast<int>(++episode)));
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return static_cast<double>(steps) * env.robots() / seconds;
}

void bind_world(py::module_& m) {
  py::class_<EnvSpec>(m, "Spec", "a station, its config, a team size and an observation kind (make_spec)")
      .def_property_readonly("robots", [](const EnvSpec& s) { return s.robots; })
      .def_property_readonly("rows", [](const EnvSpec& s) { return s.map->rows(); })
      .def_property_readonly("cols", [](const EnvSpec& s) { return s.map->cols(); })
      .def_property_readonly("station", [](const EnvSpec& s) { return s.map->name; })
      .def_property_readonly("free_cells", [](const EnvSpec& s) { return s.map->free_cells(); })
      .def_property_readonly("resolution_m", [](const EnvSpec& s) { return s.map->resolution_m; })
      .def_property_readonly("max_steps", [](const EnvSpec& s) { return s.config.episode.max_steps; })
      .def_property_readonly("goal_clean_fraction", [](const EnvSpec& s) { return s.config.episode.goal_clean_fraction; })
      .def_property_readonly("penalty", [](const EnvSpec& s) { return s.config.cleaning.penalty; })
      .def_property_readonly("observation", [](const EnvSpec& s) { return std::string(railsan::env::name_of(s.observation)); })
      .def_property_readonly("free", [](const EnvSpec& s) {
        auto out = array_of<bool>({s.map->rows(), s.map->cols()});
        auto v = out.mutable_unchecked<2>();
        for (int r = 0; r < s.map->rows(); ++r)
          for (int c = 0; c < s.map->cols(); ++c) v(r, c) = s.map->free(r, c) != 0;
        return out;
      });
  m.def(
      "make_spec",
      [](std::optional<std::string> map, std::optional<std::string> config, std::vector<std::string> overrides, int robots,
         std::string observation, std::optional<long long> max_steps) {
        return railsan::py::make_spec({std::move(map), std::move(config), std::move(overrides), robots,
                                       std::move(observation), max_steps});
      },
      py::arg("map"), py::arg("config"), py::arg("overrides"), py::arg("robots"), py::arg("observation"),
      py::arg("max_steps"));
}

void bind_env(py::module_& m) {
  // Reads of the episode's figures: under the environment's lock, the GIL held.
  auto figure = [](auto get) { return [get](Env& e) { return locked(e, [&](const EnvCore& c) { return get(c); }); }; };
  py::class_<Env>(m, "Env", "one episode at a time of a Spec, every robot's observation encoded")
      .def(py::init<EnvSpec>(), py::arg("spec"))
      .def(
          "reset", [](Env& e, std::uint64_t seed) { unlocked(e, [&](EnvCore& c) { c.reset(seed); }); },
          py::arg("seed"))
      .def(
          "step",
          [](Env& e, const std::vector<int>& actions) {
            // Per robot: the reward (Eq. 2), the priority it cleaned (Eq. 1) and whether it moved.
            std::vector<double> rewards, cps;
            std::vector<bool> moved;
            bool done = false, reached = false;
            unlocked(e, [&](EnvCore& c) {
              const railsan::sim::StepOutcome& o = c.step(actions);
              for (const auto& r : o.robots) {
                rewards.push_back(r.reward);
                cps.push_back(r.cp);
                moved.push_back(r.moved);
              }
              done = o.done;
              reached = o.reached_goal;
            });
            return py::make_tuple(rewards, cps, moved, done, reached);
          },
          py::arg("actions"))
      .def("observations", &observations_of)
      .def("state", &state_of)
      .def("render", &rgb_of, py::arg("cell_px") = 4)
      .def_property_readonly("cells", &cells_of)
      .def_property_readonly("started", figure([](const EnvCore& c) { return c.started(); }))
      .def_property_readonly("done", figure([](const EnvCore& c) { return c.done(); }))
      .def_property_readonly("reached_goal", figure([](const EnvCore& c) { return c.episode().reached_goal(); }))
      .def_property_readonly("steps", figure([](const EnvCore& c) { return c.episode().steps_taken(); }))
      .def_property_readonly("seed", figure([](const EnvCore& c) { return c.episode().seed(); }))
      .def_property_readonly("clean_fraction", figure([](const EnvCore& c) { return c.episode().metrics().clean_fraction; }))
      .def_property_readonly("priority_left", figure([](const EnvCore& c) { return c.episode().metrics().priority_left; }))
      .def_property_readonly("clean_cells", figure([](const EnvCore& c) { return c.episode().metrics().clean_cells; }))
      .def_property_readonly("observation_shape",
                             [](const Env& e) {
                               const auto s = e.core.observation_shape();
                               return py::make_tuple(s.channels, s.rows, s.cols);
                             })
      .def_property_readonly("state_shape", [](const Env& e) {
        const auto s = e.core.state_shape();
        return py::make_tuple(s.channels, s.rows, s.cols);
      });

  py::class_<Vector>(m, "VectorEnv", "num_envs episodes of a Spec stepped together on threads")
      .def(py::init<const EnvSpec&, int, int>(), py::arg("spec"), py::arg("num_envs"), py::arg("threads"))
      .def_property_readonly("num_envs", [](const Vector& v) { return v.core.num_envs(); })
      .def_property_readonly("robots", [](const Vector& v) { return v.core.robots(); })
      .def_property_readonly("threads", [](const Vector& v) { return v.core.threads(); })
      .def_property_readonly("observation_shape",
                             [](const Vector& v) {
                               const auto s = v.core.observation_shape();
                               return py::make_tuple(s.channels, s.rows, s.cols);
                             })
      .def(
          "reset",
          [](Vector& v, std::uint64_t seed) {
            BatchArrays b = batch_arrays(v.core);
            unlocked(v, [&](VectorCore& c) { c.reset(seed, b.batch); });
            return b.fields;
          },
          py::arg("seed"))
      .def(
          "step",
          [](Vector& v, py::array_t<std::int64_t, py::array::c_style> actions) {
            if (actions.ndim() != 2 || actions.shape(0) != v.core.num_envs() || actions.shape(1) != v.core.robots()) {
              throw std::invalid_argument("actions must have the shape (num_envs, robots)");
            }
            BatchArrays b = batch_arrays(v.core);
            const std::int64_t* data = actions.data();
            unlocked(v, [&](VectorCore& c) { c.step(data, b.batch); });
            return b.fields;
          },
          py::arg("actions"));
}

void bind_teams(py::module_& m) {
  py::class_<Team>(m, "PolicyTeam", "robots driven from C++: a fixed policy or a trained team")
      .def_static(
          "fixed",
          [](const std::string& name, const EnvSpec& spec) {
            return std::make_unique<Team>(railsan::py::PolicyTeam::fixed(name, spec));
          },
          py::arg("name"), py::arg("spec"))
      .def_static(
          "trained",
          [](const std::filesystem::path& dir, const std::string& preset, const EnvSpec& spec) {
            return std::make_unique<Team>(railsan::py::PolicyTeam::trained(dir, preset, spec));
          },
          py::arg("dir"), py::arg("preset"), py::arg("spec"))
      .def(
          "act",
          [](Team& t, Env& e) {
            // The team's lock, then the environment's: always in this order.
            py::gil_scoped_release release;
            std::lock_guard team_lock(t.mutex);
            std::lock_guard env_lock(e.mutex);
            return t.team.act(e.core);
          },
          py::arg("env"))
      .def_property_readonly("name", [](const Team& t) { return t.team.name(); })
      .def_property_readonly("robots", [](const Team& t) { return t.team.robots(); });
  m.def("read_team", &team_file_of, py::arg("dir"));
  m.def("fixed_policy_names", [] {
    std::vector<std::string> names;
    for (const auto& kind : railsan::runner::robot_policies().kinds())
      if (!kind.learns) names.push_back(kind.name);
    return names;
  });
  m.def("preset_names", &railsan::dqn::preset_names);
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "railsan's C++ core: the station, its episodes, the robots' observations and policies";
  py::register_exception<railsan::sim::ConfigError>(m, "ConfigError", PyExc_ValueError);
  py::register_exception<railsan::mapio::MapError>(m, "MapError", PyExc_ValueError);
  py::register_exception<railsan::checkpoint::CheckpointError>(m, "CheckpointError", PyExc_ValueError);
  // std::invalid_argument reaches Python as ValueError, std::logic_error (a step before reset, after
  // the end) as RuntimeError: pybind11's own translation.
  m.def("episode_seed", &railsan::sim::episode_seed, py::arg("run_seed"), py::arg("episode"),
        "the seed of episode `episode` (1-based) of a run of seed `run_seed`, as railsan run plays it");
  m.def("agent_seed", &railsan::sim::agent_seed, py::arg("episode_seed"), py::arg("agent"));
  m.def("data_dir", [] { return railsan::py::data_dir().string(); });
  m.def("default_map", [] { return railsan::py::default_map_path().string(); });
  m.def("bench_steps", &bench_steps, py::arg("spec"), py::arg("steps"), py::arg("seed"), py::arg("observe"));
  m.attr("ACTION_NAMES") = std::vector<std::string>(railsan::sim::kActionNames.begin(), railsan::sim::kActionNames.end());
  bind_world(m);
  bind_env(m);
  bind_teams(m);
}
