#include "apsis/client/progress.hpp"

#include <fmt/format.h>

#include "apsis/client/format.hpp"

namespace apsis::client {
namespace {
constexpr std::string_view kEraseLine = "\r\033[K";
}  // namespace

SweepProgress::SweepProgress(std::ostream& out, std::size_t level_count, bool enabled)
    : out_(out),
      level_count_(level_count),
      start_(std::chrono::steady_clock::now()),
      active_(enabled) {
  if (!active_) return;
  {
    std::lock_guard lock(mutex_);
    draw_locked();
  }
  redraw_thread_ = std::thread([this] { redraw_loop(); });
}

SweepProgress::~SweepProgress() { finish(); }

void SweepProgress::level_done(const apsis::v1::SweepThrustLevelsResponse& level) {
  std::lock_guard lock(mutex_);
  ++done_;
  last_ = fmt::format("last: T/m0 = {} N/kg", format_thrust_level(level.thrust_to_mass_n_per_kg()));
  if (!level.plan().served_by().empty()) last_ += ", by " + level.plan().served_by();
  hidden_ = false;
  draw_locked();
}

void SweepProgress::hide() {
  std::lock_guard lock(mutex_);
  if (active_) out_ << kEraseLine << std::flush;
  hidden_ = true;
}

void SweepProgress::finish() {
  {
    std::lock_guard lock(mutex_);
    if (!active_) return;
    active_ = false;
    out_ << kEraseLine << std::flush;
  }
  wake_.notify_all();
  if (redraw_thread_.joinable()) redraw_thread_.join();
}

void SweepProgress::draw_locked() {
  if (!active_ || hidden_) return;
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start_;
  std::string line = fmt::format("{}sweep: {}/{} levels done, {:.1f} s", kEraseLine, done_,
                                 level_count_, elapsed.count());
  if (!last_.empty()) line += " (" + last_ + ")";
  out_ << line << std::flush;
}

void SweepProgress::redraw_loop() {
  std::unique_lock lock(mutex_);
  while (active_) {
    // A timed wait is the point here: the line shows the time passing between levels.
    wake_.wait_for(lock, kRedrawInterval);
    draw_locked();
  }
}

}  // namespace apsis::client
