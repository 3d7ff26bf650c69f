// magcald-emu-clock STATE_FILE: prints the epoch of the emulated world in STATE_FILE (the file
// $MAGCALD_EMULATION_STATE names), CLOCK_MONOTONIC nanoseconds at platform time 0, one integer and a
// newline. Platform time (the truth log's t_s) = CLOCK_MONOTONIC − epoch: this puts magcald's sample
// timestamps on the truth log's clock (scripts/demo.sh). The layout of the file stays
// emulation/shared_state.cpp's business. Exit codes: 0 printed, 1 no initialised world there, 2 usage.
#include <cinttypes>
#include <cstdio>
#include <cstring>

#include "emulation/shared_state.hpp"

int main(int argc, char** argv) {
    if (argc != 2 || std::strcmp(argv[1], "--help") == 0) {
        std::fprintf(stderr, "usage: magcald-emu-clock STATE_FILE\n  prints the emulated world's epoch (CLOCK_MONOTONIC ns at platform time 0)\n");
        return 2;
    }
    auto epoch = magcal::emu::SharedState::read_epoch_ns(argv[1]);
    if (!epoch) {
        std::fprintf(stderr, "magcald-emu-clock: %s\n", epoch.error().message.c_str());
        return 1;
    }
    std::printf("%" PRId64 "\n", epoch.value());
    return 0;
}
