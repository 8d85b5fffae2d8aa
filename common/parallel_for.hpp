#pragma once
// Independent jobs on a few threads: the evaluations of a finite-difference gradient (calib/calibration_nlp.cpp),
// the experiments of a diagnosis (dynamics/diagnose/calibration.cpp). Each job writes only its own slot, so the
// result does not depend on the thread count or on the order the jobs ran in.
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace diaphragm {

// A thread count as configured ([solver] threads, --threads, --jobs): n > 0 as it is; 0 one per core this
// process may run on (its CPU affinity: a Slurm task with --cpus-per-task=1 gets one), or DIAPHRAGM_THREADS
// when set (what `study run --jobs N` gives each of its N children, so that they share the cores).
inline int resolve_threads(int n) {
  if (n > 0) return n;
  if (const char* e = std::getenv("DIAPHRAGM_THREADS")) {
    const int v = std::atoi(e);
    if (v > 0) return v;
  }
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

// Runs f(i) for i in [0, n) on up to `threads` threads (the caller is one of them); rethrows the first
// exception a job threw once every job has ended.
template <class F>
void parallel_for(std::size_t n, int threads, F f) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex m;
  auto work = [&] {
    for (std::size_t i; (i = next++) < n;) {
      try {
        f(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(m);
        if (!error) error = std::current_exception();
      }
    }
  };
  const int t = std::max(1, std::min<int>(threads, static_cast<int>(n)));
  std::vector<std::thread> pool;
  for (int k = 1; k < t; ++k) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace diaphragm
