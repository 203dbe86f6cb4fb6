// A network run by OpenCV's DNN module on the CPU from the same ONNX file vkface runs: the baseline the
// benchmark compares against, and an independent check of vkface's outputs.
#pragma once

#include "core/result.hpp"

#include <cstddef>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace vkface::tools {

struct HostTensor {
    std::vector<std::int64_t> dims; // batch first
    std::vector<float> values;
};

class OpenCvNetwork {
public:
    static Result<OpenCvNetwork> fromOnnx(std::span<const std::byte> model);
    OpenCvNetwork(OpenCvNetwork&&) noexcept;
    OpenCvNetwork& operator=(OpenCvNetwork&&) noexcept;
    ~OpenCvNetwork();

    // Runs one forward pass on `inputs` and returns `outputs` by name.
    Result<std::map<std::string, HostTensor>> run(const std::map<std::string, HostTensor>& inputs,
                                                  const std::vector<std::string>& outputs);

    static std::string version();
    static int threads();
    // False in a build without OpenCV (the GPU bundle, tools/lib/without_opencv/): fromOnnx and run fail.
    static bool available();

private:
    OpenCvNetwork();
    struct State;
    std::unique_ptr<State> state_;
};

} // namespace vkface::tools
