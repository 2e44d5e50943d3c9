#pragma once
// Records every warning (and error) the library logger emits while it lives, whatever the
// console's level: the QC page lists them even for a --quiet run.
#include <memory>
#include <string>
#include <vector>

namespace refine {

class WarningCapture {
 public:
  WarningCapture();
  ~WarningCapture();
  WarningCapture(const WarningCapture&) = delete;
  WarningCapture& operator=(const WarningCapture&) = delete;
  // "warning: ..." or "error: ...", in the order they were logged.
  std::vector<std::string> messages() const;

 private:
  struct Sink;
  std::shared_ptr<Sink> sink_;
  int previous_level_;
  std::vector<int> previous_sink_levels_;
};

}  // namespace refine
