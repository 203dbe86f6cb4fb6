// USB/Bluetooth HID access behind a small interface (hidapi in production, ScriptedHid in tests), and the
// selection of a device by VID:PID or by path.
#pragma once

#include "core/result.hpp"

#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace vkface::capture {

struct HidDeviceInfo {
    std::string path;
    std::uint16_t vendorId = 0;
    std::uint16_t productId = 0;
    std::string manufacturer;
    std::string product;
    std::string serial;
    int interfaceNumber = -1;
};

class HidDevice {
public:
    virtual ~HidDevice() = default;
    // Reads one input report into `buffer` (report ID first when the device numbers its reports),
    // waiting at most timeoutMs. Returns the report's size, 0 when none came in time, or an error when
    // the device is gone.
    virtual Result<std::size_t> read(std::span<std::uint8_t> buffer, int timeoutMs) = 0;
};

class HidApi {
public:
    virtual ~HidApi() = default;
    // Devices with this vendor and product (0 matches any).
    virtual Result<std::vector<HidDeviceInfo>> enumerate(std::uint16_t vendorId, std::uint16_t productId) = 0;
    virtual Result<std::unique_ptr<HidDevice>> open(const std::string& path) = 0;
};

// hidapi over Linux hidraw. Process-wide; hid_init runs once on first use.
HidApi& systemHid();

// "28de:2000" (hexadecimal VID:PID, optionally ":N" for the N-th such interface) or a device path.
struct HidSelector {
    std::optional<std::uint16_t> vendorId;
    std::optional<std::uint16_t> productId;
    int index = 0;
    std::string path;
};
Result<HidSelector> parseHidSelector(const std::string& text);
// The device the selector names now.
Result<HidDeviceInfo> findHidDevice(HidApi& api, const HidSelector& selector);

// In-memory HID devices whose input reports a test queues. Thread-safe.
class ScriptedHid final : public HidApi {
public:
    void add(HidDeviceInfo info);
    void queueReport(const std::string& path, std::vector<std::uint8_t> report);
    void unplug(const std::string& path); // reads fail, enumerate and open no longer find it
    void replug(const std::string& path);

    Result<std::vector<HidDeviceInfo>> enumerate(std::uint16_t vendorId, std::uint16_t productId) override;
    Result<std::unique_ptr<HidDevice>> open(const std::string& path) override;

private:
    struct Device {
        HidDeviceInfo info;
        bool present = true;
        std::uint64_t generation = 0; // bumped by unplug: handles of an older generation are dead
        std::deque<std::vector<std::uint8_t>> reports;
    };
    class Handle;
    Device* find(const std::string& path);

    mutable std::mutex mutex_;
    std::vector<std::unique_ptr<Device>> devices_;
};

} // namespace vkface::capture
