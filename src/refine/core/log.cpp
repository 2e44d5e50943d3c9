#include "refine/core/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>

namespace refine {

std::shared_ptr<spdlog::logger> logger() {
  // Logs go to stderr so that stdout stays free for the step table and machine output.
  static std::shared_ptr<spdlog::logger> instance = [] {
    auto l = spdlog::stderr_color_mt("refine");
    l->set_pattern("[%l] %v");
    l->set_level(spdlog::level::info);
    return l;
  }();
  return instance;
}

}  // namespace refine
