#pragma once
// summary.json of a run folder: the configuration and the aggregate figures.
#include <nlohmann/json.hpp>

#include "runner/run_options.h"

namespace railsan::runner {

nlohmann::json summarize(const RunOptions& options, const RunResult& result);

}  // namespace railsan::runner
