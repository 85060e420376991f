#pragma once
// The repository's one parallel-for (header only, no dependencies beyond the standard library):
// the pipeline's stages, the rasterizer and the synthetic generator split their loops with it.
// Threads are started per call and joined before it returns; the calling thread does a share of
// the work. Callers write results per index, so the output never depends on the thread count.

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace headbooth {

/// The number of threads a `threads` setting asks for: itself when positive, else the
/// hardware's concurrency; at least 1.
inline int threadCount(int threads) {
    return std::max(1,
                    threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency()));
}

/// Calls body(begin, end) on chunks that cover [0, count) once, on up to threadCount(threads)
/// threads (never more than there are chunks), the calling thread among them.
/// - grain 0: one contiguous chunk of ⌈count / threads⌉ indices per thread, the calling thread
///   taking the first: for work spread evenly over the indices.
/// - grain > 0: chunks of `grain` indices, each taken by whichever thread is free next: for
///   uneven work (rows of an image that crosses a face, bands of a rasteriser).
/// `body` is shared by the threads: it must not modify its own state.
template <typename F>
void parallelFor(int count, int threads, F&& body, int grain = 0) {
    if (count <= 0) return;
    int n = std::min(threadCount(threads), count);
    const int chunk = grain > 0 ? grain : (count + n - 1) / n;
    const int chunks = (count + chunk - 1) / chunk;
    n = std::min(n, chunks);
    if (n <= 1) {
        body(0, count);
        return;
    }
    std::vector<std::thread> pool;
    pool.reserve(static_cast<std::size_t>(n - 1));
    std::atomic<int> next{0};  // grain > 0: the next chunk; outlives the threads that take it
    if (grain <= 0) {
        for (int t = 1; t < n; ++t) {
            const int b = t * chunk, e = std::min(count, b + chunk);
            if (b < e) pool.emplace_back([&body, b, e] { body(b, e); });
        }
        body(0, std::min(count, chunk));
    } else {
        auto work = [&] {
            for (int c = next++; c < chunks; c = next++)
                body(c * chunk, std::min(count, (c + 1) * chunk));
        };
        for (int t = 1; t < n; ++t) pool.emplace_back(work);
        work();
    }
    for (auto& th : pool) th.join();
}

/// parallelFor calling body(i) for each index i of [0, count).
template <typename F>
void parallelForEach(int count, int threads, F&& body, int grain = 0) {
    parallelFor(
        count, threads,
        [&body](int begin, int end) {
            for (int i = begin; i < end; ++i) body(i);
        },
        grain);
}

}  // namespace headbooth
