// team.json of a team folder (railsan train/eval/team --team DIR, the shipped teams/): the bytes
// are the file, read by cli::read_team, which reports bad input as std::invalid_argument naming the
// file. A team it accepts must be written back by write_team and read again to the same team.
#include "fuzz_support.h"
#include "team_file.h"

using namespace railsan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool dirs = [] {
    fuzz::fs::create_directories(fuzz::scratch() / "team");
    fuzz::fs::create_directories(fuzz::scratch() / "again");
    return true;
  }();
  (void)dirs;
  fuzz::write_file("team/team.json", fuzz::as_text(data, size));
  try {
    const auto t = cli::read_team(fuzz::scratch() / "team");
    if (!t || t->robots < 1 || t->episodes < 0) __builtin_trap();
    if (!t->bodies.empty() && t->bodies.size() != static_cast<std::size_t>(t->robots)) __builtin_trap();
    cli::write_team(fuzz::scratch() / "again", *t);
    const auto back = cli::read_team(fuzz::scratch() / "again");
    if (!back || back->preset != t->preset || back->robots != t->robots || back->station != t->station ||
        back->seed != t->seed || back->episodes != t->episodes || back->bodies != t->bodies) {
      __builtin_trap();
    }
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
