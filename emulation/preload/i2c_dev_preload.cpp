// LD_PRELOAD interposer: /dev/i2c-N and /dev/i2c/N answered by the emulated hardware of the file
// named by MAGCALD_EMULATION (hardware.md §5.1 lists the traps handled here: fortify's __open_2,
// open64, openat, __ioctl_time64, close tracking). An emulated open returns a real descriptor on
// /dev/null, so close/fcntl/poll keep working; the descriptor is remembered until close().
// Everything else goes to the real libc. State is shared between processes (shared_state.hpp).
//
// Environment:
//   MAGCALD_EMULATION=PATH          the emulation file (unset: the library does nothing)
//   MAGCALD_EMULATION_STATE=PATH    the shared state file (default /dev/shm/magcald-emu-<uid>-<hash>)
//   MAGCALD_EMULATION_NACK=EREMOTEIO  report a NACK as EREMOTEIO (Raspberry Pi style) instead of ENXIO
// platform.truth_log in the file: this process appends a truth row (truth_log.hpp) after an emulated
// transaction when 20 ms of platform time have passed since its previous row.
// A file giving platform.location has its field evaluated with the WMM (emu/field_resolution.hpp).
#include <dlfcn.h>
#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <climits>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <vector>

#include "emulation/hardware.hpp"
#include "emulation/truth_log.hpp"
#include "smbus_translate.hpp"

#define EXPORT extern "C" __attribute__((visibility("default")))

namespace {

using namespace magcal;
using namespace magcal::emu;

// ---- the real libc functions ------------------------------------------------------------------
template <typename F>
F real(const char* name) {
    return reinterpret_cast<F>(dlsym(RTLD_NEXT, name));
}
using open_fn = int (*)(const char*, int, ...);
using openat_fn = int (*)(int, const char*, int, ...);
using ioctl_fn = int (*)(int, unsigned long, ...);
using read_fn = ssize_t (*)(int, void*, size_t);
using write_fn = ssize_t (*)(int, const void*, size_t);
using close_fn = int (*)(int);

struct RealLibc {
    open_fn open = real<open_fn>("open");
    open_fn open64 = real<open_fn>("open64");
    openat_fn openat = real<openat_fn>("openat");
    openat_fn openat64 = real<openat_fn>("openat64");
    ioctl_fn ioctl = real<ioctl_fn>("ioctl");
    ioctl_fn ioctl_time64 = real<ioctl_fn>("__ioctl_time64");
    read_fn read = real<read_fn>("read");
    write_fn write = real<write_fn>("write");
    close_fn close = real<close_fn>("close");
};
RealLibc& libc() {
    static RealLibc r;
    return r;
}

// ---- the emulated world (built on first use; never destroyed: other threads may still use it) ---
struct TruthLog {   // platform.truth_log: rows appended at most every 20 ms of platform time
    int fd = -1;
    std::mutex mutex;
    double last_t = -1;
    std::unique_ptr<TruthLogWriter> writer;
};
struct World {
    std::once_flag once;
    EmulatedWorld* world = nullptr;
    TruthLog truth;
};
World g;

void open_truth_log(EmulatedWorld& w) {
    const std::string& path = w.platform->config().truth_log;
    if (path.empty()) return;
    g.truth.fd = libc().open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (g.truth.fd < 0) {
        std::fprintf(stderr, "magcald-emu: cannot open truth_log %s: %s\n", path.c_str(), std::strerror(errno));
        return;
    }
    g.truth.writer = std::make_unique<TruthLogWriter>(*w.platform);
    if (lseek(g.truth.fd, 0, SEEK_END) == 0) {
        const std::string h = g.truth.writer->header();
        (void)!libc().write(g.truth.fd, h.data(), h.size());
    }
}

// Called after each emulated transaction: one row (one write, so lines from several processes
// never interleave) when 20 ms of platform time have passed since this process's last row.
void log_truth() {
    if (g.truth.fd < 0 || !g.world) return;
    const double t = g.world->hardware->now_s();
    std::lock_guard lock(g.truth.mutex);
    if (g.truth.last_t >= 0 && t - g.truth.last_t < 0.02) return;
    g.truth.last_t = t;
    const std::string row = g.truth.writer->row(t);
    (void)!libc().write(g.truth.fd, row.data(), row.size());
}

EmulatedWorld* world() {
    const char* path = std::getenv("MAGCALD_EMULATION");
    if (!path || !*path) return nullptr;
    std::call_once(g.once, [path] {
        std::ifstream in(path);   // glibc's internal open: not interposed
        if (!in) {
            std::fprintf(stderr, "magcald-emu: cannot read MAGCALD_EMULATION=%s: %s\n", path, std::strerror(errno));
            return;
        }
        std::ostringstream text;
        text << in.rdbuf();
        char resolved[PATH_MAX];
        const std::string real_path = realpath(path, resolved) ? resolved : path;
        auto w = build_emulated_world(text.str(), path, SharedState::default_path_for(real_path));
        if (!w) {
            std::fprintf(stderr, "magcald-emu: %s\n", w.error().message.c_str());
            return;
        }
        if (const char* nack = std::getenv("MAGCALD_EMULATION_NACK"); nack && std::strcmp(nack, "EREMOTEIO") == 0)
            for (const auto& b : w->platform->config().buses)
                if (auto* bus = w->hardware->bus(b.number)) bus->set_nack_errno(EREMOTEIO);
        g.world = new EmulatedWorld(std::move(w.value()));
        open_truth_log(*g.world);
    });
    return g.world;
}

// ---- emulated descriptors ----------------------------------------------------------------------
constexpr int kMaxFd = 8192;   // descriptors above this are not emulated (EMFILE)
struct FdInfo {
    EmulatedRootBus* bus = nullptr;
    std::uint16_t addr = 0;
};
std::array<std::atomic<bool>, kMaxFd> g_tracked{};   // fast check for every read/write/close
std::mutex g_fd_mutex;
std::array<FdInfo, kMaxFd>* g_fds = new std::array<FdInfo, kMaxFd>();

bool tracked(int fd) { return fd >= 0 && fd < kMaxFd && g_tracked[static_cast<std::size_t>(fd)].load(std::memory_order_acquire); }

FdInfo fd_info(int fd) {
    std::lock_guard lock(g_fd_mutex);
    return (*g_fds)[static_cast<std::size_t>(fd)];
}

int fail(int err) {
    errno = err;
    return -1;
}

// Returns -2 when the path is not ours (the caller uses the real libc), else the fd or -1.
int emulated_open(const char* path, int flags) {
    if (!path) return -2;
    auto number = Hardware::bus_number_from_path(path);
    if (!number) return -2;
    EmulatedWorld* w = world();
    if (!w) return -2;
    EmulatedRootBus* bus = w->hardware->bus(*number);
    if (!bus) return fail(ENOENT);   // no such adapter in the emulation file
    const int fd = libc().open("/dev/null", O_RDWR | (flags & O_CLOEXEC));
    if (fd < 0) return -1;
    if (fd >= kMaxFd) {
        libc().close(fd);
        return fail(EMFILE);
    }
    std::lock_guard lock(g_fd_mutex);
    (*g_fds)[static_cast<std::size_t>(fd)] = FdInfo{bus, 0};
    g_tracked[static_cast<std::size_t>(fd)].store(true, std::memory_order_release);
    return fd;
}

int rdwr(EmulatedRootBus& bus, const i2c_rdwr_ioctl_data* d) {
    if (!d || !d->msgs || d->nmsgs == 0 || d->nmsgs > I2C_RDWR_IOCTL_MAX_MSGS) return fail(EINVAL);
    std::array<I2cMessage, I2C_RDWR_IOCTL_MAX_MSGS> storage{};   // on the stack: no allocation per transfer
    const std::span<I2cMessage> msgs(storage.data(), d->nmsgs);
    for (std::size_t i = 0; i < d->nmsgs; ++i) {
        const i2c_msg& m = d->msgs[i];
        if (m.len > 8192 || (m.flags & (I2C_M_TEN | I2C_M_RECV_LEN)) || m.addr > 0x7f) return fail(EINVAL);
        if (m.len > 0 && !m.buf) return fail(EFAULT);
        msgs[i] = I2cMessage{static_cast<std::uint8_t>(m.addr), (m.flags & I2C_M_RD) != 0, m.buf, m.len};
    }
    const io::I2cError e = bus.transfer(msgs);
    log_truth();
    if (e) return fail(e.os_errno ? e.os_errno : EIO);
    return static_cast<int>(d->nmsgs);
}

// bus.adapter = "smbus": what the kernel's i2c-stub offers (i2cdetect -F on Debian 12's 6.1): quick,
// send/receive byte, byte and word data, I2C block read/write. No I2C_RDWR, no SMBus block, no process call.
constexpr unsigned long kSmbusOnlyFuncs = I2C_FUNC_SMBUS_QUICK | I2C_FUNC_SMBUS_BYTE | I2C_FUNC_SMBUS_BYTE_DATA |
                                          I2C_FUNC_SMBUS_WORD_DATA | I2C_FUNC_SMBUS_I2C_BLOCK;

bool smbus_size_offered(std::uint32_t size) {
    switch (size) {
        case I2C_SMBUS_QUICK:
        case I2C_SMBUS_BYTE:
        case I2C_SMBUS_BYTE_DATA:
        case I2C_SMBUS_WORD_DATA:
        case I2C_SMBUS_I2C_BLOCK_DATA:
        case I2C_SMBUS_I2C_BLOCK_BROKEN: return true;
        default: return false;
    }
}

int emulated_ioctl(int fd, unsigned long request, void* arg) {
    FdInfo info = fd_info(fd);
    switch (request) {
        case I2C_SLAVE:
        case I2C_SLAVE_FORCE: {
            const auto addr = reinterpret_cast<unsigned long>(arg);
            if (addr > 0x7f) return fail(EINVAL);
            std::lock_guard lock(g_fd_mutex);
            (*g_fds)[static_cast<std::size_t>(fd)].addr = static_cast<std::uint16_t>(addr);
            return 0;
        }
        case I2C_TENBIT: return arg ? fail(EINVAL) : 0;   // the emulated adapter has 7-bit addresses only
        case I2C_PEC:
        case I2C_RETRIES:
        case I2C_TIMEOUT: return 0;
        case I2C_FUNCS:
            if (!arg) return fail(EFAULT);
            *static_cast<unsigned long*>(arg) = info.bus->smbus_only() ? kSmbusOnlyFuncs : I2C_FUNC_I2C | I2C_FUNC_SMBUS_EMUL;
            return 0;
        case I2C_RDWR:
            // An adapter without master_xfer: i2c_transfer() answers -EOPNOTSUPP.
            if (info.bus->smbus_only()) return fail(EOPNOTSUPP);
            return rdwr(*info.bus, static_cast<const i2c_rdwr_ioctl_data*>(arg));
        case I2C_SMBUS: {
            const auto* d = static_cast<const i2c_smbus_ioctl_data*>(arg);
            if (!d) return fail(EFAULT);
            if (info.bus->smbus_only() && !smbus_size_offered(d->size)) return fail(EOPNOTSUPP);
            const int err = preload::smbus_transfer(*info.bus, info.addr, d->read_write, d->command, d->size, d->data);
            log_truth();
            return err ? fail(err) : 0;
        }
        default: return fail(ENOTTY);
    }
}

ssize_t emulated_transfer(int fd, void* buf, size_t count, bool is_read) {
    FdInfo info = fd_info(fd);
    if (info.bus->smbus_only()) return fail(EOPNOTSUPP);   // i2c_master_send/recv need master_xfer too
    if (count > 8192) count = 8192;   // i2c-dev's cap for plain read()/write()
    I2cMessage m{static_cast<std::uint8_t>(info.addr), is_read, static_cast<std::uint8_t*>(buf), count};
    const io::I2cError e = info.bus->transfer(std::span(&m, 1));
    log_truth();
    if (e) return fail(e.os_errno ? e.os_errno : EIO);
    return static_cast<ssize_t>(count);
}

// libc declares the path nonnull; a caller may still pass NULL, and then libc reports EFAULT.
__attribute__((noinline)) bool absolute(const char* path) { return path && path[0] == '/'; }

int mode_arg(int flags, va_list ap) {
    return (flags & O_CREAT) || (flags & O_TMPFILE) == O_TMPFILE ? va_arg(ap, int) : 0;
}

}  // namespace

// ---- the interposed entry points ---------------------------------------------------------------
EXPORT int open(const char* path, int flags, ...) {
    va_list ap;
    va_start(ap, flags);
    const int mode = mode_arg(flags, ap);
    va_end(ap);
    if (int fd = emulated_open(path, flags); fd != -2) return fd;
    return libc().open(path, flags, mode);
}

EXPORT int open64(const char* path, int flags, ...) {
    va_list ap;
    va_start(ap, flags);
    const int mode = mode_arg(flags, ap);
    va_end(ap);
    if (int fd = emulated_open(path, flags); fd != -2) return fd;
    return libc().open64(path, flags, mode);
}

EXPORT int openat(int dirfd, const char* path, int flags, ...) {
    va_list ap;
    va_start(ap, flags);
    const int mode = mode_arg(flags, ap);
    va_end(ap);
    if (absolute(path))
        if (int fd = emulated_open(path, flags); fd != -2) return fd;
    return libc().openat(dirfd, path, flags, mode);
}

EXPORT int openat64(int dirfd, const char* path, int flags, ...) {
    va_list ap;
    va_start(ap, flags);
    const int mode = mode_arg(flags, ap);
    va_end(ap);
    if (absolute(path))
        if (int fd = emulated_open(path, flags); fd != -2) return fd;
    return libc().openat64(dirfd, path, flags, mode);
}

// _FORTIFY_SOURCE turns open(path, non-constant flags) into these (bits/fcntl2.h).
EXPORT int __open_2(const char* path, int flags) { return open(path, flags); }
EXPORT int __open64_2(const char* path, int flags) { return open64(path, flags); }
EXPORT int __openat_2(int dirfd, const char* path, int flags) { return openat(dirfd, path, flags); }
EXPORT int __openat64_2(int dirfd, const char* path, int flags) { return openat64(dirfd, path, flags); }

EXPORT int ioctl(int fd, unsigned long request, ...) {
    va_list ap;
    va_start(ap, request);
    void* arg = va_arg(ap, void*);
    va_end(ap);
    if (tracked(fd)) return emulated_ioctl(fd, request, arg);
    return libc().ioctl(fd, request, arg);
}

// 32-bit glibc with _TIME_BITS=64 redirects ioctl here (sys/ioctl.h).
EXPORT int __ioctl_time64(int fd, unsigned long request, ...) {
    va_list ap;
    va_start(ap, request);
    void* arg = va_arg(ap, void*);
    va_end(ap);
    if (tracked(fd)) return emulated_ioctl(fd, request, arg);
    if (libc().ioctl_time64) return libc().ioctl_time64(fd, request, arg);
    return libc().ioctl(fd, request, arg);
}

EXPORT ssize_t read(int fd, void* buf, size_t count) {
    if (tracked(fd)) return emulated_transfer(fd, buf, count, true);
    return libc().read(fd, buf, count);
}

EXPORT ssize_t write(int fd, const void* buf, size_t count) {
    if (tracked(fd)) return emulated_transfer(fd, const_cast<void*>(buf), count, false);
    return libc().write(fd, buf, count);
}

EXPORT int close(int fd) {
    if (tracked(fd)) {
        std::lock_guard lock(g_fd_mutex);
        g_tracked[static_cast<std::size_t>(fd)].store(false, std::memory_order_release);
        (*g_fds)[static_cast<std::size_t>(fd)] = FdInfo{};
    }
    return libc().close(fd);
}
