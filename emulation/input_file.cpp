#include "emulation/input_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>

namespace magcal::emu {
namespace {
std::int64_t monotonic_ns() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
}  // namespace

double InputFile::value() const {
    const std::int64_t now = monotonic_ns();
    if (now >= next_check_ns_.load(std::memory_order_relaxed)) refresh(now);
    return value_.load(std::memory_order_relaxed);
}

void InputFile::refresh(std::int64_t now_ns) const {
    std::unique_lock lock(refresh_mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return;   // another thread is at it: use the cached value
    next_check_ns_.store(now_ns + interval_ns_.load(), std::memory_order_relaxed);
    struct stat st{};
    if (::stat(path_.c_str(), &st) != 0) {
        seen_mtime_ns_ = seen_size_ = -1;
        value_.store(default_, std::memory_order_relaxed);
        return;
    }
    const std::int64_t mtime = static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1'000'000'000 + st.st_mtim.tv_nsec;
    if (mtime == seen_mtime_ns_ && st.st_size == seen_size_ && st.st_ino == seen_ino_) return;
    seen_mtime_ns_ = mtime;
    seen_size_ = st.st_size;
    seen_ino_ = st.st_ino;
    char buf[64];
    double v = default_;
    const int fd = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd >= 0) {
        const ssize_t n = ::read(fd, buf, sizeof buf - 1);
        ::close(fd);
        if (n > 0) {
            buf[n] = 0;
            char* end = nullptr;
            const double parsed = std::strtod(buf, &end);
            if (end != buf && std::isfinite(parsed)) v = parsed;
        }
    }
    value_.store(v, std::memory_order_relaxed);
}

}  // namespace magcal::emu
