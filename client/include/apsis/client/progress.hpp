#pragma once

// A one-line progress indication for sweeps, rewritten in place ("\r") on a terminal, with the
// elapsed time kept current while a slow level computes.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <ostream>
#include <string>
#include <thread>

#include "apsis/v1/transfer_planner.pb.h"

namespace apsis::client {

class SweepProgress {
 public:
  // How often the line is redrawn between levels.
  static constexpr std::chrono::milliseconds kRedrawInterval{500};

  // Writes nothing (and starts no thread) unless `enabled`: the caller passes isatty(stderr).
  SweepProgress(std::ostream& out, std::size_t level_count, bool enabled);
  SweepProgress(const SweepProgress&) = delete;
  SweepProgress& operator=(const SweepProgress&) = delete;
  ~SweepProgress();

  // Counts a level and redraws the line.
  void level_done(const apsis::v1::SweepThrustLevelsResponse& level);
  // Erases the line until the next redraw, so that output to the same terminal stays clean;
  // redraws are held back until level_done.
  void hide();
  // Erases the line and stops redrawing; called by the destructor too.
  void finish();

 private:
  void draw_locked();
  void redraw_loop();

  std::ostream& out_;
  std::size_t level_count_;
  std::chrono::steady_clock::time_point start_;
  std::mutex mutex_;  // guards everything below and writes to out_
  std::condition_variable wake_;
  std::size_t done_ = 0;
  std::string last_;  // what the last level was, for the line
  bool active_;
  bool hidden_ = false;
  std::thread redraw_thread_;
};

}  // namespace apsis::client
