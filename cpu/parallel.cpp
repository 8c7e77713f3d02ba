#include "cpu/parallel.h"
#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

namespace sc {

void parallel_for(size_t count, const std::function<void(size_t)>& body, const std::function<void()>& poll) {
    std::atomic<size_t> next{0};
    std::atomic<unsigned> running{0};
    auto worker = [&] {
        for (size_t i; (i = next++) < count;) body(i);
        --running;
    };
    unsigned n = std::max(1u, std::thread::hardware_concurrency());
    running = n;
    std::vector<std::thread> threads;
    for (unsigned i = 0; i < n; ++i) threads.emplace_back(worker);
    if (poll)
        while (running > 0) {
            poll();
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
    for (auto& t : threads) t.join();
}

}  // namespace sc
