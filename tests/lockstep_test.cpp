// The server's bookkeeping without DDS: which hellos the AgentRegistry accepts, which actions the
// LockstepCoordinator collects, and that every rejection leaves the state untouched.
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lockstep.h"

namespace railsan::server {
namespace {
using sim::Action;

constexpr std::uint32_t kProtocol = 1;
constexpr std::uint32_t kRun = 7;
constexpr std::uint32_t kRows = 10;
constexpr std::uint32_t kCols = 20;
constexpr std::uint64_t kHash = 0xABC;

AgentRegistry make_registry() { return AgentRegistry(kProtocol, kRun, kRows, kCols, kHash); }

Hello hello(std::uint32_t id, const std::string& owner, std::uint64_t incarnation = 1,
            const std::string& policy = "greedy") {
  Hello h;
  h.agent_id = id;
  h.protocol = kProtocol;
  h.incarnation = incarnation;
  h.policy = policy;
  h.run_id = kRun;
  h.map_rows = kRows;
  h.map_cols = kCols;
  h.map_hash = kHash;
  h.owner = owner;
  return h;
}

// "p<id>". (Not `"p" + std::to_string(id)`: GCC 12 raises a false -Wrestrict on that at -O3.)
std::string owner_of(std::uint32_t id) {
  std::string s = "p";
  s += std::to_string(id);
  return s;
}

using Ids = std::vector<std::uint32_t>;
using Actions = std::vector<std::optional<Action>>;

// ---------------------------------------------------------------------------------------------
// AgentRegistry

TEST(AgentRegistry, AcceptsAValidHello) {
  AgentRegistry reg = make_registry();
  EXPECT_EQ(reg.offer(hello(3, "p3", 11, "random")), std::nullopt);
  const AgentInfo* info = reg.find(3);
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(info->id, 3u);
  EXPECT_EQ(info->owner, "p3");
  EXPECT_EQ(info->incarnation, 11u);
  EXPECT_EQ(info->policy, "random");
  EXPECT_TRUE(info->alive);
  EXPECT_EQ(reg.live_agents(), (Ids{3}));
  EXPECT_EQ(reg.find(4), nullptr);
}

TEST(AgentRegistry, AFullFleetRefusesNewcomersButNotItsOwnAgentsAndFreesTheDeadOnesPlaces) {
  AgentRegistry reg(kProtocol, kRun, kRows, kCols, kHash, 1, 2);  // at most 2 alive
  EXPECT_EQ(reg.offer(hello(0, "p0")), std::nullopt);
  EXPECT_EQ(reg.offer(hello(1, "p1")), std::nullopt);
  EXPECT_EQ(reg.offer(hello(2, "p2")), Rejection::kFleetFull);
  EXPECT_EQ(reg.find(2), nullptr);                                // refused: not even remembered
  EXPECT_EQ(reg.offer(hello(0, "p0", 2)), std::nullopt);          // agent 0 says hello again: no newcomer
  EXPECT_EQ(reg.offer(hello(1, "px")), Rejection::kDuplicateAgent);  // its id from another process: as before
  EXPECT_EQ(reg.lose("p1"), (Ids{1}));
  EXPECT_EQ(reg.offer(hello(2, "p2")), std::nullopt);  // agent 1's place is free
  EXPECT_EQ(reg.offer(hello(1, "p1")), Rejection::kFleetFull);  // and now taken: 1 cannot come back
  EXPECT_EQ(reg.live_agents(), (Ids{0, 2}));

  AgentRegistry unlimited = make_registry();  // 0: no limit
  for (std::uint32_t id = 0; id < 300; ++id) EXPECT_EQ(unlimited.offer(hello(id, owner_of(id))), std::nullopt);
  EXPECT_EQ(unlimited.live_agents().size(), 300u);
}

TEST(AgentRegistry, ABodyIsTheAgentsOwnOrTheServersDefaultAndMustBeInRange) {
  AgentRegistry reg(kProtocol, kRun, kRows, kCols, kHash, 2);  // the server's footprint radius: 2
  Hello h = hello(1, "p1", 1, "greedy");  // footprint -1: the server's
  EXPECT_EQ(reg.offer(h), std::nullopt);
  EXPECT_EQ(reg.find(1)->body, (sim::RobotBody{2, 1}));
  h = hello(2, "p2", 1, "greedy");
  h.footprint_radius_cells = 0;
  h.speed_cells = 3;
  EXPECT_EQ(reg.offer(h), std::nullopt);
  EXPECT_EQ(reg.find(2)->body, (sim::RobotBody{0, 3}));
  for (auto [footprint, speed] : {std::pair{11, 1}, {-2, 1}, {1, 0}, {1, 6}}) {
    h = hello(3, "p3", 1, "greedy");
    h.footprint_radius_cells = footprint;
    h.speed_cells = speed;
    EXPECT_EQ(reg.offer(h), Rejection::kBadBody) << footprint << " " << speed;
  }
  EXPECT_EQ(reg.find(3), nullptr);  // refused: not registered
  EXPECT_STREQ(name_of(Rejection::kBadBody), "bad_body");
}

TEST(AgentRegistry, RejectsAnotherProtocol) {
  AgentRegistry reg = make_registry();
  Hello h = hello(3, "p3");
  h.protocol = 2;
  EXPECT_EQ(reg.offer(h), Rejection::kWrongProtocol);
  h.protocol = 0;
  EXPECT_EQ(reg.offer(h), Rejection::kWrongProtocol);
  EXPECT_EQ(reg.find(3), nullptr);
  EXPECT_TRUE(reg.live_agents().empty());
}

TEST(AgentRegistry, RejectsAnotherRun) {
  AgentRegistry reg = make_registry();
  Hello h = hello(3, "p3");
  h.run_id = 8;
  EXPECT_EQ(reg.offer(h), Rejection::kWrongRun);
  h.run_id = 6;
  EXPECT_EQ(reg.offer(h), Rejection::kWrongRun);
  EXPECT_EQ(reg.find(3), nullptr);
}

TEST(AgentRegistry, RejectsAnotherMap) {
  AgentRegistry reg = make_registry();
  {
    Hello h = hello(3, "p3");
    h.map_rows = 11;
    EXPECT_EQ(reg.offer(h), Rejection::kWrongMap);
  }
  {
    Hello h = hello(3, "p3");
    h.map_cols = 21;
    EXPECT_EQ(reg.offer(h), Rejection::kWrongMap);
  }
  {
    Hello h = hello(3, "p3");
    h.map_hash = 0xABD;
    EXPECT_EQ(reg.offer(h), Rejection::kWrongMap);
  }
  {
    Hello h = hello(3, "p3");  // transposed map
    h.map_rows = kCols;
    h.map_cols = kRows;
    EXPECT_EQ(reg.offer(h), Rejection::kWrongMap);
  }
  EXPECT_EQ(reg.find(3), nullptr);
  EXPECT_TRUE(reg.live_agents().empty());
}

// Issue 16: a policy name forged with commas and newlines became whole rows of episodes.csv.
TEST(AgentRegistry, RejectsAPolicyNameThatIsNotAPlainName) {
  AgentRegistry reg = make_registry();
  for (const std::string& bad : {std::string("greedy,1,1,2,999,1,0.99,0,0\n2"), std::string("a\nb"), std::string(""),
                                std::string(65, 'x'), std::string("gr\"eedy"), std::string("dqn policy"),
                                std::string("\xc3\xa9t\xc3\xa9"), std::string("a\0b", 3)}) {
    EXPECT_EQ(reg.offer(hello(1, "p1", 1, bad)), Rejection::kBadText) << bad;
  }
  EXPECT_TRUE(reg.live_agents().empty());
  EXPECT_EQ(reg.offer(hello(1, "p1", 1, std::string(64, 'x'))), std::nullopt);  // 64 characters: the limit
  EXPECT_EQ(reg.offer(hello(2, "p2", 1, "dqn:fast+v1.2_a-b")), std::nullopt);   // every allowed kind of character
}

TEST(AgentRegistry, RejectsALiveIdClaimedByAnotherOwner) {
  AgentRegistry reg = make_registry();
  ASSERT_EQ(reg.offer(hello(3, "p3", 1, "greedy")), std::nullopt);
  EXPECT_EQ(reg.offer(hello(3, "intruder", 2, "random")), Rejection::kDuplicateAgent);
  const AgentInfo* info = reg.find(3);
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(info->owner, "p3");
  EXPECT_EQ(info->incarnation, 1u);
  EXPECT_EQ(info->policy, "greedy");
  EXPECT_TRUE(info->alive);
}

TEST(AgentRegistry, TheSameOwnerMayRepeatItsHello) {
  AgentRegistry reg = make_registry();
  ASSERT_EQ(reg.offer(hello(3, "p3", 1, "greedy")), std::nullopt);
  EXPECT_EQ(reg.offer(hello(3, "p3", 1, "greedy")), std::nullopt);
  EXPECT_EQ(reg.offer(hello(3, "p3", 2, "random")), std::nullopt);
  const AgentInfo* info = reg.find(3);
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(info->incarnation, 2u);
  EXPECT_EQ(info->policy, "random");
  EXPECT_EQ(reg.live_agents(), (Ids{3}));
}

TEST(AgentRegistry, LoseKillsExactlyTheOwnersAgentsAndFreesTheirIds) {
  AgentRegistry reg = make_registry();
  ASSERT_EQ(reg.offer(hello(4, "A")), std::nullopt);
  ASSERT_EQ(reg.offer(hello(5, "B")), std::nullopt);
  ASSERT_EQ(reg.offer(hello(3, "A")), std::nullopt);
  EXPECT_EQ(reg.lose("A"), (Ids{3, 4}));
  ASSERT_NE(reg.find(3), nullptr);
  EXPECT_FALSE(reg.find(3)->alive);
  EXPECT_FALSE(reg.find(4)->alive);
  EXPECT_TRUE(reg.find(5)->alive);
  EXPECT_EQ(reg.live_agents(), (Ids{5}));
  // Already dead: nothing more to lose; an unknown owner holds nothing.
  EXPECT_TRUE(reg.lose("A").empty());
  EXPECT_TRUE(reg.lose("nobody").empty());

  // A dead id may be taken by a new owner.
  EXPECT_EQ(reg.offer(hello(3, "C", 9)), std::nullopt);
  ASSERT_NE(reg.find(3), nullptr);
  EXPECT_EQ(reg.find(3)->owner, "C");
  EXPECT_EQ(reg.find(3)->incarnation, 9u);
  EXPECT_TRUE(reg.find(3)->alive);
  EXPECT_EQ(reg.live_agents(), (Ids{3, 5}));
  // Now C holds it live, so A coming back is a duplicate.
  EXPECT_EQ(reg.offer(hello(3, "A")), Rejection::kDuplicateAgent);
  // Losing A again does not touch C's agent.
  EXPECT_TRUE(reg.lose("A").empty());
  EXPECT_EQ(reg.lose("C"), (Ids{3}));
}

TEST(AgentRegistry, LiveAgentsAreAscending) {
  AgentRegistry reg = make_registry();
  for (std::uint32_t id : {9u, 2u, 5u, 100u, 0u}) ASSERT_EQ(reg.offer(hello(id, owner_of(id))), std::nullopt);
  EXPECT_EQ(reg.live_agents(), (Ids{0, 2, 5, 9, 100}));
  reg.lose("p5");
  EXPECT_EQ(reg.live_agents(), (Ids{0, 2, 9, 100}));
}

// ---------------------------------------------------------------------------------------------
// LockstepCoordinator

class Lockstep : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(reg_.offer(hello(3, "p3")), std::nullopt);
    ASSERT_EQ(reg_.offer(hello(5, "p5")), std::nullopt);
    ASSERT_EQ(reg_.offer(hello(8, "p8")), std::nullopt);  // registered, not in the team
    co_.begin(kRun, 1, 0, {3, 5});
  }

  static ActionSample act(std::uint32_t id, int action, std::uint32_t episode = 1, std::uint32_t step = 0) {
    ActionSample a;
    a.agent_id = id;
    a.run_id = kRun;
    a.episode = episode;
    a.step = step;
    a.action = action;
    a.owner = owner_of(id);
    return a;
  }

  std::optional<Rejection> offer(const ActionSample& a) { return co_.offer(a, reg_); }

  // Offers a sample that must be rejected with `why`, and checks that nothing changed.
  void expect_rejected(const ActionSample& a, Rejection why) {
    const Actions before = co_.actions();
    const bool was_complete = co_.complete();
    const Ids was_waiting = co_.waiting_for();
    EXPECT_EQ(offer(a), why) << "agent " << a.agent_id << " action " << a.action;
    EXPECT_EQ(co_.actions(), before);
    EXPECT_EQ(co_.complete(), was_complete);
    EXPECT_EQ(co_.waiting_for(), was_waiting);
  }

  AgentRegistry reg_ = make_registry();
  LockstepCoordinator co_;
};

TEST_F(Lockstep, ValidActionsCompleteTheStepInTeamOrder) {
  EXPECT_EQ(co_.team(), (Ids{3, 5}));
  EXPECT_FALSE(co_.complete());
  EXPECT_EQ(co_.waiting_for(), (Ids{3, 5}));
  EXPECT_EQ(co_.actions(), (Actions{std::nullopt, std::nullopt}));

  EXPECT_EQ(offer(act(5, 6)), std::nullopt);  // W, sent first
  EXPECT_FALSE(co_.complete());
  EXPECT_EQ(co_.waiting_for(), (Ids{3}));
  EXPECT_EQ(offer(act(3, 1)), std::nullopt);  // NE
  EXPECT_TRUE(co_.complete());
  EXPECT_TRUE(co_.waiting_for().empty());
  EXPECT_EQ(co_.actions(), (Actions{Action::NE, Action::W}));
}

TEST_F(Lockstep, AcceptsEveryOneOfTheEightActions) {
  for (int a = 0; a < sim::kActionCount; ++a) {
    co_.begin(kRun, 1, static_cast<std::uint32_t>(a), {3, 5});
    EXPECT_EQ(offer(act(3, a, 1, static_cast<std::uint32_t>(a))), std::nullopt) << a;
    EXPECT_EQ(co_.actions()[0], static_cast<Action>(a));
  }
}

TEST_F(Lockstep, RejectsAnotherRun) {
  ActionSample a = act(3, 0);
  a.run_id = 6;
  expect_rejected(a, Rejection::kWrongRun);
  a.run_id = 8;
  expect_rejected(a, Rejection::kWrongRun);
}

TEST_F(Lockstep, RejectsAnIdThatNeverSaidHello) {
  expect_rejected(act(42, 0), Rejection::kUnknownAgent);
  // A refused hello does not make an agent known either.
  Hello h = hello(43, "p43");
  h.map_hash = 0;
  ASSERT_EQ(reg_.offer(h), Rejection::kWrongMap);
  expect_rejected(act(43, 0), Rejection::kUnknownAgent);
}

TEST_F(Lockstep, RejectsAnActionWrittenByAnotherOwner) {
  ActionSample a = act(3, 0);
  a.owner = "p5";
  expect_rejected(a, Rejection::kNotOwner);
  a.owner = "";
  expect_rejected(a, Rejection::kNotOwner);
}

TEST_F(Lockstep, RejectsARegisteredAgentThatIsNotInTheTeam) {
  expect_rejected(act(8, 0), Rejection::kNotInTeam);
}

TEST_F(Lockstep, RejectsAnotherEpisode) {
  expect_rejected(act(3, 0, 2, 0), Rejection::kWrongEpisode);
  expect_rejected(act(3, 0, 0, 0), Rejection::kWrongEpisode);
}

TEST_F(Lockstep, RejectsStaleAndFutureSteps) {
  expect_rejected(act(3, 0, 1, 1), Rejection::kWrongStep);  // future
  co_.begin(kRun, 1, 5, {3, 5});
  expect_rejected(act(3, 0, 1, 4), Rejection::kWrongStep);  // stale
  expect_rejected(act(3, 0, 1, 6), Rejection::kWrongStep);  // future
  EXPECT_EQ(offer(act(3, 0, 1, 5)), std::nullopt);
}

TEST_F(Lockstep, RejectsAnActionOutsideTheEight) {
  expect_rejected(act(3, 8), Rejection::kBadAction);
  expect_rejected(act(3, -1), Rejection::kBadAction);
  expect_rejected(act(3, 1000), Rejection::kBadAction);
}

TEST_F(Lockstep, TheFirstActionCountsAndASecondIsRejected) {
  ASSERT_EQ(offer(act(3, 2)), std::nullopt);  // E
  expect_rejected(act(3, 4), Rejection::kDuplicateAction);
  expect_rejected(act(3, 2), Rejection::kDuplicateAction);  // even the same one
  EXPECT_EQ(co_.actions(), (Actions{Action::E, std::nullopt}));
  // Also once the step is complete: it stays complete with the first actions.
  ASSERT_EQ(offer(act(5, 7)), std::nullopt);  // NW
  ASSERT_TRUE(co_.complete());
  expect_rejected(act(5, 0), Rejection::kDuplicateAction);
  expect_rejected(act(5, 8), Rejection::kBadAction);
  EXPECT_EQ(co_.actions(), (Actions{Action::E, Action::NW}));
}

TEST_F(Lockstep, ADroppedAgentIsNotWaitedFor) {
  co_.drop(5);
  EXPECT_FALSE(co_.complete());
  EXPECT_EQ(co_.waiting_for(), (Ids{3}));
  ASSERT_EQ(offer(act(3, 3)), std::nullopt);  // SE
  EXPECT_TRUE(co_.complete());
  EXPECT_TRUE(co_.waiting_for().empty());
  EXPECT_EQ(co_.actions(), (Actions{Action::SE, std::nullopt}));
}

TEST_F(Lockstep, DroppingAfterTheActionArrivedStillCompletes) {
  ASSERT_EQ(offer(act(3, 0)), std::nullopt);
  EXPECT_FALSE(co_.complete());
  co_.drop(5);
  EXPECT_TRUE(co_.complete());
  EXPECT_EQ(co_.actions(), (Actions{Action::N, std::nullopt}));
}

TEST_F(Lockstep, DroppingAnIdOutsideTheTeamChangesNothing) {
  co_.drop(8);
  co_.drop(42);
  EXPECT_EQ(co_.waiting_for(), (Ids{3, 5}));
  EXPECT_FALSE(co_.complete());
}

TEST_F(Lockstep, ADroppedAgentStaysOutForTheRestOfTheEpisode) {
  co_.drop(5);
  expect_rejected(act(5, 0), Rejection::kNotInTeam);
  // Its process comes back (same owner says hello again): still out in this episode.
  ASSERT_EQ(reg_.offer(hello(5, "p5", 2)), std::nullopt);
  expect_rejected(act(5, 0), Rejection::kNotInTeam);
  // The next step of the same episode, same team.
  co_.begin(kRun, 1, 1, {3, 5});
  EXPECT_EQ(co_.waiting_for(), (Ids{3}));
  expect_rejected(act(5, 0, 1, 1), Rejection::kNotInTeam);
  ASSERT_EQ(offer(act(3, 0, 1, 1)), std::nullopt);
  EXPECT_TRUE(co_.complete());
  EXPECT_EQ(co_.actions(), (Actions{Action::N, std::nullopt}));
}

TEST_F(Lockstep, ANewTeamForgetsTheDrop) {
  co_.drop(5);
  co_.begin(kRun, 2, 0, {3, 5, 8});
  EXPECT_EQ(co_.waiting_for(), (Ids{3, 5, 8}));
  EXPECT_EQ(offer(act(5, 4, 2, 0)), std::nullopt);
  EXPECT_EQ(co_.actions(), (Actions{std::nullopt, Action::S, std::nullopt}));
}

// Regression (fixed; was server/lockstep.cpp:73, LockstepCoordinator::begin): dropped_ was reset only when
// the team vector changed (`if (team != team_)`), not when a new episode starts. lockstep.cpp:86 says a
// dropped agent "stays out until the next episode, even if its process came back", and the server
// (server_app.cpp play_episode) begins every episode with registry_.live_agents(): an agent that
// was lost in episode 1 and came back with the same id before episode 2 gives the same team
// {3, 5}, so it stays dropped for the whole of episode 2 — its robot idles although its agent is
// alive and acting. begin() now also clears dropped_ on a new (run, episode).
TEST_F(Lockstep, TheNextEpisodeWithTheSameTeamForgetsTheDrop) {
  co_.drop(5);
  ASSERT_EQ(reg_.offer(hello(5, "p5", 2)), std::nullopt);  // it came back
  co_.begin(kRun, 2, 0, {3, 5});
  EXPECT_EQ(co_.waiting_for(), (Ids{3, 5}));
  EXPECT_EQ(offer(act(5, 4, 2, 0)), std::nullopt);
  EXPECT_EQ(co_.actions(), (Actions{std::nullopt, Action::S}));
}

TEST_F(Lockstep, TheNextStepClearsTheActions) {
  ASSERT_EQ(offer(act(3, 0)), std::nullopt);
  ASSERT_EQ(offer(act(5, 1)), std::nullopt);
  ASSERT_TRUE(co_.complete());
  co_.begin(kRun, 1, 1, {3, 5});
  EXPECT_FALSE(co_.complete());
  EXPECT_EQ(co_.waiting_for(), (Ids{3, 5}));
  EXPECT_EQ(co_.actions(), (Actions{std::nullopt, std::nullopt}));
  expect_rejected(act(3, 0, 1, 0), Rejection::kWrongStep);  // last step's action, late
  EXPECT_EQ(offer(act(3, 5, 1, 1)), std::nullopt);           // no longer a duplicate
  EXPECT_EQ(co_.actions(), (Actions{Action::SW, std::nullopt}));
}

TEST_F(Lockstep, WaitingForListsExactlyTheMissingUndroppedIds) {
  co_.begin(kRun, 1, 0, {8, 3, 5});
  EXPECT_EQ(co_.waiting_for(), (Ids{8, 3, 5}));  // in team order
  ASSERT_EQ(offer(act(3, 0)), std::nullopt);
  EXPECT_EQ(co_.waiting_for(), (Ids{8, 5}));
  co_.drop(8);
  EXPECT_EQ(co_.waiting_for(), (Ids{5}));
  ASSERT_EQ(offer(act(5, 0)), std::nullopt);
  EXPECT_TRUE(co_.waiting_for().empty());
  EXPECT_TRUE(co_.complete());
}

// ---------------------------------------------------------------------------------------------
// RejectionCounts and names

TEST(RejectionCounts, AddReturnsTheRunningCountAndTotalSumsTheKinds) {
  RejectionCounts counts;
  EXPECT_EQ(counts.total(), 0u);
  EXPECT_EQ(counts.add(Rejection::kWrongRun), 1u);
  EXPECT_EQ(counts.add(Rejection::kWrongRun), 2u);
  EXPECT_EQ(counts.add(Rejection::kBadAction), 1u);
  EXPECT_EQ(counts.add(Rejection::kWrongRun), 3u);
  EXPECT_EQ(counts.add(Rejection::kDuplicateAction), 1u);
  EXPECT_EQ(counts[Rejection::kWrongRun], 3u);
  EXPECT_EQ(counts[Rejection::kBadAction], 1u);
  EXPECT_EQ(counts[Rejection::kDuplicateAction], 1u);
  EXPECT_EQ(counts[Rejection::kNotOwner], 0u);
  EXPECT_EQ(counts.total(), 5u);

  RejectionCounts every;
  for (int k = 0; k < kRejectionKinds; ++k)
    for (int n = 0; n <= k; ++n) every.add(static_cast<Rejection>(k));
  for (int k = 0; k < kRejectionKinds; ++k)
    EXPECT_EQ(every[static_cast<Rejection>(k)], static_cast<std::uint64_t>(k + 1));
  const auto kinds = static_cast<std::uint64_t>(kRejectionKinds);
  EXPECT_EQ(every.total(), kinds * (kinds + 1) / 2);
}

TEST(RejectionNames, EveryKindHasADistinctNonEmptyName) {
  std::set<std::string> names;
  for (int k = 0; k < kRejectionKinds; ++k) {
    const char* name = name_of(static_cast<Rejection>(k));
    ASSERT_NE(name, nullptr) << k;
    EXPECT_FALSE(std::string(name).empty()) << k;
    EXPECT_NE(std::string(name), "?") << k;  // the fallback for values outside the enum
    names.insert(name);
  }
  EXPECT_EQ(names.size(), static_cast<std::size_t>(kRejectionKinds));
  EXPECT_EQ(kRejectionKinds, 18);  // the enum as documented in lockstep.h
}

TEST_F(Lockstep, AClosedStepRefusesLateActionsAfterCheckingWhoSentThem) {
  co_.close();
  // Identity is checked first: a stranger is still an unknown agent and an outsider still not in
  // the team, not merely late.
  expect_rejected(act(99, 2), Rejection::kUnknownAgent);
  expect_rejected(act(8, 2), Rejection::kNotInTeam);
  expect_rejected(act(3, 2), Rejection::kWrongStep);
  co_.begin(kRun, 1, 1, {3, 5});  // the next step opens again
  EXPECT_EQ(offer(act(3, 2, 1, 1)), std::nullopt);
}

}  // namespace
}  // namespace railsan::server
