// Bounded hand-over queue: a ring under a mutex (short critical sections, no allocation after
// construction) and an eventfd for poll().
#include "sample_queue.hpp"

#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <stdexcept>

namespace magcald {

SampleQueue::SampleQueue(std::size_t capacity) : ring_(capacity == 0 ? 1 : capacity) {
    efd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (efd_ < 0) throw std::runtime_error("eventfd failed");
}

SampleQueue::~SampleQueue() {
    if (efd_ >= 0) ::close(efd_);
}

void SampleQueue::push(const AcqEvent& event) { push_all(std::span<const AcqEvent>(&event, 1)); }

void SampleQueue::push_all(std::span<const AcqEvent> events) {
    if (events.empty()) return;
    bool wake = false;
    {
        std::lock_guard lock(mu_);
        if (size_ == 0) first_ns_ = events.front().t_ns;
        bool urgent = prompt_.load(std::memory_order_relaxed) || events.back().t_ns - first_ns_ >= kLazyWakeNs;
        for (const AcqEvent& event : events) {
            urgent |= event.kind != AcqEventKind::sample && event.kind != AcqEventKind::watermark;
            if (size_ == ring_.size()) {   // the loop fell behind: overwrite the oldest
                head_ = (head_ + 1) % ring_.size();
                --size_;
                ++dropped_;
            }
            ring_[(head_ + size_) % ring_.size()] = event;
            ++size_;
        }
        urgent |= size_ >= ring_.size() / 2;
        if (urgent && !signalled_) {
            signalled_ = true;
            wake = true;
            ++wakeups_;
        }
    }
    // One wake-up per batch: the loop drains everything it finds.
    if (wake) {
        const std::uint64_t one = 1;
        ssize_t rc;
        do rc = ::write(efd_, &one, sizeof one);
        while (rc < 0 && errno == EINTR);
    }
}

void SampleQueue::drain(std::vector<AcqEvent>& out) {
    std::uint64_t value;
    while (::read(efd_, &value, sizeof value) < 0 && errno == EINTR) {
    }
    std::lock_guard lock(mu_);
    out.reserve(out.size() + size_);
    for (std::size_t i = 0; i < size_; ++i) out.push_back(ring_[(head_ + i) % ring_.size()]);
    head_ = 0;
    size_ = 0;
    signalled_ = false;
}

std::uint64_t SampleQueue::wakeups() const {
    std::lock_guard lock(mu_);
    return wakeups_;
}

std::uint64_t SampleQueue::dropped() const {
    std::lock_guard lock(mu_);
    return dropped_;
}

}  // namespace magcald
