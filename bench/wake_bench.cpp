// The floor under the lockstep round trip: how long one process takes to wake another and get an
// answer back, through a pipe (a one-byte ping-pong), with both processes on one CPU and on two.
// Every DDS hop in a step costs at least one such wake-up; on a virtual machine whose idle vCPUs
// halt, a wake-up across CPUs costs an inter-processor interrupt through the hypervisor.
//   railsan-bench-wake [ROUND_TRIPS]          (default 20000)
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace {

void pin(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  if (sched_setaffinity(0, sizeof set, &set) != 0) std::perror("sched_setaffinity");
}

// Median and 90th percentile of `n` round trips, the echoing child pinned to `child_cpu`.
void ping_pong(int n, int parent_cpu, int child_cpu, const char* label) {
  int to_child[2], to_parent[2];
  if (pipe(to_child) != 0 || pipe(to_parent) != 0) {
    std::perror("pipe");
    std::exit(1);
  }
  const pid_t child = fork();
  if (child == 0) {
    pin(child_cpu);
    close(to_child[1]);
    close(to_parent[0]);
    char c;
    while (read(to_child[0], &c, 1) == 1)
      if (write(to_parent[1], &c, 1) != 1) break;
    _exit(0);
  }
  close(to_child[0]);
  close(to_parent[1]);
  pin(parent_cpu);
  std::vector<double> us;
  us.reserve(static_cast<std::size_t>(n));
  char c = 'x';
  for (int i = 0; i < n; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    if (write(to_child[1], &c, 1) != 1 || read(to_parent[0], &c, 1) != 1) break;
    us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
  }
  close(to_child[1]);
  waitpid(child, nullptr, 0);
  close(to_parent[0]);
  std::sort(us.begin(), us.end());
  std::printf("| %s | %zu | %.1f | %.1f |\n", label, us.size(), us[us.size() / 2], us[us.size() * 9 / 10]);
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 20000;
  if (n <= 0) {
    std::fprintf(stderr, "railsan-bench-wake: ROUND_TRIPS must be a positive number, got '%s'\n", argv[1]);
    return 2;
  }
  std::printf("| processes on | round trips | p50 µs | p90 µs |\n|---|---|---|---|\n");
  ping_pong(n, 0, 0, "one CPU");
  if (sysconf(_SC_NPROCESSORS_ONLN) > 1) ping_pong(n, 0, 1, "two CPUs");
  return 0;
}
