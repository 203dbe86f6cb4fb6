#include "tools/lib/opencv_dnn.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/dnn.hpp>

namespace vkface::tools {

struct OpenCvNetwork::State {
    cv::dnn::Net net;
};

OpenCvNetwork::OpenCvNetwork()
    : state_(std::make_unique<State>()) {}
OpenCvNetwork::OpenCvNetwork(OpenCvNetwork&&) noexcept = default;
OpenCvNetwork& OpenCvNetwork::operator=(OpenCvNetwork&&) noexcept = default;
OpenCvNetwork::~OpenCvNetwork() = default;

Result<OpenCvNetwork> OpenCvNetwork::fromOnnx(std::span<const std::byte> model) {
    try {
        OpenCvNetwork n;
        n.state_->net = cv::dnn::readNetFromONNX(reinterpret_cast<const char*>(model.data()), model.size());
        n.state_->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
        n.state_->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
        return n;
    } catch (const cv::Exception& e) {
        return makeError(fmt::format("OpenCV DNN could not load the model: {}", e.what()));
    }
}

Result<std::map<std::string, HostTensor>> OpenCvNetwork::run(const std::map<std::string, HostTensor>& inputs,
                                                             const std::vector<std::string>& outputs) {
    try {
        for (const auto& [name, tensor] : inputs) {
            std::vector<int> sizes(tensor.dims.begin(), tensor.dims.end());
            cv::Mat blob(static_cast<int>(sizes.size()), sizes.data(), CV_32F);
            if (blob.total() != tensor.values.size()) {
                return makeError(fmt::format("input '{}' holds {} values for a shape of {}", name, tensor.values.size(),
                                             blob.total()));
            }
            std::copy(tensor.values.begin(), tensor.values.end(), blob.ptr<float>());
            state_->net.setInput(blob, name);
        }
        std::vector<cv::Mat> results;
        const std::vector<cv::String> names(outputs.begin(), outputs.end());
        state_->net.forward(results, names);
        if (results.size() != outputs.size()) {
            return makeError(fmt::format("OpenCV returned {} outputs for {} names", results.size(), outputs.size()));
        }
        std::map<std::string, HostTensor> out;
        for (std::size_t i = 0; i < outputs.size(); ++i) {
            const cv::Mat m = results[i].isContinuous() ? results[i] : results[i].clone();
            if (m.type() != CV_32F) {
                return makeError(fmt::format("OpenCV's output '{}' is not float32", outputs[i]));
            }
            HostTensor t;
            for (int d = 0; d < m.dims; ++d) {
                t.dims.push_back(m.size[d]);
            }
            t.values.assign(m.ptr<float>(), m.ptr<float>() + m.total());
            out[outputs[i]] = std::move(t);
        }
        return out;
    } catch (const cv::Exception& e) {
        return makeError(fmt::format("OpenCV DNN: {}", e.what()));
    }
}

std::string OpenCvNetwork::version() {
    return CV_VERSION;
}
int OpenCvNetwork::threads() {
    return cv::getNumThreads();
}
bool OpenCvNetwork::available() {
    return true;
}

} // namespace vkface::tools
