#pragma once
// A fixed team of threads for data-parallel loops (the element loop of assembly). std::thread workers that
// sleep on a condition variable between jobs: on a shared machine, OpenMP's default of spinning idle
// workers took a core from the serial factorisation (about half the CPU time of a characterisation went to
// libgomp's wait loop), and its wait policy can only be set through the environment (OMP_WAIT_POLICY).
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace diaphragm::fem {

class ThreadTeam {
 public:
  // A team of `threads` >= 1 (the caller counts as one: threads - 1 workers are started).
  explicit ThreadTeam(int threads);
  ~ThreadTeam();
  ThreadTeam(const ThreadTeam&) = delete;
  ThreadTeam& operator=(const ThreadTeam&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }
  // CPU time the workers (not the caller) have used so far, s: with the caller's own thread CPU time, the cost
  // of work done on this team, even while other teams run in the same process.
  double worker_cpu_seconds();
  // Runs job(t) for t = 0 .. size() - 1 (t = 0 on the calling thread) and returns when all have returned;
  // rethrows the first exception a job threw. Calls from several threads are served one after another.
  void run(const std::function<void(int)>& job);
  // The part [begin, end) of 0 .. n - 1 that member t of a team of `size` takes (contiguous, in order).
  static std::pair<int, int> share(int n, int t, int size) {
    return {static_cast<int>(static_cast<long long>(n) * t / size),
            static_cast<int>(static_cast<long long>(n) * (t + 1) / size)};
  }

 private:
  void work(int t);

  std::mutex run_mutex_;  // one job at a time
  std::mutex m_;
  std::condition_variable start_, done_;
  const std::function<void(int)>* job_ = nullptr;
  std::uint64_t generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
  std::vector<std::thread> workers_;
};

}  // namespace diaphragm::fem
