#include "face/networks.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/opencv_reference.hpp"

namespace vkface::face {
namespace {

// The same ONNX model, run by the engine on the device and by OpenCV's DNN module on the CPU, gives the same
// outputs on random inputs: within 1e-4 with fp32 weights, 3e-3 with fp16 weights and 1e-2 with int8 weights
// (the rounding of the stored weights, engine/tensor.hpp), relative to each output's magnitude
// (tests/support/reference.hpp).
struct Case {
    NetworkKind kind;
    const char* config;
    Precision precision;
    std::uint32_t batch;
    bool rest = false; // the neutral network with the wearer's rest reference
};

class FaceNetworksMatchOpenCv : public testing::DeviceTest, public ::testing::WithParamInterface<Case> {};

TEST_P(FaceNetworksMatchOpenCv, OnRandomInputs) {
    const Case& c = GetParam();
    auto config = configByName(c.config);
    ASSERT_TRUE(config);
    config->rest = c.rest;
    auto g = buildNetwork(c.kind, *config, 7);
    ASSERT_TRUE(g) << g.error().message;
    testing::expectMatchesOpenCv(device(), *g, c.batch, precisionInfo(c.precision).relTolerance, 3, c.precision);
}

std::string caseName(const ::testing::TestParamInfo<Case>& p) {
    return std::string(kindName(p.param.kind)) + "_" + p.param.config + "_" + precisionInfo(p.param.precision).name +
           "_batch" + std::to_string(p.param.batch) + (p.param.rest ? "_rest" : "");
}

INSTANTIATE_TEST_SUITE_P(Small, FaceNetworksMatchOpenCv,
                         ::testing::Values(Case{NetworkKind::MouthExpression, "small", Precision::Fp32, 1},
                                           Case{NetworkKind::MouthExpression, "small", Precision::Fp32, 3},
                                           Case{NetworkKind::Neutral, "small", Precision::Fp32, 2},
                                           Case{NetworkKind::EyeExpression, "small", Precision::Fp32, 1},
                                           Case{NetworkKind::MouthExpression, "small", Precision::Fp16, 1},
                                           Case{NetworkKind::Neutral, "small", Precision::Fp16, 1},
                                           Case{NetworkKind::EyeExpression, "small", Precision::Fp16, 2},
                                           Case{NetworkKind::MouthExpression, "small", Precision::Int8, 1},
                                           Case{NetworkKind::Neutral, "small", Precision::Int8, 2},
                                           Case{NetworkKind::EyeExpression, "small", Precision::Int8, 1},
                                           Case{NetworkKind::Neutral, "small", Precision::Fp32, 3, true},
                                           Case{NetworkKind::Neutral, "shipped", Precision::Fp32, 1, true},
                                           Case{NetworkKind::Neutral, "small", Precision::Int8, 1, true}),
                         caseName);

// The paper configuration: 32 filters, FC 1000 -> 1000 (the first layer's fp32 weights exceed one binding).
INSTANTIATE_TEST_SUITE_P(Paper, FaceNetworksMatchOpenCv,
                         ::testing::Values(Case{NetworkKind::MouthExpression, "paper", Precision::Fp32, 1},
                                           Case{NetworkKind::Neutral, "paper", Precision::Fp32, 1},
                                           Case{NetworkKind::EyeExpression, "paper", Precision::Fp32, 1},
                                           Case{NetworkKind::MouthExpression, "paper", Precision::Fp16, 1},
                                           Case{NetworkKind::Neutral, "paper", Precision::Fp16, 1},
                                           Case{NetworkKind::EyeExpression, "paper", Precision::Fp16, 1}),
                         caseName);

} // namespace
} // namespace vkface::face
