// The ICP engine's persistent worker pool (icp_detail.h).
#include "icp_detail.h"

#include <algorithm>

namespace rotkit {
namespace estimate {
namespace registration {

WorkerPool::WorkerPool(int workers) : workers_(std::max(1, workers)) {
  errors_.resize(static_cast<std::size_t>(workers_));
  for (int w = 1; w < workers_; ++w) threads_.emplace_back([this, w] { loop(w); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  start_.notify_all();
  for (auto& t : threads_) t.join();
}

// The same split as parallel_for (detail.h): chunk = ceil(n / workers).
void WorkerPool::chunk(int worker) {
  const std::size_t workers = static_cast<std::size_t>(workers_);
  const std::size_t size = (n_ + workers - 1) / workers;
  const std::size_t begin = std::min(n_, size * static_cast<std::size_t>(worker));
  const std::size_t end = std::min(n_, begin + size);
  try {
    if (begin < end) fn_(body_, begin, end, worker);
  } catch (...) {
    errors_[static_cast<std::size_t>(worker)] = std::current_exception();
  }
}

void WorkerPool::dispatch(std::size_t n, Trampoline fn, void* body) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    fn_ = fn;
    body_ = body;
    n_ = n;
    pending_ = workers_ - 1;
    ++generation_;
  }
  start_.notify_all();
  chunk(0);
  {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return pending_ == 0; });
  }
  for (auto& e : errors_) {
    if (e) {
      std::exception_ptr error = e;
      for (auto& clear : errors_) clear = nullptr;
      std::rethrow_exception(error);
    }
  }
}

void WorkerPool::loop(int worker) {
  std::size_t seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
    }
    chunk(worker);
    bool last = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      last = --pending_ == 0;
    }
    if (last) done_.notify_one();
  }
}

}  // namespace registration
}  // namespace estimate
}  // namespace rotkit
