// OpenCvNetwork in a build without OpenCV (the GPU bundle, cmake/Bundle.cmake): the bench checks its outputs
// against the CPU reference instead (tools/lib/reference_check.hpp) and reports that no peer was timed.
#include "tools/lib/opencv_dnn.hpp"

namespace vkface::tools {

namespace {

Error absent() {
    return makeError(
        "OpenCV DNN is not in this build (the GPU bundle leaves OpenCV out); the outputs are checked against "
        "the CPU reference instead");
}

} // namespace

struct OpenCvNetwork::State {};

OpenCvNetwork::OpenCvNetwork()
    : state_(std::make_unique<State>()) {}
OpenCvNetwork::OpenCvNetwork(OpenCvNetwork&&) noexcept = default;
OpenCvNetwork& OpenCvNetwork::operator=(OpenCvNetwork&&) noexcept = default;
OpenCvNetwork::~OpenCvNetwork() = default;

Result<OpenCvNetwork> OpenCvNetwork::fromOnnx(std::span<const std::byte>) {
    return absent();
}

Result<std::map<std::string, HostTensor>> OpenCvNetwork::run(const std::map<std::string, HostTensor>&,
                                                             const std::vector<std::string>&) {
    return absent();
}

std::string OpenCvNetwork::version() {
    return "none";
}
int OpenCvNetwork::threads() {
    return 0;
}
bool OpenCvNetwork::available() {
    return false;
}

} // namespace vkface::tools
