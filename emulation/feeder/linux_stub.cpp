#include "linux_stub.hpp"

#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

extern "C" {
#include <i2c/smbus.h>   // libi2c 4.3's header has no extern "C" guard of its own
}

namespace magcal::emu {

Result<std::unique_ptr<LinuxStub>> LinuxStub::open(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
    if (fd < 0) return Error{"no_device", "cannot open " + path + ": " + std::strerror(errno)};
    unsigned long funcs = 0;
    if (::ioctl(fd, I2C_FUNCS, &funcs) < 0 || (funcs & I2C_FUNC_SMBUS_I2C_BLOCK) != I2C_FUNC_SMBUS_I2C_BLOCK) {
        ::close(fd);
        return Error{"invalid", path + " offers no I2C-block reads and writes (I2C_FUNCS)"};
    }
    return std::unique_ptr<LinuxStub>(new LinuxStub(fd));
}

std::string LinuxStub::find_stub_device() {
    namespace fs = std::filesystem;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator("/sys/class/i2c-adapter", ec)) {
        std::ifstream in(e.path() / "name");
        std::string name;
        std::getline(in, name);
        if (name == "SMBus stub driver") return "/dev/" + e.path().filename().string();
    }
    return "";
}

LinuxStub::~LinuxStub() { ::close(fd_); }

bool LinuxStub::select(std::uint8_t address) {
    if (selected_ == address) return true;
    if (::ioctl(fd_, I2C_SLAVE_FORCE, static_cast<unsigned long>(address)) < 0) return false;
    selected_ = address;
    return true;
}

bool LinuxStub::read(std::uint8_t address, std::uint8_t reg, std::span<std::uint8_t> out) {
    if (out.size() > I2C_SMBUS_BLOCK_MAX || !select(address)) return false;
    const int n = i2c_smbus_read_i2c_block_data(fd_, reg, static_cast<std::uint8_t>(out.size()), out.data());
    return n == static_cast<int>(out.size());
}

bool LinuxStub::write(std::uint8_t address, std::uint8_t reg, std::span<const std::uint8_t> bytes) {
    if (bytes.size() > I2C_SMBUS_BLOCK_MAX || !select(address)) return false;
    return i2c_smbus_write_i2c_block_data(fd_, reg, static_cast<std::uint8_t>(bytes.size()), bytes.data()) == 0;
}

}  // namespace magcal::emu
