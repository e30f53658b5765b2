// app::keep_freed_memory: a block freed and allocated again is served from memory the process
// already touched, so touching it again costs no page faults; with glibc's defaults the same block
// comes from a fresh mapping and faults in page by page. Counted with getrusage's minor faults.
#include <gtest/gtest.h>

#include <sys/resource.h>

#include <cstdlib>
#include <cstring>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "app/process.h"

namespace railsan::app {
namespace {

// [[maybe_unused]]: a sanitizer build skips the one test that uses these.
[[maybe_unused]] long minor_faults() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_minflt;
}

[[maybe_unused]] char* volatile g_block = nullptr;  // volatile: the compiler may not drop the allocations

// Allocates, fills and frees a block twice; returns the minor faults of the second fill.
[[maybe_unused]] long faults_of_a_second_fill(std::size_t bytes) {
  g_block = static_cast<char*>(std::malloc(bytes));
  std::memset(g_block, 1, bytes);
  std::free(g_block);
  const long before = minor_faults();
  g_block = static_cast<char*>(std::malloc(bytes));
  std::memset(g_block, 2, bytes);
  const long faults = minor_faults() - before;
  std::free(g_block);
  return faults;
}

TEST(KeepFreedMemory, ABlockAllocatedAgainIsNotFaultedInAgain) {
#if !defined(__GLIBC__) || defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "needs glibc's allocator (a sanitizer replaces it)";
#else
  // 1 MiB: 256 pages of 4 KiB, and too small for a transparent huge page.
  constexpr std::size_t kBytes = 1 << 20;
  // glibc's own starting values: a block this size is mapped, and unmapped when freed.
  ASSERT_EQ(mallopt(M_MMAP_THRESHOLD, 128 << 10), 1);
  ASSERT_EQ(mallopt(M_TRIM_THRESHOLD, 128 << 10), 1);
  EXPECT_GE(faults_of_a_second_fill(kBytes), 200);
  ASSERT_TRUE(keep_freed_memory());
  faults_of_a_second_fill(kBytes);  // the heap grows to hold it once...
  EXPECT_LT(faults_of_a_second_fill(kBytes), 16);  // ...and keeps it
#endif
}

TEST(KeepFreedMemory, TheEnvironmentCanTurnItOff) {
  ASSERT_EQ(setenv("RAILSAN_KEEP_FREED_MEMORY", "0", 1), 0);
  EXPECT_FALSE(keep_freed_memory());
  ASSERT_EQ(unsetenv("RAILSAN_KEEP_FREED_MEMORY"), 0);
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
  EXPECT_TRUE(keep_freed_memory());  // under ASan its allocator refuses mallopt: false there
#endif
}

}  // namespace
}  // namespace railsan::app
