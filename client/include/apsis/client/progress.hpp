#pragma once

// A one-line progress indication for sweeps, rewritten in place ("\r") on a terminal.

#include <chrono>
#include <cstddef>
#include <ostream>

#include "apsis/v1/transfer_planner.pb.h"

namespace apsis::client {

class SweepProgress {
 public:
  // Writes nothing unless `enabled` (the caller passes isatty(stderr)).
  SweepProgress(std::ostream& out, std::size_t level_count, bool enabled);
  SweepProgress(const SweepProgress&) = delete;
  SweepProgress& operator=(const SweepProgress&) = delete;
  ~SweepProgress();

  // Counts a level and redraws the line.
  void level_done(const apsis::v1::SweepThrustLevelsResponse& level);
  // Erases the line until the next level_done, so that output to the same terminal stays clean.
  void hide();
  // Erases the line; called by the destructor too.
  void finish();

 private:
  void draw(const apsis::v1::SweepThrustLevelsResponse* last);

  std::ostream& out_;
  std::size_t level_count_;
  std::size_t done_ = 0;
  bool active_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace apsis::client
