#pragma once
// The one runner of the studies: a list of independent jobs on a few threads, each timed, with a
// report as each ends. Refinement, vtk and mutations run Experiments through it
// (experiment.hpp); table1 its rule pairs and stability its sweeps.
#include <chrono>
#include <cstddef>
#include <mutex>

#include <vrquad/raycast/parallel.hpp>

namespace vrquad::studies {

// job(k) for every k in [0, count), `threads` at a time (0: one per hardware thread), and then
// done(k, seconds), the job's wall time, as each ends: one done at a time, so it may log or
// collect without a lock of its own. Results do not depend on the number of threads as long as
// each job writes only its own slot.
template <class Job, class Done>
void run_jobs(std::size_t count, unsigned threads, Job job, Done done) {
  std::mutex done_mutex;
  parallel_for(count, threads, [&](std::size_t k) {
    const auto t0 = std::chrono::steady_clock::now();
    job(k);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::lock_guard lock(done_mutex);
    done(k, seconds);
  });
}

}  // namespace vrquad::studies
