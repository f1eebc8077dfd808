#pragma once
// Files the viewer writes (screenshots, saved scenes) are written on a thread of their own: a write through a
// temporary file, fsync and rename can take a slow disk hundreds of milliseconds, which the UI thread must
// not spend. Jobs run in the order given; the destructor finishes every queued job, so nothing asked for is
// lost when the window closes.

#include "util/result.h"

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace glint::viewer {

class FileWriter {
public:
    struct Done {
        uint64_t ticket = 0;
        std::string what;  ///< the caller's label ("screenshot", "scene")
        Status status;
    };

    FileWriter();
    ~FileWriter();  ///< runs every queued job first
    FileWriter(const FileWriter&) = delete;
    FileWriter& operator=(const FileWriter&) = delete;

    /// Queues a write; returns its ticket (increasing from 1).
    uint64_t write(std::string what, std::function<Status()> job);
    /// The jobs finished since the last call, in order. Never blocks on a write.
    std::vector<Done> take_done();
    /// Waits until the job with this ticket (and every earlier one) has run; returns its outcome.
    Done wait(uint64_t ticket);
    /// Jobs queued or running.
    size_t pending() const;

private:
    void run();

    mutable std::mutex m_mutex;
    std::condition_variable m_wake, m_finished;
    std::deque<std::pair<uint64_t, std::pair<std::string, std::function<Status()>>>> m_queue;
    std::vector<Done> m_done;  ///< not yet taken
    std::vector<Done> m_waited;  ///< a copy of each finished job's outcome, for wait(); trimmed as taken
    uint64_t m_next = 1, m_completed = 0;
    bool m_stop = false, m_running = false;
    std::thread m_thread;  ///< last: starts after every member it uses exists
};

}  // namespace glint::viewer
