#pragma once
// One named spdlog logger for all library code; the executables decide its level and sink.
#include <spdlog/spdlog.h>

#include <memory>

namespace refine {

std::shared_ptr<spdlog::logger> logger();

}  // namespace refine
