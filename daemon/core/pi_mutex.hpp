#pragma once
// A mutex with priority inheritance (PTHREAD_PRIO_INHERIT). The acquisition workers may run with a
// real-time priority; every lock they share with ordinary threads (the loop reading health, draining
// the sample queue) must boost its holder, or a preempted holder would stall a worker for as long as
// the scheduler likes (priority inversion). Meets BasicLockable, so std::lock_guard works.
#include <pthread.h>

namespace magcald {

class PiMutex {
public:
    PiMutex() {
        pthread_mutexattr_t attr;
        pthread_mutexattr_init(&attr);
        pthread_mutexattr_setprotocol(&attr, PTHREAD_PRIO_INHERIT);
        pthread_mutex_init(&m_, &attr);
        pthread_mutexattr_destroy(&attr);
    }
    ~PiMutex() { pthread_mutex_destroy(&m_); }
    PiMutex(const PiMutex&) = delete;
    PiMutex& operator=(const PiMutex&) = delete;

    void lock() { pthread_mutex_lock(&m_); }
    void unlock() { pthread_mutex_unlock(&m_); }

private:
    pthread_mutex_t m_;
};

}  // namespace magcald
