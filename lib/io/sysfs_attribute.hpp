#pragma once
// One sysfs attribute file, read or written the way the kernel serves it and never more: a sysfs
// show() returns at most one page (PAGE_SIZE, 4096 bytes on every Linux port magcald runs on), so a
// longer file is not a sysfs attribute (a 3 GB `name`, a symlink to /dev/zero) and is refused after
// kSysfsAttributeMaxBytes + 1 bytes instead of being read whole.
// Opened with O_NONBLOCK (a FIFO put where an attribute belongs cannot block the caller in open()),
// O_CLOEXEC, O_NOCTTY and O_NOFOLLOW (the attribute itself is a regular file in sysfs; the symlinks
// of a real tree, /sys/bus/iio/devices/iio:deviceN -> ../../devices/..., are directories above it and
// are followed as usual), then fstat: anything but a regular file is refused, naming the file.
#include <cstddef>
#include <string>
#include <string_view>

#include "common/result.hpp"

namespace magcal::io {

inline constexpr std::size_t kSysfsAttributeMaxBytes = 4096;

// The attribute's text without its trailing newline (and trailing blanks). Error codes: "no_device"
// (absent: ENOENT/ENODEV/ENXIO), "permission" (EACCES/EPERM), "io" (not a regular file, a symbolic
// link, longer than kSysfsAttributeMaxBytes, a read error). Messages name the file.
Result<std::string> read_sysfs_attribute(const std::string& path);

// Writes `text` to an existing attribute (O_WRONLY|O_TRUNC, same open flags and checks as reading).
Status write_sysfs_attribute(const std::string& path, std::string_view text);

}  // namespace magcal::io
