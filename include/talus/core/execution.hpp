#pragma once
// How a stage runs: on how many threads. Every parallel loop in talus goes through these helpers,
// and each is written so that its result does not depend on the thread count: an index's output
// is computed by one thread from inputs no other thread writes, and whatever is summed is summed
// in index order by one thread (docs/design.md, "Deterministic threads"). Without OpenMP (a build
// without -fopenmp) the same code runs as the one-thread case.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace talus {

struct execution {
    /// Threads for the parallel loops; 1 runs them inline on the calling thread.
    int threads = 1;
    /// Loops over fewer items than this run inline: a thread team costs microseconds to wake.
    /// Any value gives the same results; tests lower it to put small scenes on the threaded path.
    std::size_t min_parallel_items = 512;

    /// OpenMP's default team size (OMP_NUM_THREADS, else the cores), 1 without OpenMP.
    static int available_threads() {
#ifdef _OPENMP
        return std::max(1, omp_get_max_threads());
#else
        return 1;
#endif
    }
    /// Whether this build has OpenMP: without it every thread count runs on one thread.
    static constexpr bool openmp() {
#ifdef _OPENMP
        return true;
#else
        return false;
#endif
    }
    /// Whether a loop of n items is worth a thread team: small loops run inline.
    bool parallel(std::size_t n) const { return threads > 1 && n >= min_parallel_items; }
};

/// Calls f(i) for every i in [0, n). Each i must write only what belongs to i.
template <class F>
inline void parallel_for([[maybe_unused]] const execution& ex, std::size_t n, F&& f) {
#ifdef _OPENMP
    if (ex.parallel(n)) {
        const auto count = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static) num_threads(ex.threads)
        for (std::ptrdiff_t i = 0; i < count; ++i) f(static_cast<std::size_t>(i));
        return;
    }
#endif
    for (std::size_t i = 0; i < n; ++i) f(i);
}

/// Whether pred(i) holds for every i in [0, n): a logical and, exact in any order.
template <class Pred>
inline bool parallel_all_of([[maybe_unused]] const execution& ex, std::size_t n, Pred&& pred) {
    bool ok = true;
#ifdef _OPENMP
    if (ex.parallel(n)) {
        const auto count = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static) num_threads(ex.threads) reduction(&& : ok)
        for (std::ptrdiff_t i = 0; i < count; ++i) ok = ok && pred(static_cast<std::size_t>(i));
        return ok;
    }
#endif
    for (std::size_t i = 0; i < n; ++i) ok &= static_cast<bool>(pred(i));
    return ok;
}

/// Calls f(begin, end, block) on `blocks` contiguous ranges covering [0, n), each on one thread.
/// How the range is cut depends on the thread count; what f produces per index must not.
template <class F>
inline void parallel_blocks([[maybe_unused]] const execution& ex, std::size_t n, std::size_t blocks, F&& f) {
    blocks = std::max<std::size_t>(1, blocks);
    auto run = [&](std::size_t b) {
        const std::size_t begin = n * b / blocks, end = n * (b + 1) / blocks;
        f(begin, end, b);
    };
#ifdef _OPENMP
    if (blocks > 1) {
        const auto count = static_cast<std::ptrdiff_t>(blocks);
#pragma omp parallel for schedule(static, 1) num_threads(ex.threads)
        for (std::ptrdiff_t b = 0; b < count; ++b) run(static_cast<std::size_t>(b));
        return;
    }
#endif
    for (std::size_t b = 0; b < blocks; ++b) run(b);
}

/// How many blocks a rows-at-once build should use: one per thread, or one for a small input.
inline std::size_t block_count(const execution& ex, std::size_t n) {
    return ex.parallel(n) ? static_cast<std::size_t>(ex.threads) : 1;
}

} // namespace talus
