#include "capture/hid_api.hpp"

#include "capture/clock.hpp"

#include <algorithm>
#include <charconv>
#include <cwchar>
#include <fmt/format.h>
#include <hidapi.h>
#include <string_view>

namespace vkface::capture {

namespace {

std::string narrow(const wchar_t* text) {
    std::string out;
    if (text == nullptr) {
        return out;
    }
    for (; *text != 0; ++text) {
        out += (*text >= 32 && *text < 127) ? static_cast<char>(*text) : '?';
    }
    return out;
}

class HidapiDevice final : public HidDevice {
public:
    explicit HidapiDevice(hid_device* device)
        : device_(device) {}
    ~HidapiDevice() override { hid_close(device_); }
    HidapiDevice(const HidapiDevice&) = delete;
    HidapiDevice& operator=(const HidapiDevice&) = delete;

    Result<std::size_t> read(std::span<std::uint8_t> buffer, int timeoutMs) override {
        const int n = hid_read_timeout(device_, buffer.data(), buffer.size(), timeoutMs);
        if (n < 0) {
            return makeError(fmt::format("reading the HID device failed: {}", narrow(hid_error(device_))));
        }
        return static_cast<std::size_t>(n);
    }

private:
    hid_device* device_;
};

class Hidapi final : public HidApi {
public:
    Result<std::vector<HidDeviceInfo>> enumerate(std::uint16_t vendorId, std::uint16_t productId) override {
        VKFACE_TRY(init());
        std::vector<HidDeviceInfo> found;
        hid_device_info* list = hid_enumerate(vendorId, productId);
        for (const hid_device_info* d = list; d != nullptr; d = d->next) {
            found.push_back({d->path ? d->path : "", d->vendor_id, d->product_id, narrow(d->manufacturer_string),
                             narrow(d->product_string), narrow(d->serial_number), d->interface_number});
        }
        hid_free_enumeration(list);
        return found;
    }

    Result<std::unique_ptr<HidDevice>> open(const std::string& path) override {
        VKFACE_TRY(init());
        hid_device* device = hid_open_path(path.c_str());
        if (device == nullptr) {
            return makeError(fmt::format("cannot open HID device {}: {} (on Linux, reading hidraw needs a udev rule "
                                         "granting your user access, e.g. TAG+=\"uaccess\" for the device)",
                                         path, narrow(hid_error(nullptr))));
        }
        return std::unique_ptr<HidDevice>(std::make_unique<HidapiDevice>(device));
    }

private:
    Result<void> init() {
        static const int status = hid_init();
        if (status != 0) {
            return makeError("hidapi failed to initialise (hid_init)");
        }
        return {};
    }
};

} // namespace

HidApi& systemHid() {
    static Hidapi api;
    return api;
}

Result<HidSelector> parseHidSelector(const std::string& text) {
    HidSelector selector;
    if (text.starts_with('/')) {
        selector.path = text;
        return selector;
    }
    auto hex = [](std::string_view part, int base) -> std::optional<unsigned> {
        unsigned value = 0;
        auto [end, error] = std::from_chars(part.data(), part.data() + part.size(), value, base);
        if (error != std::errc() || end != part.data() + part.size() || part.empty()) {
            return std::nullopt;
        }
        return value;
    };
    std::vector<std::string_view> parts;
    std::string_view rest = text;
    for (std::size_t colon; (colon = rest.find(':')) != std::string_view::npos; rest = rest.substr(colon + 1)) {
        parts.push_back(rest.substr(0, colon));
    }
    parts.push_back(rest);
    const std::optional<unsigned> vid = parts.size() >= 2 ? hex(parts[0], 16) : std::nullopt;
    const std::optional<unsigned> pid = parts.size() >= 2 ? hex(parts[1], 16) : std::nullopt;
    const std::optional<unsigned> index = parts.size() == 3 ? hex(parts[2], 10) : std::optional<unsigned>(0);
    if (parts.size() > 3 || !vid || !pid || !index || *vid > 0xffff || *pid > 0xffff) {
        return makeError(fmt::format("'{}' names no HID device: give VID:PID in hexadecimal (28de:2000), "
                                     "VID:PID:N for the N-th such interface, or a device path (/dev/hidraw3)",
                                     text));
    }
    selector.vendorId = static_cast<std::uint16_t>(*vid);
    selector.productId = static_cast<std::uint16_t>(*pid);
    selector.index = static_cast<int>(*index);
    return selector;
}

Result<HidDeviceInfo> findHidDevice(HidApi& api, const HidSelector& selector) {
    VKFACE_ASSIGN(std::vector<HidDeviceInfo> devices,
                  api.enumerate(selector.vendorId.value_or(0), selector.productId.value_or(0)));
    if (!selector.path.empty()) {
        for (HidDeviceInfo& d : devices) {
            if (d.path == selector.path) {
                return std::move(d);
            }
        }
        return makeError(fmt::format("no HID device at {} (`vkface cameras --hid` lists HID devices)", selector.path));
    }
    if (selector.index < static_cast<int>(devices.size())) {
        return std::move(devices[static_cast<std::size_t>(selector.index)]);
    }
    return makeError(fmt::format("no HID device {:04x}:{:04x}{} is connected (found {} such; `vkface cameras "
                                 "--hid` lists HID devices)",
                                 *selector.vendorId, *selector.productId,
                                 selector.index > 0 ? fmt::format(" number {}", selector.index) : "", devices.size()));
}

class ScriptedHid::Handle final : public HidDevice {
public:
    Handle(ScriptedHid& owner, Device& device)
        : owner_(owner)
        , device_(device)
        , generation_(device.generation) {}

    Result<std::size_t> read(std::span<std::uint8_t> buffer, int timeoutMs) override {
        const std::int64_t deadline = monotonicNs() + static_cast<std::int64_t>(timeoutMs) * kNsPerMs;
        for (;;) {
            {
                std::lock_guard lock(owner_.mutex_);
                if (!device_.present || device_.generation != generation_) {
                    return makeError(fmt::format("HID device {} was disconnected", device_.info.path));
                }
                if (!device_.reports.empty()) {
                    std::vector<std::uint8_t> report = std::move(device_.reports.front());
                    device_.reports.pop_front();
                    const std::size_t n = std::min(report.size(), buffer.size());
                    std::copy_n(report.begin(), n, buffer.begin());
                    return n;
                }
            }
            if (monotonicNs() >= deadline) {
                return std::size_t{0};
            }
            sleepUntilNs(std::min(deadline, monotonicNs() + kNsPerMs));
        }
    }

private:
    ScriptedHid& owner_;
    Device& device_;
    std::uint64_t generation_;
};

ScriptedHid::Device* ScriptedHid::find(const std::string& path) {
    for (auto& d : devices_) {
        if (d->info.path == path) {
            return d.get();
        }
    }
    return nullptr;
}

void ScriptedHid::add(HidDeviceInfo info) {
    std::lock_guard lock(mutex_);
    auto d = std::make_unique<Device>();
    d->info = std::move(info);
    devices_.push_back(std::move(d));
}

void ScriptedHid::queueReport(const std::string& path, std::vector<std::uint8_t> report) {
    std::lock_guard lock(mutex_);
    Device* d = find(path);
    VKFACE_CHECK_MSG(d != nullptr, "queueReport: no scripted HID device at that path");
    d->reports.push_back(std::move(report));
}

void ScriptedHid::unplug(const std::string& path) {
    std::lock_guard lock(mutex_);
    Device* d = find(path);
    VKFACE_CHECK_MSG(d != nullptr, "unplug: no scripted HID device at that path");
    d->present = false;
    ++d->generation;
    d->reports.clear();
}

void ScriptedHid::replug(const std::string& path) {
    std::lock_guard lock(mutex_);
    Device* d = find(path);
    VKFACE_CHECK_MSG(d != nullptr, "replug: no scripted HID device at that path");
    d->present = true;
}

Result<std::vector<HidDeviceInfo>> ScriptedHid::enumerate(std::uint16_t vendorId, std::uint16_t productId) {
    std::lock_guard lock(mutex_);
    std::vector<HidDeviceInfo> found;
    for (const auto& d : devices_) {
        if (d->present && (vendorId == 0 || d->info.vendorId == vendorId) &&
            (productId == 0 || d->info.productId == productId)) {
            found.push_back(d->info);
        }
    }
    return found;
}

Result<std::unique_ptr<HidDevice>> ScriptedHid::open(const std::string& path) {
    std::lock_guard lock(mutex_);
    Device* d = find(path);
    if (d == nullptr || !d->present) {
        return makeError(fmt::format("cannot open HID device {}: no such device", path));
    }
    return std::unique_ptr<HidDevice>(std::make_unique<Handle>(*this, *d));
}

} // namespace vkface::capture
