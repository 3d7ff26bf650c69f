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
    // O_NOFOLLOW: a symlink planted in the directory cannot make us truncate another file. The held
    // descriptor is read-only (flock needs no write access), so it never keeps the file system from being
    // remounted read-only; the pid is written through a second, short-lived descriptor.
    int fd = ::open(path.c_str(), O_RDONLY | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0) {
        const int err = errno;
        // A directory this process cannot write is one it cannot damage either (Store::prepare cannot
        // remove or rename anything there): the caller may run without the lock.
        const bool unwritable = err == EROFS || err == EACCES || err == EPERM;
        return magcal::Error{unwritable ? "unwritable" : "storage_failed",
                             fmt::format("cannot open the lock file {}: {}", path.string(), std::strerror(err))};
    }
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
    // The pid is for the loser's message only: the lock is held whether or not it can be written (a
    // file system remounted read-only since the last run keeps the old one, and the loser then names
    // a pid that may be stale).
    const std::string me = fmt::format("{}\n", ::getpid());
    const int wfd = ::open(path.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC | O_NOFOLLOW);
    if (wfd >= 0) {
        (void)!::write(wfd, me.data(), me.size());
        ::close(wfd);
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
