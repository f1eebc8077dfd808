#include "viewer/file_writer.h"

#include <algorithm>

namespace glint::viewer {

FileWriter::FileWriter() : m_thread([this] { run(); }) {}

FileWriter::~FileWriter() {
    {
        std::lock_guard lock(m_mutex);
        m_stop = true;
    }
    m_wake.notify_all();
    m_thread.join();
}

uint64_t FileWriter::write(std::string what, std::function<Status()> job) {
    uint64_t ticket;
    {
        std::lock_guard lock(m_mutex);
        ticket = m_next++;
        m_queue.push_back({ticket, {std::move(what), std::move(job)}});
    }
    m_wake.notify_all();
    return ticket;
}

std::vector<FileWriter::Done> FileWriter::take_done() {
    std::lock_guard lock(m_mutex);
    std::vector<Done> out;
    out.swap(m_done);
    return out;
}

FileWriter::Done FileWriter::wait(uint64_t ticket) {
    std::unique_lock lock(m_mutex);
    m_finished.wait(lock, [&] { return m_completed >= ticket; });
    auto it = std::find_if(m_waited.begin(), m_waited.end(), [&](const Done& d) { return d.ticket == ticket; });
    return it != m_waited.end() ? *it : Done{ticket, "", Error{"write " + std::to_string(ticket) + ": outcome no longer kept"}};
}

size_t FileWriter::pending() const {
    std::lock_guard lock(m_mutex);
    return m_queue.size() + (m_running ? 1 : 0);
}

void FileWriter::run() {
    std::unique_lock lock(m_mutex);
    for (;;) {
        m_wake.wait(lock, [&] { return m_stop || !m_queue.empty(); });
        if (m_queue.empty()) return;  // stopping, and nothing is left to write
        auto [ticket, item] = std::move(m_queue.front());
        m_queue.pop_front();
        m_running = true;
        lock.unlock();
        Status status = Ok{};
        try {
            status = item.second();
        } catch (const std::exception& e) {
            status = Error{item.first + ": " + e.what()};
        }
        lock.lock();
        Done done{ticket, std::move(item.first), std::move(status)};
        m_done.push_back(done);
        m_waited.push_back(std::move(done));
        if (m_waited.size() > 64) m_waited.erase(m_waited.begin(), m_waited.end() - 64);
        m_completed = ticket;
        m_running = false;
        m_finished.notify_all();
    }
}

}  // namespace glint::viewer
