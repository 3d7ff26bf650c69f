#include "emulation/shared_state.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>

namespace magcal::emu {

struct SharedState::Header {
    std::uint64_t magic;          // kMagic once initialised
    std::uint64_t layout_key;
    std::uint64_t n_mux, n_chips;
    std::int64_t epoch_ns;        // CLOCK_MONOTONIC at t = 0
    pthread_mutex_t mutex;
};

namespace {

constexpr std::uint64_t kMagic = 0x6d616763616c656dULL;   // "magcalem"
constexpr std::uint64_t kVersion = 2;   // 2: one ChipStateBlock per chip, whatever the model

std::int64_t monotonic_ns() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

std::size_t align8(std::size_t n) { return (n + 7) & ~std::size_t{7}; }

std::size_t block_size(std::size_t n_mux, std::size_t n_chips, std::size_t header) {
    return align8(header) + align8(n_mux * sizeof(MuxState)) + n_chips * sizeof(ChipStateBlock);
}

void init_mutex(pthread_mutex_t* m, bool shared) {
    pthread_mutexattr_t a;
    pthread_mutexattr_init(&a);
    // Priority inheritance: the daemon's real-time bus workers take this lock on every emulated transfer.
    pthread_mutexattr_setprotocol(&a, PTHREAD_PRIO_INHERIT);
    if (shared) {
        pthread_mutexattr_setpshared(&a, PTHREAD_PROCESS_SHARED);
        pthread_mutexattr_setrobust(&a, PTHREAD_MUTEX_ROBUST);
    }
    pthread_mutex_init(m, &a);
    pthread_mutexattr_destroy(&a);
}

}  // namespace

std::uint64_t SharedState::hash_text(const std::string& text) {
    std::uint64_t h = 1469598103934665603ULL;
    for (unsigned char c : text) {
        h ^= c;
        h *= 1099511628211ULL;
    }
    return h;
}

std::string SharedState::default_path_for(const std::string& emulation_real_path) {
    if (const char* p = std::getenv("MAGCALD_EMULATION_STATE"); p && *p) return p;
    struct stat st{};
    const std::string dir = ::stat("/dev/shm", &st) == 0 && S_ISDIR(st.st_mode) ? "/dev/shm" : "/tmp";
    char buf[96];
    std::snprintf(buf, sizeof buf, "/magcald-emu-%u-%016llx", static_cast<unsigned>(::getuid()),
                  static_cast<unsigned long long>(hash_text(emulation_real_path)));
    return dir + buf;
}

Result<std::unique_ptr<SharedState>> SharedState::open_file(const std::string& path, std::uint64_t layout_key,
                                                            std::size_t n_mux, std::size_t n_chips) {
    const std::uint64_t key = layout_key ^ (kVersion * 0x9e3779b97f4a7c15ULL) ^ (n_mux << 32) ^ n_chips;
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0600);
    if (fd < 0) return Error{"emulation_state", "cannot open the emulation state file " + path + ": " + std::strerror(errno)};
    // The flock orders creation: whoever holds it initialises; the others then see kMagic.
    while (::flock(fd, LOCK_EX) != 0 && errno == EINTR) {
    }
    const std::size_t size = block_size(n_mux, n_chips, sizeof(Header));
    struct stat st{};
    ::fstat(fd, &st);
    bool fresh = static_cast<std::size_t>(st.st_size) != size;
    if (fresh && ::ftruncate(fd, static_cast<off_t>(size)) != 0) {
        const int e = errno;
        ::close(fd);
        return Error{"emulation_state", "cannot size " + path + ": " + std::strerror(e)};
    }
    void* base = ::mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    if (base == MAP_FAILED) {
        const int e = errno;
        ::close(fd);
        return Error{"emulation_state", "cannot map " + path + ": " + std::strerror(e)};
    }
    auto* h = static_cast<Header*>(base);
    if (h->magic != kMagic || h->layout_key != key || h->n_mux != n_mux || h->n_chips != n_chips) fresh = true;
    std::unique_ptr<SharedState> s(new SharedState());
    s->header_ = h;
    s->base_ = base;
    s->size_ = size;
    s->mapped_ = true;
    s->path_ = path;
    if (fresh) {
        std::memset(base, 0, size);
        h->layout_key = key;
        h->n_mux = n_mux;
        h->n_chips = n_chips;
        h->epoch_ns = monotonic_ns();
        init_mutex(&h->mutex, true);
        s->fresh_ = true;
        // Keep the flock until publish(): the caller powers the models on first.
        s->size_ = size;
        s->fresh_fd_ = fd;
        return s;
    }
    ::flock(fd, LOCK_UN);
    ::close(fd);
    return s;
}

Result<std::int64_t> SharedState::read_epoch_ns(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return Error{"emulation_state", "cannot open the emulation state file " + path + ": " + std::strerror(errno)};
    while (::flock(fd, LOCK_SH) != 0 && errno == EINTR) {   // the creator holds LOCK_EX until publish()
    }
    Header h{};
    const ssize_t n = ::pread(fd, &h, sizeof h, 0);
    ::close(fd);
    if (n != static_cast<ssize_t>(sizeof h) || h.magic != kMagic)
        return Error{"emulation_state", path + " is not an initialised emulation state (no world started on it yet)"};
    return h.epoch_ns;
}

std::unique_ptr<SharedState> SharedState::create_private(std::size_t n_mux, std::size_t n_chips) {
    const std::size_t size = block_size(n_mux, n_chips, sizeof(Header));
    void* base = ::operator new(size, std::align_val_t{64});
    std::memset(base, 0, size);
    auto* h = static_cast<Header*>(base);
    h->n_mux = n_mux;
    h->n_chips = n_chips;
    h->epoch_ns = monotonic_ns();
    init_mutex(&h->mutex, false);
    std::unique_ptr<SharedState> s(new SharedState());
    s->header_ = h;
    s->base_ = base;
    s->size_ = size;
    s->fresh_ = true;
    return s;
}

void SharedState::publish() {
    if (fresh_fd_ >= 0) {
        std::atomic_thread_fence(std::memory_order_release);
        header_->magic = kMagic;
        ::msync(base_, size_, MS_ASYNC);
        ::flock(fresh_fd_, LOCK_UN);
        ::close(fresh_fd_);
        fresh_fd_ = -1;
    } else if (!mapped_) {
        header_->magic = kMagic;
    }
}

SharedState::~SharedState() {
    if (fresh_fd_ >= 0) publish();
    if (mapped_) {
        ::munmap(base_, size_);
    } else if (base_) {
        pthread_mutex_destroy(&header_->mutex);
        ::operator delete(base_, std::align_val_t{64});
    }
}

MuxState* SharedState::mux(std::size_t i) {
    auto* p = reinterpret_cast<MuxState*>(static_cast<char*>(base_) + align8(sizeof(Header)));
    return p + i;
}

ChipStateBlock* SharedState::chip(std::size_t i) {
    auto* p = reinterpret_cast<ChipStateBlock*>(static_cast<char*>(base_) + align8(sizeof(Header)) +
                                              align8(header_->n_mux * sizeof(MuxState)));
    return p + i;
}

std::size_t SharedState::mux_count() const { return header_->n_mux; }
std::size_t SharedState::chip_count() const { return header_->n_chips; }

void SharedState::lock() {
    const int rc = pthread_mutex_lock(&header_->mutex);
    if (rc == EOWNERDEAD) pthread_mutex_consistent(&header_->mutex);   // its owner died mid-transaction
}

void SharedState::unlock() { pthread_mutex_unlock(&header_->mutex); }

double SharedState::now_s() const {
    if (clock_) return clock_();
    return static_cast<double>(monotonic_ns() - header_->epoch_ns) * 1e-9;
}

std::int64_t SharedState::epoch_ns() const { return header_->epoch_ns; }

void SharedState::set_clock(std::function<double()> now_s) { clock_ = std::move(now_s); }

}  // namespace magcal::emu
