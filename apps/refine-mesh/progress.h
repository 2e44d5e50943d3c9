#pragma once
// Progress that suits where refine-mesh runs: a bar on a terminal (stderr), throttled log
// lines in a redirected log (never a carriage return), Slicer's <filter-progress> tags on
// stdout, or nothing.
#include <chrono>
#include <string>

namespace refine {

enum class ProgressMode { Auto, Bar, Log, Slicer, None };

class Progress {
 public:
  Progress(ProgressMode mode, std::string what);
  ~Progress();
  // fraction in [0, 1]; `stage` names what is being done.
  void update(double fraction, const std::string& stage);
  void finish(const std::string& outcome);
  ProgressMode mode() const { return mode_; }

 private:
  ProgressMode mode_;
  std::string what_;
  std::chrono::steady_clock::time_point start_, last_;
  double last_fraction_ = -1;  // last logged
  double shown_ = 0;           // largest so far
  bool finished_ = false;
};

}  // namespace refine
