// Each process's options are declared once (add_to) and written back once (to_argv): what a
// command line built from a set of options parses into is that set, and the launcher starts each
// child with the options of the run.
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <gtest/gtest.h>

#include "agent_options.h"
#include "launcher.h"
#include "server_options.h"

namespace railsan {
namespace {

template <typename Options>
Options parse(const std::vector<std::string>& args) {
  Options o;
  CLI::App app{"test"};
  o.add_to(app);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
  app.parse(reversed);
  return o;
}

server::ServerOptions every_server_option_changed() {
  server::ServerOptions o;
  o.domain = 17;
  o.map_path = "/maps/a station.yaml";
  o.config_path = "/cfg/c.yaml";
  o.overrides = {"spreading.period_steps=4", "clusters.count=3"};
  o.min_agents = 5;
  o.episodes = 7;
  o.first_episode = 31;
  o.seed = 18'446'744'073'709'551'557ULL;  // needs all 64 bits
  o.out = "/runs/x";
  o.force = true;
  o.frame_every_steps = 0;
  o.cell_px = 9;
  o.mode = server::Mode::realtime;
  o.action_timeout_ms = 123;
  o.tick_ms = 45;
  o.join_timeout_s = 600;
  o.max_missing_fraction = 0.1 + 0.2;  // not a short decimal: the round trip must keep every bit
  o.keep_samples = 41;
  o.max_agents = 6;
  o.progress = true;
  o.crowd = server::CrowdKind::wifi;
  o.heartbeat = "/tmp/hb";
  o.persist_every = 0;
  o.resume = true;
  o.security_dir = "/pki";
  o.ros2 = true;
  o.ros_domain = 42;
  return o;
}

agent::AgentOptions every_agent_option_changed() {
  agent::AgentOptions o;
  o.ros2 = true;
  o.ros_domain = 43;
  o.domain = 200;
  o.id = 65535;
  o.policy = "dqn";
  o.dqn_preset = "paper";
  o.load_dir = "/teams/t";
  o.save_dir = "/runs/x/team";
  o.checkpoint_every = 0;
  o.save_replay = true;
  o.eval = true;
  o.heartbeat = "/tmp/hb-agent";
  o.footprint_radius_cells = 0;
  o.speed_cells = 5;
  o.security_dir = "/pki";
  o.identity = "agent-9";
  return o;
}

TEST(ServerOptions, EveryOptionChangedParsesBackToTheSameOptions) {
  const server::ServerOptions o = every_server_option_changed();
  ASSERT_NE(o, server::ServerOptions{});
  EXPECT_EQ(parse<server::ServerOptions>(o.to_argv()), o);
}

TEST(ServerOptions, WritesOnlyWhatDiffersFromTheDefaultsBesideTheRequiredOptions) {
  server::ServerOptions o;
  o.map_path = "m.yaml";
  o.out = "r";
  o.mode = server::Mode::realtime;
  o.max_missing_fraction = 0.25;
  const std::vector<std::string> expected{"--map", "m.yaml", "--out", "r", "--mode", "realtime",
                                          "--max-missing-fraction", "0.25"};
  EXPECT_EQ(o.to_argv(), expected);
}

TEST(AgentOptions, EveryOptionChangedParsesBackToTheSameOptions) {
  const agent::AgentOptions o = every_agent_option_changed();
  ASSERT_NE(o, agent::AgentOptions{});
  EXPECT_EQ(parse<agent::AgentOptions>(o.to_argv()), o);
}

TEST(AgentOptions, WritesOnlyWhatDiffersFromTheDefaultsBesideTheId) {
  agent::AgentOptions o;
  o.id = 3;
  o.footprint_radius_cells = 2;
  o.save_replay = true;
  const std::vector<std::string> expected{"--id", "3", "--save-replay", "--footprint", "2"};
  EXPECT_EQ(o.to_argv(), expected);
}

TEST(OptionEnums, EachWordNamesOneValueAndBack) {
  EXPECT_EQ(server::parse_mode("lockstep"), server::Mode::lockstep);
  EXPECT_EQ(server::parse_mode("realtime"), server::Mode::realtime);
  EXPECT_EQ(server::to_string(server::Mode::realtime), "realtime");
  EXPECT_EQ(server::parse_crowd_kind("sim"), server::CrowdKind::sim);
  EXPECT_EQ(server::parse_crowd_kind("wifi"), server::CrowdKind::wifi);
  EXPECT_EQ(server::to_string(server::CrowdKind::wifi), "wifi");
  EXPECT_EQ(cli::parse_transport("shm"), cli::Transport::shm);
  EXPECT_EQ(cli::parse_transport("udp"), cli::Transport::udp);
  EXPECT_EQ(cli::parse_transport("discovery"), cli::Transport::discovery);
  EXPECT_EQ(cli::to_string(cli::Transport::discovery), "discovery");
  EXPECT_THROW(server::parse_mode("Lockstep"), std::invalid_argument);
  EXPECT_THROW(server::parse_crowd_kind(""), std::invalid_argument);
  EXPECT_THROW(cli::parse_transport("tcp"), std::invalid_argument);
}

TEST(OptionEnums, TheCommandLineRefusesAWordOutsideTheChoices) {
  EXPECT_THROW(parse<server::ServerOptions>({"--map", "m", "--out", "o", "--mode", "fast"}), CLI::ValidationError);
  EXPECT_THROW(parse<server::ServerOptions>({"--map", "m", "--out", "o", "--crowd", "people"}), CLI::ValidationError);
}

wifi::WifiOptions parse_wifi(const std::vector<std::string>& args) {
  wifi::WifiOptions o;
  CLI::App app{"test"};
  app.require_subcommand(1);
  o.add_to(app);
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  app.parse(reversed);
  return o;
}

TEST(WifiOptions, EachSubcommandWithEveryOptionChangedParsesBackToTheSameOptions) {
  wifi::WifiOptions replay;
  replay.command = wifi::WifiCommand::replay;
  replay.recording = "/rec/a day.json";
  replay.map_path = "/m.yaml";
  replay.station = "/wifi.yaml";
  replay.salt_file = "/salt";
  replay.report = "/r/wifi.json";
  replay.updates = {2.5, 30.0, 1.5, 0.0, 86400.0, 12, "/pki"};
  EXPECT_EQ(parse_wifi(replay.to_argv()), replay);

  wifi::WifiOptions simulate;
  simulate.command = wifi::WifiCommand::simulate;
  simulate.salt_file = "/salt";
  simulate.report = "/r/wifi.json";
  simulate.updates = {7.0, 90.0, 4.0, 15.0, 0.0, 3, ""};
  simulate.crowd = {8.25, 23.5, 0.3, 77, "none"};
  EXPECT_EQ(parse_wifi(simulate.to_argv()), simulate);

  wifi::WifiOptions generate;
  generate.command = wifi::WifiCommand::generate;
  generate.out = "/rec/out.csv";
  generate.station = "/wifi.yaml";
  generate.crowd = {0.0, 24.0, 2.0, 5, "/t.csv"};
  EXPECT_EQ(parse_wifi(generate.to_argv()), generate);
}

TEST(WifiOptions, WritesTheSubcommandFirstThenWhatDiffersFromTheDefaults) {
  wifi::WifiOptions o;
  o.command = wifi::WifiCommand::replay;
  o.recording = "r.csv";
  o.updates.speed = 0.0;
  o.crowd.seed = 9;  // not a replay option: not written
  const std::vector<std::string> expected{"replay", "r.csv", "--speed", "0"};
  EXPECT_EQ(o.to_argv(), expected);
}

// CLI11's message for a refused command line.
template <typename Options>
std::string refusal(const std::vector<std::string>& args) {
  try {
    (void)parse<Options>(args);
  } catch (const CLI::ParseError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(DdsOptions, EveryOptionChangedParsesBackToTheSameOptions) {
  cli::DdsOptions o;
  o.transport = cli::Transport::discovery;
  o.domain = 0;  // the default is -1 (pick one): 0 must be written
  o.security_dir = "/pki dir";
  ASSERT_NE(o, cli::DdsOptions{});
  EXPECT_EQ(parse<cli::DdsOptions>(o.to_argv()), o);
  const std::vector<std::string> expected{"--transport", "discovery", "--domain", "0", "--security", "/pki dir"};
  EXPECT_EQ(o.to_argv(), expected);
  EXPECT_TRUE(cli::DdsOptions{}.to_argv().empty());
}

TEST(DdsOptions, RefusesAValueOutsideItsRangeNamingTheOption) {
  EXPECT_NE(refusal<cli::DdsOptions>({"--domain", "233"}).find("--domain"), std::string::npos);
  EXPECT_NE(refusal<cli::DdsOptions>({"--domain", "-1"}).find("--domain"), std::string::npos);
  EXPECT_NE(refusal<cli::DdsOptions>({"--transport", "tcp"}).find("--transport"), std::string::npos);
  EXPECT_EQ(parse<cli::DdsOptions>({"--domain", "232"}).domain, 232);
}

// The options railsan run, train, eval and experiment take from railsan-server and railsan-agent.
TEST(SharedOptions, ACommandTakesJustTheNamedOptionsWithTheProcesssHelpAndRange) {
  CLI::App server_app{"server"}, agent_app{"agent"}, command{"command"};
  server::ServerOptions server_full, server_part;
  agent::AgentOptions agent_full, agent_part;
  server_full.add_to(server_app);
  agent_full.add_to(agent_app);
  server_part.add_to(command, {"--seed", "--frame-every", "--mode", "--action-timeout-ms", "--tick-ms"});
  agent_part.add_to(command, {"--checkpoint-every"});
  std::vector<std::string> names;
  for (const CLI::Option* o : command.get_options()) {
    if (o->get_name() == "--help") continue;
    names.push_back(o->get_name());
    const CLI::App& owner = o->get_name() == "--checkpoint-every" ? agent_app : server_app;
    EXPECT_EQ(o->get_description(), owner.get_option(o->get_name())->get_description()) << o->get_name();
    EXPECT_EQ(o->get_default_str(), owner.get_option(o->get_name())->get_default_str()) << o->get_name();
  }
  const std::vector<std::string> expected{"--seed",    "--frame-every", "--mode", "--action-timeout-ms",
                                          "--tick-ms", "--checkpoint-every"};
  EXPECT_EQ(names, expected);  // in the order railsan-server declares them, and no others
  std::vector<std::string> args{"9", "--checkpoint-every", "realtime", "--mode", "77", "--seed"};  // last first
  command.parse(args);
  EXPECT_EQ(server_part.seed, 77u);
  EXPECT_EQ(server_part.mode, server::Mode::realtime);
  EXPECT_EQ(agent_part.checkpoint_every, 9);
  CLI::App other{"other"};
  try {
    server_part.add_to(other, {"--seed", "--checkpoint-every"});
    ADD_FAILURE() << "--checkpoint-every is not railsan-server's";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("--checkpoint-every"), std::string::npos) << e.what();
  }
}

TEST(SharedOptions, RefuseAValueOutsideTheProcesssRangeNamingTheOption) {
  const std::vector<std::string> required{"--map", "m", "--out", "o"};
  const auto refused = [&](std::vector<std::string> args) {
    args.insert(args.begin(), required.begin(), required.end());
    return refusal<server::ServerOptions>(args);
  };
  for (const auto& [name, bad] : std::vector<std::pair<std::string, std::string>>{
           {"--frame-every", "-1"}, {"--action-timeout-ms", "0"}, {"--tick-ms", "0"}, {"--episodes", "0"},
           {"--cell-px", "33"}, {"--mode", "fast"}, {"--crowd", "people"}, {"--domain", "233"}, {"--seed", "-1"}}) {
    EXPECT_NE(refused({name, bad}).find(name), std::string::npos) << name << " " << bad << ": " << refused({name, bad});
  }
  EXPECT_NE(refusal<agent::AgentOptions>({"--id", "1", "--checkpoint-every", "-1"}).find("--checkpoint-every"),
            std::string::npos);
  EXPECT_NE(refusal<agent::AgentOptions>({"--id", "1", "--dqn-preset", "huge"}).find("--dqn-preset"), std::string::npos);
}

cli::LaunchOptions a_run() {
  cli::LaunchOptions l;
  l.server.map_path = "/m.yaml";
  l.server.out = "/runs/r";
  l.server.episodes = 3;
  l.server.seed = 99;
  l.server.mode = server::Mode::realtime;
  l.server.tick_ms = 20;
  l.agent.policy = "dqn";
  l.agent.load_dir = "/teams/t";
  l.agent.save_dir = "/runs/r/team";
  l.robots = 2;
  l.bodies = {{2, 1}, {1, 3}};
  l.dds.security_dir = "/pki";
  return l;
}

TEST(Launcher, StartsTheServerWithTheRunsOptionsAndItsOwnFleetOnTheDomainItPicked) {
  server::ServerOptions expected;
  expected.map_path = "/m.yaml";
  expected.out = "/runs/r";
  expected.episodes = 3;
  expected.seed = 99;
  expected.mode = server::Mode::realtime;
  expected.tick_ms = 20;
  expected.domain = 42;
  expected.min_agents = 2;
  expected.max_agents = 2;
  expected.progress = true;
  expected.security_dir = "/pki";
  EXPECT_EQ(parse<server::ServerOptions>(cli::server_options_for(a_run(), 42).to_argv()), expected);
}

TEST(Launcher, StartsEachAgentWithTheRunsOptionsItsNumberAndItsBody) {
  agent::AgentOptions expected;
  expected.policy = "dqn";
  expected.load_dir = "/teams/t";
  expected.save_dir = "/runs/r/team";
  expected.security_dir = "/pki";
  expected.domain = 42;
  expected.id = 1;
  expected.footprint_radius_cells = 1;
  expected.speed_cells = 3;
  EXPECT_EQ(parse<agent::AgentOptions>(cli::agent_options_for(a_run(), 1, 42).to_argv()), expected);
  // Without bodies an agent keeps its defaults: the server's footprint, speed 1.
  cli::LaunchOptions plain = a_run();
  plain.bodies.clear();
  const agent::AgentOptions a = parse<agent::AgentOptions>(cli::agent_options_for(plain, 0, 42).to_argv());
  EXPECT_EQ(a.id, 0u);
  EXPECT_EQ(a.footprint_radius_cells, -1);
  EXPECT_EQ(a.speed_cells, 1);
}

TEST(Launcher, StartsRailsanWifiWithTheRunsCrowdOnItsDomainAndItsReportInTheRunFolder) {
  cli::LaunchOptions l = a_run();
  l.server.crowd = server::CrowdKind::wifi;
  l.wifi.station = "/wifi.yaml";
  l.wifi.crowd.scale = 0.5;
  wifi::WifiOptions expected;
  expected.command = wifi::WifiCommand::simulate;
  expected.map_path = "/m.yaml";
  expected.station = "/wifi.yaml";
  expected.report = "/runs/r/wifi.json";
  expected.updates.speed = 15.0;
  expected.updates.linger_s = 86400.0;
  expected.updates.domain = 42;
  expected.updates.security_dir = "/pki";
  expected.crowd.from_h = 8.0;
  expected.crowd.to_h = 24.0;
  expected.crowd.scale = 0.5;
  expected.crowd.seed = 99;  // the run's
  EXPECT_EQ(parse_wifi(cli::wifi_options_for(l, 42).to_argv()), expected);
  l.wifi.recording = "/rec.csv";
  const wifi::WifiOptions replay = parse_wifi(cli::wifi_options_for(l, 42).to_argv());
  EXPECT_EQ(replay.command, wifi::WifiCommand::replay);
  EXPECT_EQ(replay.recording, "/rec.csv");
  EXPECT_EQ(replay.updates, expected.updates);
}

TEST(DashboardOptions, EveryOptionChangedParsesBackToTheSameOptions) {
  dashboard::DashboardOptions o;
  o.domain = 9;
  o.transport = dashboard::Transport::udp;
  o.bind = "0.0.0.0";
  o.port = 0;
  o.max_streams = 2;
  o.workers = 5;
  o.max_rate_hz = 2.5;
  o.cell_px = 3;
  o.security_dir = "/pki";
  EXPECT_EQ(parse<dashboard::DashboardOptions>(o.to_argv()), o);
  EXPECT_TRUE(dashboard::DashboardOptions{}.to_argv().empty());
  EXPECT_NE(refusal<dashboard::DashboardOptions>({"--port", "65536"}).find("--port"), std::string::npos);
  EXPECT_NE(refusal<dashboard::DashboardOptions>({"--transport", "tcp"}).find("--transport"), std::string::npos);
}

TEST(Launcher, StartsTheDashboardOnTheRunsDomainAndPortAsItsReadOnlyIdentity) {
  cli::LaunchOptions l = a_run();
  l.dashboard_port = 8081;
  const auto d = parse<dashboard::DashboardOptions>(cli::dashboard_options_for(l, 42).to_argv());
  EXPECT_EQ(d.domain, 42);
  EXPECT_EQ(d.port, 8081);
  EXPECT_EQ(d.security_dir, "/pki");
  EXPECT_EQ(d.bind, "127.0.0.1");
}

}  // namespace
}  // namespace railsan
