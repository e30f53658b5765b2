#include "dds/shm_cleanup.h"

#include <cstdlib>
#include <string>

namespace railsan::dds {
namespace fs = std::filesystem;

std::vector<fs::path> clean_shared_memory(const fs::path& shm_dir) {
  if (shm_dir == "/dev/shm") {
    [[maybe_unused]] const int rc = std::system("fastdds shm clean >/dev/null 2>&1");
  }
  std::vector<fs::path> removed;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(shm_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("fastrtps_port", 0) != 0 || name.find('_', 13) != std::string::npos) continue;
    if (fs::exists(shm_dir / (name + "_el"), ec)) continue;
    for (const fs::path& p : {entry.path(), shm_dir / ("sem." + name + "_mutex")}) {
      if (fs::remove(p, ec)) removed.push_back(p);
    }
  }
  return removed;
}

}  // namespace railsan::dds
