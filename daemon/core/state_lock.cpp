#include "state_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

namespace magcald {
namespace {

// The holder's pid as it wrote it ("1234\n"); empty when the file holds nothing readable.
std::string holder_pid(int fd) {
    char buf[32] = {};
    ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
    if (n <= 0) return {};
    std::string s(buf, static_cast<std::size_t>(n));
    while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
    if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos) return {};
    return s;
}

}  // namespace

magcal::Result<StateLock> StateLock::acquire(const std::filesystem::path& dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return magcal::Error{"storage_failed", fmt::format("cannot create the state directory {}: {}", dir.string(), ec.message())};
    const std::filesystem::path path = dir / kFileName;
    // O_NOFOLLOW: a symlink planted in the directory cannot make us truncate another file.
    int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0)
        return magcal::Error{"storage_failed", fmt::format("cannot open the lock file {}: {}", path.string(), std::strerror(errno))};
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
        const int err = errno;
        std::string pid = err == EWOULDBLOCK ? holder_pid(fd) : std::string();
        ::close(fd);
        if (err != EWOULDBLOCK)
            return magcal::Error{"storage_failed", fmt::format("cannot lock {}: {}", path.string(), std::strerror(err))};
        return magcal::Error{"locked", fmt::format("the state directory {} is in use: {} is locked by {} (another magcald is "
                                                   "running; stop it first, e.g. systemctl stop magcald)",
                                                   dir.string(), path.string(),
                                                   pid.empty() ? std::string("another process") : "pid " + pid)};
    }
    const std::string me = fmt::format("{}\n", ::getpid());
    if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, me.data(), me.size(), 0) != static_cast<ssize_t>(me.size())) {
        const int err = errno;
        ::close(fd);
        return magcal::Error{"storage_failed", fmt::format("cannot write the lock file {}: {}", path.string(), std::strerror(err))};
    }
    return StateLock(fd, path);
}

StateLock::StateLock(StateLock&& other) noexcept : fd_(other.fd_), path_(std::move(other.path_)) { other.fd_ = -1; }

StateLock& StateLock::operator=(StateLock&& other) noexcept {
    if (this != &other) {
        if (fd_ >= 0) ::close(fd_);
        fd_ = other.fd_;
        path_ = std::move(other.path_);
        other.fd_ = -1;
    }
    return *this;
}

StateLock::~StateLock() {
    if (fd_ >= 0) ::close(fd_);   // the kernel releases the lock; the file stays (its pid is stale, harmless)
}

}  // namespace magcald
