#pragma once
// Shared-memory segments that Fast DDS leaves in /dev/shm when a process is killed.
#include <filesystem>
#include <vector>

namespace railsan::dds {

// Runs `fastdds shm clean` (segments and ports whose lock no live process holds), then removes the
// port files it cannot judge: after a SIGKILL, the dead listener's fastrtps_port<N> files can lose
// their _el lock file. A port always has its _el while its listener lives, so a port file without
// one is an orphan. Call it once the processes of a run have ended. Returns what it removed.
std::vector<std::filesystem::path> clean_shared_memory(const std::filesystem::path& shm_dir = "/dev/shm");

}  // namespace railsan::dds
