#pragma once
// A number another process writes into a file (the emulated load current, the emulated temperature),
// read on the sample path cheaply: the cached value is returned, and the file is looked at again (stat,
// and read only when its mtime, size or inode changed) at most once per refresh interval (100 ms).
// A missing or unreadable file, or text that is not a finite number, gives the default value.
// Thread-safe: value() is lock-free except for the one thread that refreshes (try_lock: the others do
// not wait). No allocation after construction.
#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>

namespace magcal::emu {

class InputFile {
public:
    InputFile(std::string path, double default_value) : path_(std::move(path)), default_(default_value), value_(default_value) {}
    double value() const;
    const std::string& path() const { return path_; }
    // Tests: 0 re-checks the file on every call.
    void set_refresh_interval_s(double s) { interval_ns_.store(static_cast<std::int64_t>(s * 1e9)); next_check_ns_.store(0); }

private:
    void refresh(std::int64_t now_ns) const;
    std::string path_;
    double default_;
    mutable std::atomic<double> value_;
    mutable std::atomic<std::int64_t> next_check_ns_{0};
    std::atomic<std::int64_t> interval_ns_{100'000'000};
    mutable std::mutex refresh_mutex_;
    mutable std::int64_t seen_mtime_ns_ = -1, seen_size_ = -1;
    mutable std::uint64_t seen_ino_ = 0;
};

}  // namespace magcal::emu
