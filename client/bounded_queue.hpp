// A bounded multi-producer queue between the socket thread and the rebuild thread:
// push never blocks (a full queue drops and counts), pop waits with a deadline.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <mutex>
#include <optional>
#include <utility>

namespace meshcast::client {

// A slow consumer never stalls the producer: what does not fit is dropped, and counted.
// The queue is full at `capacity` items or at `byte_capacity` bytes of them, whichever comes
// first. An item is taken while the bytes are still under the cap, so the queue holds at most
// byte_capacity plus one item: an item larger than the cap (a big base mesh) is never refused
// by an empty queue.
template <class T>
class BoundedQueue {
 public:
  explicit BoundedQueue(std::size_t capacity, std::size_t byte_capacity = std::numeric_limits<std::size_t>::max())
      : capacity_(capacity == 0 ? 1 : capacity), byte_capacity_(byte_capacity == 0 ? 1 : byte_capacity) {}

  // False (and one more drop) if the queue is full or closed. `bytes`: what the item holds.
  bool try_push(T item, std::size_t bytes = 0) {
    {
      std::lock_guard lock(mutex_);
      if (closed_ || full_locked()) {
        drops_.fetch_add(1, std::memory_order_relaxed);
        return false;
      }
      items_.emplace_back(std::move(item), bytes);
      bytes_ += bytes;
    }
    ready_.notify_one();
    return true;
  }

  // Waits up to `timeout` for an item; nullopt on time-out or once closed and empty.
  template <class Rep, class Period>
  std::optional<T> pop_for(std::chrono::duration<Rep, Period> timeout) {
    std::unique_lock lock(mutex_);
    if (!ready_.wait_for(lock, timeout, [&] { return closed_ || !items_.empty(); })) return std::nullopt;
    if (items_.empty()) return std::nullopt;
    auto [item, bytes] = std::move(items_.front());
    items_.pop_front();
    bytes_ -= bytes;
    return std::move(item);
  }

  void close() {
    {
      std::lock_guard lock(mutex_);
      closed_ = true;
    }
    ready_.notify_all();
  }

  // For a single producer: true means the next try_push would fail.
  bool full() const {
    std::lock_guard lock(mutex_);
    return full_locked();
  }

  std::uint64_t drops() const { return drops_.load(std::memory_order_relaxed); }
  std::size_t capacity() const { return capacity_; }
  std::size_t byte_capacity() const { return byte_capacity_; }
  std::size_t size() const {
    std::lock_guard lock(mutex_);
    return items_.size();
  }
  std::size_t bytes() const {
    std::lock_guard lock(mutex_);
    return bytes_;
  }

 private:
  bool full_locked() const { return items_.size() >= capacity_ || bytes_ >= byte_capacity_; }

  const std::size_t capacity_;
  const std::size_t byte_capacity_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<std::pair<T, std::size_t>> items_;
  std::size_t bytes_ = 0;
  bool closed_ = false;
  std::atomic<std::uint64_t> drops_{0};
};

}  // namespace meshcast::client
