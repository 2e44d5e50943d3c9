#include "refine/core/warning_capture.h"

#include <spdlog/sinks/base_sink.h>

#include <algorithm>
#include <mutex>

#include "refine/core/log.h"

namespace refine {

struct WarningCapture::Sink : spdlog::sinks::base_sink<std::mutex> {
  std::vector<std::string> messages;
  std::vector<std::string> copy() {
    std::lock_guard<std::mutex> lock(mutex_);
    return messages;
  }

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    messages.push_back(std::string(msg.level >= spdlog::level::err ? "error: " : "warning: ") +
                       std::string(msg.payload.data(), msg.payload.size()));
  }
  void flush_() override {}
};

WarningCapture::WarningCapture() : sink_(std::make_shared<Sink>()) {
  auto log = logger();
  previous_level_ = log->level();
  // The console keeps the level it had; the logger lets warnings through to this sink.
  for (auto& s : log->sinks()) {
    previous_sink_levels_.push_back(s->level());
    s->set_level(std::max(s->level(), static_cast<spdlog::level::level_enum>(previous_level_)));
  }
  sink_->set_level(spdlog::level::warn);
  log->sinks().push_back(sink_);
  log->set_level(std::min(log->level(), spdlog::level::warn));
}

WarningCapture::~WarningCapture() {
  auto log = logger();
  auto& sinks = log->sinks();
  sinks.erase(std::remove(sinks.begin(), sinks.end(), sink_), sinks.end());
  for (std::size_t i = 0; i < sinks.size() && i < previous_sink_levels_.size(); ++i)
    sinks[i]->set_level(static_cast<spdlog::level::level_enum>(previous_sink_levels_[i]));
  log->set_level(static_cast<spdlog::level::level_enum>(previous_level_));
}

std::vector<std::string> WarningCapture::messages() const {
  return sink_->copy();
}

}  // namespace refine
