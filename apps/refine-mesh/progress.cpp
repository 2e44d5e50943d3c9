#include "progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

#include "refine/core/log.h"

namespace refine {

Progress::Progress(ProgressMode mode, std::string what)
    : mode_(mode), what_(std::move(what)), start_(std::chrono::steady_clock::now()), last_(start_) {
  if (mode_ == ProgressMode::Auto) mode_ = isatty(2) ? ProgressMode::Bar : ProgressMode::Log;
  if (mode_ == ProgressMode::Slicer) {
    std::printf(
        "<filter-start>\n<filter-name>%s</filter-name>\n<filter-comment>refining the "
        "mesh</filter-comment>\n</filter-start>\n",
        what_.c_str());
    std::fflush(stdout);
  }
}

Progress::~Progress() {
  if (!finished_ && mode_ == ProgressMode::Bar) std::fputc('\n', stderr);
}

void Progress::update(double fraction, const std::string& stage) {
  // Never backwards: a step that costs quality does not undo the run's progress.
  fraction = std::max(std::clamp(fraction, 0.0, 1.0), shown_);
  shown_ = fraction;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  switch (mode_) {
    case ProgressMode::Bar: {
      const int width = 30, filled = static_cast<int>(fraction * width + 0.5);
      std::fprintf(stderr, "\r[%.*s%*s] %3.0f%% %-24s", filled, "##############################",
                   width - filled, "", 100 * fraction, stage.c_str());
      std::fflush(stderr);
      break;
    }
    case ProgressMode::Log:
      // At most one line every 2 s, and only when something moved.
      if (since >= 2 && fraction > last_fraction_) {
        logger()->info("progress {:.0f}% ({})", 100 * fraction, stage);
        last_ = now;
        last_fraction_ = fraction;
      }
      break;
    case ProgressMode::Slicer:
      std::printf("<filter-progress>%.4f</filter-progress>\n", fraction);
      std::fflush(stdout);
      break;
    case ProgressMode::Auto:
    case ProgressMode::None:
      break;
  }
}

void Progress::finish(const std::string& outcome) {
  finished_ = true;
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (mode_ == ProgressMode::Bar) {
    update(1.0, outcome.substr(0, 24));
    std::fputc('\n', stderr);
  }
  if (mode_ == ProgressMode::Slicer) {
    std::printf(
        "<filter-end>\n<filter-name>%s</filter-name>\n<filter-time>%.3f</filter-time>\n"
        "</filter-end>\n",
        what_.c_str(), secs);
    std::fflush(stdout);
  }
}

}  // namespace refine
