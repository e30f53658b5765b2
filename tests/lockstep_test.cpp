// The server's bookkeeping without DDS: which hellos the AgentRegistry accepts (once they passed
// protocol::hello_error), which actions the LockstepCoordinator collects, and that every rejection
// leaves the state untouched.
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

constexpr std::uint32_t kRun = 7;
constexpr sim::RobotBody kBody{1, 1};

AgentRegistry make_registry() { return AgentRegistry(); }

// A hello that passed protocol::hello_error (tests/wire_mapping_test.cpp checks those checks).
Hello hello(std::uint32_t id, const std::string& owner, std::uint64_t incarnation = 1,
            const std::string& policy = "greedy") {
  Hello h;
  h.agent_id = id;
  h.incarnation = incarnation;
  h.policy = policy;
  h.run_id = kRun;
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
  EXPECT_EQ(reg.offer(hello(3, "p3", 11, "random"), kBody), std::nullopt);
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
  AgentRegistry reg(2);  // at most 2 alive
  EXPECT_EQ(reg.offer(hello(0, "p0"), kBody), std::nullopt);
  EXPECT_EQ(reg.offer(hello(1, "p1"), kBody), std::nullopt);
  EXPECT_EQ(reg.offer(hello(2, "p2"), kBody), Rejection::kFleetFull);
  EXPECT_EQ(reg.find(2), nullptr);                                // refused: not even remembered
  EXPECT_EQ(reg.offer(hello(0, "p0", 2), kBody), std::nullopt);          // agent 0 says hello again: no newcomer
  EXPECT_EQ(reg.offer(hello(1, "px"), kBody), Rejection::kDuplicateAgent);  // its id from another process: as before
  EXPECT_EQ(reg.lose("p1"), (Ids{1}));
  EXPECT_EQ(reg.offer(hello(2, "p2"), kBody), std::nullopt);  // agent 1's place is free
  EXPECT_EQ(reg.offer(hello(1, "p1"), kBody), Rejection::kFleetFull);  // and now taken: 1 cannot come back
  EXPECT_EQ(reg.live_agents(), (Ids{0, 2}));

  AgentRegistry unlimited = make_registry();  // 0: no limit
  for (std::uint32_t id = 0; id < 300; ++id) EXPECT_EQ(unlimited.offer(hello(id, owner_of(id)), kBody), std::nullopt);
  EXPECT_EQ(unlimited.live_agents().size(), 300u);
}

TEST(AgentRegistry, KeepsTheBodyTheHelloJoinsWith) {
  AgentRegistry reg = make_registry();
  ASSERT_EQ(reg.offer(hello(1, "p1"), sim::RobotBody{0, 3}), std::nullopt);
  ASSERT_EQ(reg.offer(hello(2, "p2"), sim::RobotBody{2, 1}), std::nullopt);
  EXPECT_EQ(reg.find(1)->body, (sim::RobotBody{0, 3}));
  EXPECT_EQ(reg.find(2)->body, (sim::RobotBody{2, 1}));
  ASSERT_EQ(reg.offer(hello(1, "p1", 2), sim::RobotBody{4, 2}), std::nullopt);  // its own hello again, another body
  EXPECT_EQ(reg.find(1)->body, (sim::RobotBody{4, 2}));
}

// summary.json's "rejected" counts each refused hello under these names.
TEST(AgentRegistry, AHelloRefusedAtTheWireIsCountedUnderItsOwnRejection) {
  using protocol::HelloFault;
  EXPECT_STREQ(name_of(rejection_of(HelloFault::kWrongProtocol)), "wrong_protocol");
  EXPECT_STREQ(name_of(rejection_of(HelloFault::kWrongRun)), "wrong_run");
  EXPECT_STREQ(name_of(rejection_of(HelloFault::kWrongMap)), "wrong_map");
  EXPECT_STREQ(name_of(rejection_of(HelloFault::kBadText)), "bad_text");
  EXPECT_STREQ(name_of(rejection_of(HelloFault::kBadBody)), "bad_body");
}

TEST(AgentRegistry, RejectsALiveIdClaimedByAnotherOwner) {
  AgentRegistry reg = make_registry();
  ASSERT_EQ(reg.offer(hello(3, "p3", 1, "greedy"), kBody), std::nullopt);
  EXPECT_EQ(reg.offer(hello(3, "intruder", 2, "random"), kBody), Rejection::kDuplicateAgent);
  const AgentInfo* info = reg.find(3);
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(info->owner, "p3");
  EXPECT_EQ(info->incarnation, 1u);
  EXPECT_EQ(info->policy, "greedy");
  EXPECT_TRUE(info->alive);
}

TEST(AgentRegistry, TheSameOwnerMayRepeatItsHello) {
  AgentRegistry reg = make_registry();
  ASSERT_EQ(reg.offer(hello(3, "p3", 1, "greedy"), kBody), std::nullopt);
  EXPECT_EQ(reg.offer(hello(3, "p3", 1, "greedy"), kBody), std::nullopt);
  EXPECT_EQ(reg.offer(hello(3, "p3", 2, "random"), kBody), std::nullopt);
  const AgentInfo* info = reg.find(3);
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(info->incarnation, 2u);
  EXPECT_EQ(info->policy, "random");
  EXPECT_EQ(reg.live_agents(), (Ids{3}));
}

TEST(AgentRegistry, LoseKillsExactlyTheOwnersAgentsAndFreesTheirIds) {
  AgentRegistry reg = make_registry();
  ASSERT_EQ(reg.offer(hello(4, "A"), kBody), std::nullopt);
  ASSERT_EQ(reg.offer(hello(5, "B"), kBody), std::nullopt);
  ASSERT_EQ(reg.offer(hello(3, "A"), kBody), std::nullopt);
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
  EXPECT_EQ(reg.offer(hello(3, "C", 9), kBody), std::nullopt);
  ASSERT_NE(reg.find(3), nullptr);
  EXPECT_EQ(reg.find(3)->owner, "C");
  EXPECT_EQ(reg.find(3)->incarnation, 9u);
  EXPECT_TRUE(reg.find(3)->alive);
  EXPECT_EQ(reg.live_agents(), (Ids{3, 5}));
  // Now C holds it live, so A coming back is a duplicate.
  EXPECT_EQ(reg.offer(hello(3, "A"), kBody), Rejection::kDuplicateAgent);
  // Losing A again does not touch C's agent.
  EXPECT_TRUE(reg.lose("A").empty());
  EXPECT_EQ(reg.lose("C"), (Ids{3}));
}

TEST(AgentRegistry, LiveAgentsAreAscending) {
  AgentRegistry reg = make_registry();
  for (std::uint32_t id : {9u, 2u, 5u, 100u, 0u}) ASSERT_EQ(reg.offer(hello(id, owner_of(id)), kBody), std::nullopt);
  EXPECT_EQ(reg.live_agents(), (Ids{0, 2, 5, 9, 100}));
  reg.lose("p5");
  EXPECT_EQ(reg.live_agents(), (Ids{0, 2, 9, 100}));
}

// ---------------------------------------------------------------------------------------------
// LockstepCoordinator

class Lockstep : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(reg_.offer(hello(3, "p3"), kBody), std::nullopt);
    ASSERT_EQ(reg_.offer(hello(5, "p5"), kBody), std::nullopt);
    ASSERT_EQ(reg_.offer(hello(8, "p8"), kBody), std::nullopt);  // registered, not in the team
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
  AgentRegistry full(1);
  ASSERT_EQ(full.offer(hello(3, "p3"), kBody), std::nullopt);
  ASSERT_EQ(full.offer(hello(43, "p43"), kBody), Rejection::kFleetFull);
  EXPECT_EQ(co_.offer(act(43, 0), full), Rejection::kUnknownAgent);
  EXPECT_EQ(co_.actions(), (Actions{std::nullopt, std::nullopt}));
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
  ASSERT_EQ(reg_.offer(hello(5, "p5", 2), kBody), std::nullopt);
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
  ASSERT_EQ(reg_.offer(hello(5, "p5", 2), kBody), std::nullopt);  // it came back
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
