#pragma once

// A queue of at most `capacity` items between one producer thread and one consumer thread
// (StreamTrajectory: the planner's worker converts chunks, the handler thread writes them), so
// what waits between them is bounded however much the producer makes.

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <optional>
#include <utility>

namespace apsis::server {

template <typename T>
class BoundedQueue {
 public:
  explicit BoundedQueue(std::size_t capacity) : capacity_(capacity > 0 ? capacity : 1) {}

  // Waits for room. False, dropping `item`, once the queue is closed.
  bool push(T item) {
    std::unique_lock lock(mutex_);
    room_.wait(lock, [&] { return closed_ || items_.size() < capacity_; });
    if (closed_) return false;
    items_.push_back(std::move(item));
    max_depth_ = std::max(max_depth_, items_.size());
    lock.unlock();
    ready_.notify_one();
    return true;
  }

  // The producer is done: the consumer sees the items already pushed, then the end.
  void finish() {
    {
      std::lock_guard lock(mutex_);
      finished_ = true;
    }
    ready_.notify_all();
  }

  // The consumer is gone: pushes fail from now on (a waiting one wakes).
  void close() {
    {
      std::lock_guard lock(mutex_);
      closed_ = true;
      items_.clear();
    }
    room_.notify_all();
    ready_.notify_all();
  }

  enum class Pop { kItem, kTimeout, kEnd };
  // Waits up to `timeout` for the next item; kEnd once finished (or closed) and drained.
  Pop pop_for(std::chrono::milliseconds timeout, std::optional<T>& out) {
    std::unique_lock lock(mutex_);
    const auto available = [&] { return !items_.empty() || finished_ || closed_; };
    if (!ready_.wait_for(lock, timeout, available)) return Pop::kTimeout;
    if (items_.empty()) return Pop::kEnd;
    out.emplace(std::move(items_.front()));
    items_.pop_front();
    lock.unlock();
    room_.notify_one();
    return Pop::kItem;
  }

  // The most items that ever waited at once (≤ capacity).
  [[nodiscard]] std::size_t max_depth() const {
    std::lock_guard lock(mutex_);
    return max_depth_;
  }

 private:
  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable room_;
  std::condition_variable ready_;
  std::deque<T> items_;
  std::size_t max_depth_ = 0;
  bool finished_ = false;
  bool closed_ = false;
};

}  // namespace apsis::server
