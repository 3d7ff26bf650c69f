#include "io/sysfs_attribute.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace magcal::io {
namespace {

constexpr int kOpenFlags = O_NONBLOCK | O_CLOEXEC | O_NOCTTY | O_NOFOLLOW;

std::string code_of(int e) {
    if (e == ENOENT || e == ENODEV || e == ENXIO || e == ENOTDIR) return "no_device";
    if (e == EACCES || e == EPERM) return "permission";
    return "io";
}

const char* kind_of(mode_t m) {
    if (S_ISFIFO(m)) return "a FIFO";
    if (S_ISCHR(m)) return "a character device";
    if (S_ISBLK(m)) return "a block device";
    if (S_ISSOCK(m)) return "a socket";
    if (S_ISDIR(m)) return "a directory";
    return "not a regular file";
}

// Opens path and checks that it is a regular file. Returns the fd, or -1 with `err` set.
int open_attribute(const std::string& path, int access, Error& err) {
    const int fd = ::open(path.c_str(), access | kOpenFlags);
    if (fd < 0) {
        const int e = errno;
        if (e == ELOOP)
            err = Error{"io", path + " is a symbolic link; a sysfs attribute is a regular file (refused)"};
        else
            err = Error{code_of(e), "cannot open " + path + ": " + std::strerror(e)};
        return -1;
    }
    struct stat st{};
    if (::fstat(fd, &st) != 0) {
        const int e = errno;
        ::close(fd);
        err = Error{"io", "cannot stat " + path + ": " + std::strerror(e)};
        return -1;
    }
    if (!S_ISREG(st.st_mode)) {
        ::close(fd);
        err = Error{"io", path + " is " + std::string(kind_of(st.st_mode)) + ", not a sysfs attribute (refused)"};
        return -1;
    }
    return fd;
}

}  // namespace

Result<std::string> read_sysfs_attribute(const std::string& path) {
    Error err;
    const int fd = open_attribute(path, O_RDONLY, err);
    if (fd < 0) return err;
    std::string text(kSysfsAttributeMaxBytes + 1, '\0');
    std::size_t used = 0;
    while (used < text.size()) {
        const ssize_t n = ::read(fd, text.data() + used, text.size() - used);
        if (n < 0) {
            if (errno == EINTR) continue;
            const int e = errno;
            ::close(fd);
            return Error{code_of(e) == "no_device" ? "no_device" : "io", "cannot read " + path + ": " + std::strerror(e)};
        }
        if (n == 0) break;
        used += static_cast<std::size_t>(n);
    }
    ::close(fd);
    if (used > kSysfsAttributeMaxBytes)
        return Error{"io", path + " is longer than " + std::to_string(kSysfsAttributeMaxBytes) +
                               " bytes; a sysfs attribute is at most one page (refused)"};
    text.resize(used);
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ' || text.back() == '\t')) text.pop_back();
    return text;
}

Status write_sysfs_attribute(const std::string& path, std::string_view text) {
    if (text.size() > kSysfsAttributeMaxBytes)
        return Status::fail("invalid", "refusing to write " + std::to_string(text.size()) + " bytes to " + path);
    Error err;
    const int fd = open_attribute(path, O_WRONLY | O_TRUNC, err);
    if (fd < 0) return err;
    std::size_t done = 0;
    while (done < text.size()) {
        const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            const int e = errno;
            ::close(fd);
            return Status::fail(code_of(e) == "permission" ? "permission" : "io", "cannot write " + path + ": " + std::strerror(e));
        }
        done += static_cast<std::size_t>(n);
    }
    if (::close(fd) != 0) return Status::fail("io", "cannot write " + path + ": " + std::strerror(errno));
    return {};
}

}  // namespace magcal::io
