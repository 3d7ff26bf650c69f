#pragma once
// One magcald per state directory: an exclusive flock(2) on DIR/magcald.lock, taken before anything in
// the directory is read, recovered or written and before any bus is opened. A second instance started
// by hand while the service runs changes nothing and is told who holds the lock (the pid written in
// the file by the holder). The kernel drops the lock when the holder exits, however it exits.
#include <filesystem>
#include <optional>
#include <string>

#include "common/result.hpp"

namespace magcald {

class StateLock {
public:
    static constexpr const char* kFileName = "magcald.lock";

    // Creates DIR (as Store::prepare would) and the lock file if missing, locks it without waiting and
    // writes this process's pid into it. Error code "locked" when another process holds it (the message
    // names the file and the holder's pid when the file gives one), "storage_failed" otherwise.
    static magcal::Result<StateLock> acquire(const std::filesystem::path& dir);

    StateLock(StateLock&& other) noexcept;
    StateLock& operator=(StateLock&& other) noexcept;
    StateLock(const StateLock&) = delete;
    StateLock& operator=(const StateLock&) = delete;
    ~StateLock();

    const std::filesystem::path& path() const { return path_; }

private:
    StateLock(int fd, std::filesystem::path path) : fd_(fd), path_(std::move(path)) {}
    int fd_ = -1;
    std::filesystem::path path_;
};

}  // namespace magcald
