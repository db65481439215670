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
      active_(enabled),
      start_(std::chrono::steady_clock::now()) {
  draw(nullptr);
}

SweepProgress::~SweepProgress() { finish(); }

void SweepProgress::level_done(const apsis::v1::SweepThrustLevelsResponse& level) {
  ++done_;
  draw(&level);
}

void SweepProgress::hide() {
  if (active_) out_ << kEraseLine << std::flush;
}

void SweepProgress::finish() {
  if (!active_) return;
  out_ << kEraseLine << std::flush;
  active_ = false;
}

void SweepProgress::draw(const apsis::v1::SweepThrustLevelsResponse* last) {
  if (!active_) return;
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start_;
  std::string line = fmt::format("{}sweep: {}/{} levels done, {:.1f} s", kEraseLine, done_,
                                 level_count_, elapsed.count());
  if (last != nullptr) {
    line +=
        fmt::format(" (last: T/m0 = {} N/kg", format_thrust_level(last->thrust_to_mass_n_per_kg()));
    if (!last->plan().served_by().empty()) line += ", by " + last->plan().served_by();
    line += ")";
  }
  out_ << line << std::flush;
}

}  // namespace apsis::client
