// Whose Fast DDS files in /dev/shm are whose: dds::shm_family, dds::clean_shared_memory, the tests'
// ShmGuard and `railsan run`'s clean-up after a kill, beside "foreign" DDS processes (started
// without this test's mark, so to the checks they are another application on the host).
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <fstream>

#include <gtest/gtest.h>

#include "dds/domain_probe.h"
#include "dds/shm_cleanup.h"
#include "process_support.h"

namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using railsan::dds::clean_shared_memory;
using railsan::dds::shm_family;
using namespace railsan::test;

void touch(const fs::path& p) { std::ofstream(p) << ""; }

std::string profile_env() {
  return "FASTRTPS_DEFAULT_PROFILES_FILE=" + std::string(RAILSAN_SOURCE_DATA_DIR) + "/deploy/fastdds/shm.xml";
}
std::string port_family(int port) { return "fastrtps_port" + std::to_string(port); }

// A railsan-server on `domain` waiting for `agents`; foreign ones run without this test's mark.
std::unique_ptr<Process> server(int domain, int agents, const fs::path& dir, bool foreign, int join_timeout_s = 60) {
  std::vector<std::string> argv{bin("railsan-server"), "--domain", std::to_string(domain), "--map", default_map(),
                                "--agents", std::to_string(agents), "--episodes", "1", "--set", "episode.max_steps=5",
                                "--join-timeout", std::to_string(join_timeout_s), "--out", (dir / "run").string(),
                                "--force"};
  if (foreign) argv.insert(argv.begin(), {"/usr/bin/env", "-u", kOwnerVariable});
  return std::make_unique<Process>(argv, dir / "server.out", dir / "server.err", std::vector<std::string>{profile_env()});
}

// The families process `pid` holds once its participant is up on `domain`: a data segment and the
// three ports a first participant of domain d opens (7400 + 250 d for multicast discovery, + 10 and
// + 11 for its unicast metatraffic and user traffic).
std::set<std::string> families_once_on(pid_t pid, int domain) {
  const int base = 7400 + 250 * domain;
  std::set<std::string> held;
  eventually([&] {
    held = railsan::dds::shm_families_held_by(pid);
    return held.size() == 4 && held.count(port_family(base)) && held.count(port_family(base + 10)) &&
           held.count(port_family(base + 11));
  }, 10s);
  return held;
}
std::string joined(const std::set<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += n + " ";
  return out;
}
// Of `families`, those with a file in /dev/shm now.
std::set<std::string> on_disk(const std::set<std::string>& families) {
  std::set<std::string> present;
  for (const auto& f : families) {
    for (const std::string& name : {f, f + "_el", f + "_sl", "sem." + f + "_mutex"}) {
      if (fs::exists(fs::path("/dev/shm") / name)) present.insert(f);
    }
  }
  return present;
}
std::string joined_with_holders(const std::set<std::string>& names, ShmGuard& guard) {
  std::string out;
  for (const auto& n : names) out += n + " (" + guard.seen_in(n) + ") ";
  return out;
}

TEST(ShmFamily, NamesEachFastDdsFileAfterWhatItBelongsTo) {
  EXPECT_EQ(shm_family("fastrtps_port26660"), "fastrtps_port26660");
  EXPECT_EQ(shm_family("fastrtps_port26660_el"), "fastrtps_port26660");
  EXPECT_EQ(shm_family("fastrtps_port26650_sl"), "fastrtps_port26650");
  EXPECT_EQ(shm_family("sem.fastrtps_port26650_mutex"), "fastrtps_port26650");
  EXPECT_EQ(shm_family("fastrtps_a51e6f016e9279c2"), "fastrtps_a51e6f016e9279c2");
  EXPECT_EQ(shm_family("fastrtps_a51e6f016e9279c2_el"), "fastrtps_a51e6f016e9279c2");
  for (const char* other : {"fastrtps_a51e6f01", "fastrtps_portx", "fastrtps_port123456", "sem.fastrtps_port1",
                            "cyclonedds_x", "sem.fastrtps_a51e6f016e9279c2_mutex", "fastrtps_A51E6F016E9279C2"}) {
    EXPECT_EQ(shm_family(other), "") << other;
  }
}

// In a scratch folder: only the families given, and of those only the ones whose locks nobody holds.
TEST(ShmCleanup, RemovesOnlyTheGivenFamiliesThatNoLiveProcessHolds) {
  ScratchDir shm("railsan_shm");
  const std::vector<std::string> files{
      "fastrtps_port100",    "fastrtps_port100_el", "sem.fastrtps_port100_mutex",  // ours, dead
      "fastrtps_port101",    "sem.fastrtps_port101_mutex",                         // ours, its lock file lost
      "fastrtps_port102",    "fastrtps_port102_sl", "sem.fastrtps_port102_mutex",  // ours, a live multicast listener
      "fastrtps_0123456789abcdef", "fastrtps_0123456789abcdef_el",                 // ours, dead
      "fastrtps_port200",    "fastrtps_port200_el",                                // not given: someone else's
      "fastrtps_fedcba9876543210", "fastrtps_fedcba9876543210_el"};
  for (const auto& f : files) touch(shm / f);
  const int listener = open((shm / "fastrtps_port102_sl").c_str(), O_RDONLY);
  ASSERT_EQ(flock(listener, LOCK_SH), 0);
  EXPECT_TRUE(railsan::dds::shm_family_in_use("fastrtps_port102", shm.path()));
  EXPECT_FALSE(railsan::dds::shm_family_in_use("fastrtps_port100", shm.path()));

  const auto removed = clean_shared_memory({"fastrtps_port100", "fastrtps_port101", "fastrtps_port102",
                                            "fastrtps_0123456789abcdef"}, shm.path());
  std::set<std::string> names;
  for (const auto& p : removed) names.insert(p.filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"fastrtps_port100", "fastrtps_port100_el", "sem.fastrtps_port100_mutex",
                                          "fastrtps_port101", "sem.fastrtps_port101_mutex", "fastrtps_0123456789abcdef",
                                          "fastrtps_0123456789abcdef_el"}));
  for (const char* kept : {"fastrtps_port102", "fastrtps_port102_sl", "sem.fastrtps_port102_mutex", "fastrtps_port200",
                           "fastrtps_port200_el", "fastrtps_fedcba9876543210", "fastrtps_fedcba9876543210_el"}) {
    EXPECT_TRUE(fs::exists(shm / kept)) << kept;
  }
  close(listener);
}

// A server of ours and a foreign one, both killed with SIGKILL: the guard reports exactly our
// server's files (its data segment and the three ports a participant of domain d opens:
// 7400 + 250 d for multicast discovery, + 10 and + 11 for its unicast ports), not the foreign ones,
// and removes ours only.
TEST(ShmGuard, ReportsWhatOurKilledProcessLeftAndNotWhatAForeignOneLeft) {
  ScratchDir dir("railsan_shm");
  fs::create_directories(dir / "ours");
  fs::create_directories(dir / "foreign");
  ShmGuard guard;
  const int ours_domain = test_domain(50);
  auto ours = server(ours_domain, 1, dir / "ours", false);
  ASSERT_TRUE(eventually([&] { return railsan::dds::domain_in_use(ours_domain); }, 10s));
  const int foreign_domain = test_domain(51);
  ASSERT_NE(foreign_domain, ours_domain);
  auto foreign = server(foreign_domain, 1, dir / "foreign", true);
  const std::set<std::string> foreign_files = families_once_on(foreign->pid(), foreign_domain);
  const std::set<std::string> our_files = families_once_on(ours->pid(), ours_domain);
  // Fast DDS opens and at once removes a probe segment when a participant starts (it checks that
  // shared memory works): the guard may see our server hold one, which is ours and is gone.
  ASSERT_TRUE(eventually([&] { return on_disk(guard.owned()) == our_files; }, 5s))
      << "the guard saw " << joined_with_holders(guard.owned(), guard) << "; our server (" << ours->pid() << ") holds "
      << joined(our_files) << "; the foreign one " << joined(foreign_files);
  for (const auto& f : foreign_files) EXPECT_EQ(guard.owned().count(f), 0u) << f << " is not ours";

  ours->signal(SIGKILL);
  foreign->signal(SIGKILL);
  ASSERT_TRUE(ours->wait_for(5s));
  ASSERT_TRUE(foreign->wait_for(5s));

  const int base = 7400 + 250 * ours_domain;
  std::set<std::string> expected{port_family(base), port_family(base) + "_sl", "sem." + port_family(base) + "_mutex"};
  for (const int port : {base + 10, base + 11}) {
    expected.insert({port_family(port), port_family(port) + "_el", "sem." + port_family(port) + "_mutex"});
  }
  std::string segment;
  for (const auto& f : our_files) {
    if (f.rfind("fastrtps_port", 0) != 0) segment = f;
  }
  ASSERT_EQ(our_files.size(), 4u) << "three ports and one data segment";
  expected.insert({segment, segment + "_el"});
  EXPECT_EQ(guard.leftovers(), expected);

  const auto removed = guard.remove_leftovers();
  EXPECT_EQ(removed.size(), expected.size());
  EXPECT_TRUE(guard.leftovers().empty());
  std::size_t foreign_left = 0;
  for (const auto& n : shm_entries()) foreign_left += foreign_files.count(shm_family(n));
  EXPECT_EQ(foreign_left, 11u) << "the foreign server's files are all still there";
  clean_shared_memory(foreign_files);  // the foreign "application" cleans up after itself
}

// `railsan run` cleans up after a kill (a Discovery Server run always does); it must not touch a
// foreign run that is still waiting for its agents. It did: it removed every port without a _el,
// and a multicast discovery port has a _sl; the foreign server then never heard of its agents
// ("only 0 of 1 agent(s) joined").
TEST(ShmCleanup, ARunCleaningUpAfterAKillLeavesAnotherRunAlone) {
  ScratchDir dir("railsan_shm");
  fs::create_directories(dir / "foreign");
  ShmGuard guard;
  const int foreign_domain = test_domain(52);
  auto foreign = server(foreign_domain, 1, dir / "foreign", true, std::stoi(join_timeout()));
  const std::set<std::string> foreign_files = families_once_on(foreign->pid(), foreign_domain);

  const std::string run = bin("railsan") + " run --robots 1 --policy greedy --transport discovery --episodes 1 --set "
                          "episode.max_steps=5 --no-progress --log-level warn --force --out " + (dir / "run").string() +
                          " 2>" + (dir / "run.err").string();
  ASSERT_EQ(std::system(run.c_str()), 0) << read_file(dir / "run.err");
  for (const auto& f : foreign_files) {
    EXPECT_TRUE(fs::exists("/dev/shm/" + f)) << f << " of the foreign run was removed";
  }
  // The foreign run goes on: its agent joins and the episode is played.
  Process agent({"/usr/bin/env", "-u", kOwnerVariable, bin("railsan-agent"), "--domain", std::to_string(foreign_domain),
                 "--id", "0", "--policy", "greedy"},
                dir / "agent.out", dir / "agent.err", {profile_env()});
  railsan::dds::ShmOwnership foreign_owned;  // to clean up after the foreign run if it fails
  foreign_owned.observe(foreign->pid());
  eventually([&] {
    foreign_owned.observe(agent.pid());
    foreign_owned.observe(foreign->pid());
    return foreign->wait_for(0ms);
  }, 40s);
  EXPECT_TRUE(foreign->wait_for(0ms));
  EXPECT_EQ(foreign->status(), 0) << read_file(dir / "foreign" / "server.err");
  EXPECT_TRUE(agent.wait_for(10s));
  foreign->signal(SIGKILL);
  agent.signal(SIGKILL);
  foreign->wait_for(5s);
  agent.wait_for(5s);
  clean_shared_memory(foreign_owned.families());
}

}  // namespace
