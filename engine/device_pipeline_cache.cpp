// The on-disk pipeline cache of a DeviceContext: one file per device and driver build, checked before the
// driver sees it, and replaced atomically when the context closes.
#include "core/files.hpp"
#include "engine/device.hpp"

#include <cstring>
#include <fmt/format.h>
#include <fstream>

namespace vkface {

std::string DeviceContext::cacheKey() const {
    std::string uuid;
    for (std::uint8_t byte : pipelineCacheUuid_) {
        uuid += fmt::format("{:02x}", byte);
    }
    return fmt::format("{:04x}-{:04x}-{}", vendorId_, deviceId_, uuid);
}

Result<void> DeviceContext::createPipelineCache() {
    std::vector<char> data;
    if (cacheDir_ != "none") {
        pipelineCachePath_ = cacheDir_ / ("pipelines-" + cacheKey() + cacheFileTag_ + ".bin");
        std::error_code ec;
        const auto size = std::filesystem::file_size(pipelineCachePath_, ec);
        std::ifstream in(pipelineCachePath_, std::ios::binary);
        if (!ec && in) {
            data.resize(size);
            in.read(data.data(), static_cast<std::streamsize>(size));
            data.resize(static_cast<std::size_t>(in.gcount()));
        }
        // A cache from another driver build, or a torn file, is ignored rather than handed to the driver.
        VkPipelineCacheHeaderVersionOne header{};
        bool valid = data.size() >= sizeof(header);
        if (valid) {
            std::memcpy(&header, data.data(), sizeof(header));
            valid = header.headerSize >= sizeof(header) && header.headerSize <= data.size() &&
                    header.headerVersion == VK_PIPELINE_CACHE_HEADER_VERSION_ONE && header.vendorID == vendorId_ &&
                    header.deviceID == deviceId_ &&
                    std::memcmp(header.pipelineCacheUUID, pipelineCacheUuid_, VK_UUID_SIZE) == 0;
        }
        if (!valid) {
            data.clear();
        }
    }
    VkPipelineCacheCreateInfo info{VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO};
    info.initialDataSize = data.size();
    info.pInitialData = data.empty() ? nullptr : data.data();
    VkPipelineCache cache = VK_NULL_HANDLE;
    VK_TRY(vkCreatePipelineCache(deviceHandle_, &info, nullptr, &cache), "creating the pipeline cache");
    pipelineCache_ = UniquePipelineCache(deviceHandle_, cache);
    setName(cache, VK_OBJECT_TYPE_PIPELINE_CACHE, "vkface pipeline cache");
    return {};
}

Result<void> DeviceContext::savePipelineCache() {
    if (pipelineCachePath_.empty() || !pipelineCache_) {
        return {};
    }
    std::size_t size = 0;
    VK_TRY(vkGetPipelineCacheData(deviceHandle_, pipelineCache_.get(), &size, nullptr), "reading the pipeline cache");
    std::vector<char> data(size);
    VK_TRY(vkGetPipelineCacheData(deviceHandle_, pipelineCache_.get(), &size, data.data()),
           "reading the pipeline cache");
    std::error_code ec;
    std::filesystem::create_directories(cacheDir_, ec);
    if (ec) {
        return makeError(fmt::format("could not create the cache folder {}: {}", cacheDir_.string(), ec.message()));
    }
    // Written beside the old file and renamed over it, so a full disk or a crash never leaves a torn cache.
    if (Result<void> written = replaceFile(pipelineCachePath_, std::as_bytes(std::span(data.data(), size))); !written) {
        return makeError(fmt::format("saving the pipeline cache: {}", written.error().message));
    }
    return {};
}

} // namespace vkface
