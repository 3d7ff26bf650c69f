#pragma once
// sdbus-c++ 1.2 turns only sdbus::Error into an error reply; any other exception leaving a handler
// kills the daemon (toolchain.md §2.7). Every handler body runs inside guarded().
#include <exception>
#include <string>

#include <sdbus-c++/Error.h>
#include "log/log.hpp"

#include "common/result.hpp"
#include "names.hpp"

namespace magcald::dbus {

template <typename F>
auto guarded(const char* what, F&& body) -> decltype(body()) {
    try {
        return body();
    } catch (const sdbus::Error&) {
        throw;
    } catch (const std::exception& e) {
        magcald::log::error("{}: internal error: {}", what, e.what());
        throw sdbus::Error(error::kFailed, std::string(what) + ": internal error: " + e.what());
    } catch (...) {
        magcald::log::error("{}: internal error", what);
        throw sdbus::Error(error::kFailed, std::string(what) + ": internal error");
    }
}

// Throws the D-Bus error that corresponds to a failed Status.
inline void throw_if_failed(const magcal::Status& status) {
    if (!status.ok()) throw sdbus::Error(error_name_for(status.error().code), status.error().message);
}

}  // namespace magcald::dbus
