// The op-test harness. A forward op's test is a list of cases, each a name and the op's configuration, and one
// function that runs a case at a precision on the device and computes its double-precision CPU reference (an
// OpOutcome). The harness makes one test per case and precision the op supports, named <case>_<precision>
// (<case> where the op has one precision), and compares what the device wrote with the reference within the
// precision's tolerance, or the op's own where its result does not depend on the weights' storage:
//
//   using MaxPool2dTest = testing::OpTest<MaxPool2dConfig>;
//   TEST_P(MaxPool2dTest, MatchesReference) { expectMatches(runMaxPool(device(), config(), precision())); }
//   VKFACE_OP_CASES(MaxPool2dTest, cases(), Precision::Fp32);
//
// Below it, small helpers for any op test: tensors from host data, poisoned outputs, one recorded submission.
// They abort the test on an engine error, which in a test is a failure to set up, not the behaviour tested.
#pragma once

#include "engine/recorder.hpp"
#include "engine/tensor.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/reference.hpp"

#include <functional>
#include <initializer_list>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <vector>

namespace vkface::testing {

template <class Config>
struct OpCase {
    std::string name;
    Config config;
    Precision precision = Precision::Fp32; // set by the harness
    std::string label;                     // the test's name, set by the harness
};

// What one run of a case gave: the device's output (poisoned before the run) and the CPU reference's.
struct OpOutcome {
    std::vector<float> output;
    Reference reference;
    std::optional<double> tolerance; // the op's own (max pooling: exact); else the precision's relTolerance
};

// An outcome that fails the test: for a case whose op could not be made (`why` says so).
OpOutcome failedSetup(const std::string& why);

// Every case at every precision, in that order.
template <class Config>
std::vector<OpCase<Config>> overPrecisions(const std::vector<OpCase<Config>>& cases,
                                           std::initializer_list<Precision> precisions) {
    std::vector<OpCase<Config>> all;
    for (const OpCase<Config>& c : cases) {
        for (const Precision p : precisions) {
            OpCase<Config> at = c;
            at.precision = p;
            at.label = precisions.size() > 1 ? c.name + "_" + precisionInfo(p).name : c.name;
            all.push_back(std::move(at));
        }
    }
    return all;
}

// gtest prints a case as its name (in --gtest_list_tests and failures), not as its bytes.
template <class Config>
void PrintTo(const OpCase<Config>& c, std::ostream* os) {
    *os << c.label;
}

struct OpCaseName {
    template <class Config>
    std::string operator()(const ::testing::TestParamInfo<OpCase<Config>>& info) const {
        return info.param.label;
    }
};

// Compares an outcome within its tolerance (see OpOutcome), naming the precision on failure.
void expectOutcome(const OpOutcome& outcome, Precision precision);

template <class Config>
class OpTest : public DeviceTest, public ::testing::WithParamInterface<OpCase<Config>> {
protected:
    const Config& config() const { return this->GetParam().config; }
    Precision precision() const { return this->GetParam().precision; }
    const std::string& caseName() const { return this->GetParam().name; }
    void expectMatches(const OpOutcome& outcome) const { expectOutcome(outcome, precision()); }
};

} // namespace vkface::testing

// The cases of Fixture (an OpTest) at each precision listed.
#define VKFACE_OP_CASES(Fixture, cases, ...)                                                                           \
    INSTANTIATE_TEST_SUITE_P(Cases, Fixture,                                                                           \
                             ::testing::ValuesIn(::vkface::testing::overPrecisions(cases, {__VA_ARGS__})),             \
                             ::vkface::testing::OpCaseName{})

namespace vkface::testing {

Tensor makeTensor(DeviceContext& device, Shape shape, std::span<const float> values);
// A tensor whose every element is NaN, so an element the kernel does not write fails the comparison.
Tensor makePoisoned(DeviceContext& device, Shape shape);
std::vector<float> download(const Tensor& tensor);
// Records with `record` into one command buffer and runs it; false (with the error printed) on failure.
bool runRecorded(DeviceContext& device, const std::function<void(Recorder&)>& record);

// An op's input, as host values.
struct OpInput {
    Shape shape;
    std::vector<float> values;
};
using OpRecording =
    std::function<void(Recorder& recorder, std::span<const TensorView> inputs, std::span<const TensorView> outputs)>;
// Uploads the inputs, makes poisoned outputs of the given shapes, records `record` with their views in one
// submission and returns every output's values (empty where the run failed, which fails the test).
std::vector<std::vector<float>> runOp(DeviceContext& device, std::span<const OpInput> inputs,
                                      std::span<const Shape> outputs, const OpRecording& record);

} // namespace vkface::testing
