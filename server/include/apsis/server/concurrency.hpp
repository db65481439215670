#pragma once

#include <mutex>
#include <optional>

namespace apsis::server {

// Bounds the number of computations in flight: try_acquire() never waits, it either returns a
// permit (released when destroyed) or nothing when the limit is reached.
class ConcurrencyLimiter {
 public:
  class Permit {
   public:
    Permit(Permit&& other) noexcept : owner_(other.owner_) { other.owner_ = nullptr; }
    Permit& operator=(Permit&&) = delete;
    Permit(const Permit&) = delete;
    Permit& operator=(const Permit&) = delete;
    ~Permit() {
      if (owner_ != nullptr) owner_->release();
    }

   private:
    friend class ConcurrencyLimiter;
    explicit Permit(ConcurrencyLimiter* owner) : owner_(owner) {}
    ConcurrencyLimiter* owner_;
  };

  explicit ConcurrencyLimiter(int limit) : limit_(limit) {}

  std::optional<Permit> try_acquire() {
    std::lock_guard lock(mutex_);
    if (in_use_ >= limit_) return std::nullopt;
    ++in_use_;
    return Permit(this);
  }

  int limit() const { return limit_; }
  int in_use() const {
    std::lock_guard lock(mutex_);
    return in_use_;
  }

 private:
  void release() {
    std::lock_guard lock(mutex_);
    --in_use_;
  }

  const int limit_;
  mutable std::mutex mutex_;
  int in_use_ = 0;
};

}  // namespace apsis::server
