#pragma once
// The emulated hardware's mutable state (mux registers, chip registers, the platform clock's epoch)
// in one memory block. Cross-process mode maps a file (MAP_SHARED) so that every process using the
// same emulation file sees the same hardware, as with real chips: `i2cset` selecting a mux channel
// in one process is seen by `i2cget` in the next. A process-shared robust mutex in the block plays
// the kernel adapter lock (a process that dies holding it does not wedge the others).
//
// Platform time t = CLOCK_MONOTONIC now − epoch; the epoch is written by the process that creates
// (or re-initialises) the block. The block is re-initialised when the layout key (a hash of the
// emulation file's text) differs, i.e. when the emulation file changed. Delete the file to restart
// the emulated world at t = 0.
#include <pthread.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "common/result.hpp"
#include "emulation/chip_model.hpp"
#include "emulation/tca9548a_model.hpp"

namespace magcal::emu {

class SharedState {
public:
    // Maps (creating if needed) the state file at path for n_mux muxes and n_chips chips.
    static Result<std::unique_ptr<SharedState>> open_file(const std::string& path, std::uint64_t layout_key,
                                                          std::size_t n_mux, std::size_t n_chips);
    // Process-private state (heap), for in-process tests and tools.
    static std::unique_ptr<SharedState> create_private(std::size_t n_mux, std::size_t n_chips);
    // Where the state of an emulation file lives: $MAGCALD_EMULATION_STATE if set, else
    // /dev/shm/magcald-emu-<uid>-<hash of the file's real path> (or /tmp when /dev/shm is missing).
    static std::string default_path_for(const std::string& emulation_real_path);
    static std::uint64_t hash_text(const std::string& text);   // FNV-1a 64
    // The epoch (CLOCK_MONOTONIC ns at platform time 0) of the world in the state file at path, read
    // without mapping or changing it; waits while its creator is still powering the models on. For tools
    // (magcald-emu-clock) that put a daemon's timestamps on the truth log's clock.
    static Result<std::int64_t> read_epoch_ns(const std::string& path);

    ~SharedState();
    SharedState(const SharedState&) = delete;
    SharedState& operator=(const SharedState&) = delete;

    // True when this process created or re-initialised the block: the caller powers the models on.
    bool fresh() const { return fresh_; }
    // Marks the block initialised (after power-on of all models); until then others wait.
    void publish();

    MuxState* mux(std::size_t i);
    ChipStateBlock* chip(std::size_t i);
    std::size_t mux_count() const;
    std::size_t chip_count() const;

    void lock();
    void unlock();
    double now_s() const;                               // platform time, seconds since the epoch
    std::int64_t epoch_ns() const;                      // CLOCK_MONOTONIC at platform time 0
    void set_clock(std::function<double()> now_s);      // tests: a manual clock instead of CLOCK_MONOTONIC
    const std::string& path() const { return path_; }   // empty for private state

private:
    SharedState() = default;
    struct Header;
    Header* header_ = nullptr;
    void* base_ = nullptr;
    std::size_t size_ = 0;
    bool mapped_ = false;
    bool fresh_ = false;
    int fresh_fd_ = -1;   // flock held from creation until publish()
    std::string path_;
    std::function<double()> clock_;
};

}  // namespace magcal::emu
