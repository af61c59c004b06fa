#pragma once
// The threads every part of raycast/ runs on. parallel_for: f(k) for every k in [0, count) on a few
// threads, indices handed out one at a time (so uneven jobs balance). The first exception a job
// throws stops the jobs not yet started and is rethrown on the caller's thread once every thread
// has joined. for_each_pixel: an image computed pixel by pixel on them.
//
// Cancellation: a caller that must be able to stop a long render (the Python bindings on Ctrl-C)
// installs a CancelScope with a flag on its thread. Every parallel_for that thread starts, and those
// its jobs start in turn, stops handing out jobs once the flag is set and throws Interrupted after
// joining. Jobs already running finish: a job is a row or a band of pixels, milliseconds.
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include <vrquad/raycast/problem/image.hpp>

namespace vrquad {

struct Interrupted : std::runtime_error {
  Interrupted() : std::runtime_error("vrquad: interrupted") {}
};

class CancelScope {
 public:
  explicit CancelScope(const std::atomic<bool>* flag) : previous_(current()) { current() = flag; }
  ~CancelScope() { current() = previous_; }
  CancelScope(const CancelScope&) = delete;
  CancelScope& operator=(const CancelScope&) = delete;
  // The flag of the innermost scope on this thread, or null.
  static const std::atomic<bool>*& current() {
    thread_local const std::atomic<bool>* flag = nullptr;
    return flag;
  }

 private:
  const std::atomic<bool>* previous_;
};

// threads = 0: one per hardware thread. The calling thread is one of them.
template <class F>
void parallel_for(std::size_t count, unsigned threads, const F& f) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads = unsigned(std::min<std::size_t>(threads, count));
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  const std::atomic<bool>* const cancel = CancelScope::current();
  const auto work = [&] {
    const CancelScope scope(cancel);  // jobs on the pool's threads see the caller's flag
    try {
      for (std::size_t k; (k = next++) < count;) {
        if (cancel && cancel->load(std::memory_order_relaxed)) throw Interrupted();
        f(k);
      }
    } catch (...) {
      const std::lock_guard lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      next = count;
    }
  };
  {
    std::vector<std::jthread> pool;  // joined on every exit, also if starting a thread throws
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
  }
  if (failure) std::rethrow_exception(failure);
}

// Runs shade(i, j) -> Rgba for every pixel on `threads` threads (rows handed out one at a time).
template <class Shade>
Image for_each_pixel(std::size_t width, std::size_t height, unsigned threads, const Shade& shade) {
  Image image(width, height);
  parallel_for(height, threads, [&](std::size_t j) {
    for (std::size_t i = 0; i < width; ++i) {
      const Rgba v = shade(i, j);
      for (int c = 0; c < 4; ++c) image.at(i, j, c) = v[c];
    }
  });
  return image;
}

}  // namespace vrquad
