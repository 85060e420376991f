#pragma once
// Row-parallel loop for the synth module. Work per row is independent and results are written
// per row, so the output never depends on the number of threads.

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace headbooth::pipeline::synth::detail {

template <typename F>
void parallelRows(int rows, int threads, F&& body) {
    int n = threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency());
    n = std::clamp(n, 1, std::max(1, rows));
    if (n == 1) {
        for (int y = 0; y < rows; ++y) body(y);
        return;
    }
    std::atomic<int> next{0};
    std::vector<std::thread> pool;
    pool.reserve(static_cast<std::size_t>(n));
    for (int t = 0; t < n; ++t)
        pool.emplace_back([&] {
            for (int y = next.fetch_add(1); y < rows; y = next.fetch_add(1)) body(y);
        });
    for (auto& th : pool) th.join();
}

}  // namespace headbooth::pipeline::synth::detail
