// Built only in sanitizer builds (RAILSAN_SANITIZE): one deliberate fault per mode, so that
// tests/sanitize.sh can show, before it trusts an empty report folder, that each kind of report is
// produced by a child process and lands in a file where the script looks.
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>

namespace {
// Kept out of the optimiser's sight, so that the faults below happen at run time.
volatile int g_index = 4;
volatile int g_big = std::numeric_limits<int>::max();
int* g_leaked = nullptr;
}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "heap-overflow") {
    int* a = new int[4];
    std::memset(a, 1, static_cast<std::size_t>(g_index + 1) * sizeof(int));  // one int past the end (ASan's memset)
    std::printf("%d\n", a[0]);
    delete[] a;
  } else if (mode == "undefined") {
    const int x = g_big;
    std::printf("%d\n", x + g_index);  // signed overflow
  } else if (mode == "leak") {
    g_leaked = new int[16];
    std::memset(g_leaked, 0, 16 * sizeof(int));
    g_leaked = nullptr;
  } else {
    std::fprintf(stderr, "usage: sanitize_canary heap-overflow|undefined|leak\n");
    return 2;
  }
  return 0;
}
