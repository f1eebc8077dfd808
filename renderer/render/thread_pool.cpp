#include "render/thread_pool.h"

namespace glint {

ThreadPool::ThreadPool(int threads) {
    for (int i = 1; i < threads; ++i) m_workers.emplace_back([this] { worker_loop(); });
}

ThreadPool::~ThreadPool() {
    {
        std::lock_guard lock(m_mutex);
        m_stop = true;
    }
    m_wake.notify_all();
    for (std::thread& t : m_workers) t.join();
}

int ThreadPool::hardware_threads() {
    unsigned n = std::thread::hardware_concurrency();
    return n == 0 ? 1 : static_cast<int>(n);
}

void ThreadPool::run_items(std::unique_lock<std::mutex>& lock) {
    ++m_active;
    while (m_next < m_count) {
        int item = m_next++;
        const auto* body = m_body;
        lock.unlock();
        (*body)(item);
        lock.lock();
    }
    if (--m_active == 0) m_done.notify_all();
}

void ThreadPool::worker_loop() {
    uint64_t seen = 0;
    std::unique_lock lock(m_mutex);
    for (;;) {
        m_wake.wait(lock, [&] { return m_stop || m_generation != seen; });
        if (m_stop) return;
        seen = m_generation;
        run_items(lock);
    }
}

void ThreadPool::parallel_for(int count, const std::function<void(int)>& body) {
    if (count <= 0) return;
    std::unique_lock lock(m_mutex);
    m_body = &body;
    m_count = count;
    m_next = 0;
    ++m_generation;
    m_wake.notify_all();
    run_items(lock);
    m_done.wait(lock, [&] { return m_active == 0; });
    m_body = nullptr;
}

}  // namespace glint
