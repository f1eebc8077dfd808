#pragma once
// A fixed set of worker threads that run the items of one parallel loop at a time.

#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace glint {

class ThreadPool {
public:
    /// A pool that runs loops on `threads` threads in all (the caller of parallel_for is one of them).
    explicit ThreadPool(int threads);
    ~ThreadPool();
    ThreadPool(const ThreadPool&) = delete;
    ThreadPool& operator=(const ThreadPool&) = delete;

    int thread_count() const { return static_cast<int>(m_workers.size()) + 1; }

    /// Runs body(i) for every i in [0, count), items taken in increasing order by whichever thread is free;
    /// returns when all are done. Not reentrant.
    void parallel_for(int count, const std::function<void(int)>& body);

    /// The number of hardware threads, at least 1.
    static int hardware_threads();

private:
    void worker_loop();
    void run_items(std::unique_lock<std::mutex>& lock);

    std::vector<std::thread> m_workers;
    std::mutex m_mutex;
    std::condition_variable m_wake, m_done;
    const std::function<void(int)>* m_body = nullptr;
    int m_count = 0;
    int m_next = 0;
    int m_active = 0;
    uint64_t m_generation = 0;
    bool m_stop = false;
};

}  // namespace glint
