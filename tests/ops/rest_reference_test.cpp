#include "engine/ops/rest_reference.hpp"
#include "engine/recorded_commands.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"
#include "tests/support/reference.hpp"

#include <cmath>
#include <limits>

namespace vkface {
namespace {

// The rule of face/rest_reference.hpp in double precision, for one scale: what the network reads (start), then
// the running reference after the move.
struct Expected {
    testing::Reference input, reference;
};

Expected restReference(std::span<const float> frame, std::span<const float> before, float logit,
                       const ops::RestReferenceControls& c) {
    Expected e;
    const bool neutral = logit < -c.threshold;
    for (std::size_t i = 0; i < frame.size(); ++i) {
        const double in = c.restart ? double(frame[i]) : double(before[i]);
        e.input.value.push_back(in);
        e.input.magnitude.push_back(std::abs(in));
        const double step = neutral ? double(c.rate) * (double(frame[i]) - in) : 0.0;
        e.reference.value.push_back(in + step);
        e.reference.magnitude.push_back(std::abs(in) + std::abs(step));
    }
    return e;
}

// One scale's tensors: batches of which one item is used, so that the views start past their buffers' first
// elements.
struct Scale {
    Tensor frames, references, inputs;
    TensorView frame, reference, input;
    ops::RestReferenceViews views() const { return {.frame = frame, .reference = reference, .input = input}; }
};

Scale makeScale(DeviceContext& device, Shape item, std::uint32_t seed) {
    Scale s;
    const Shape frames{3, item.c, item.h, item.w}, references{2, item.c, item.h, item.w},
        inputs{4, item.c, item.h, item.w};
    s.frames = testing::makeTensor(device, frames, testing::randomUniform(frames.elements(), -2.0f, 2.0f, seed));
    s.references = testing::makePoisoned(device, references);
    s.inputs = testing::makePoisoned(device, inputs);
    s.frame = s.frames.view().items(1, 1);
    s.reference = s.references.view().items(1, 1);
    s.input = s.inputs.view().items(2, 1);
    return s;
}

std::vector<float> itemOf(const std::vector<float>& all, const TensorView& v) {
    return std::vector<float>(all.begin() + v.offset, all.begin() + v.offset + v.shape.perItem());
}

class RestReferenceTest : public testing::DeviceTest {};

// Both modes recorded once, for two scales at odd shapes and offsets, run with restart on and off and logits
// below, at and above the threshold: the controls change between submissions without re-recording.
TEST_F(RestReferenceTest, StartAndMoveMatchTheRuleWithControlsSetBetweenRuns) {
    Scale large = makeScale(device(), {1, 3, 23, 37}, 501), small = makeScale(device(), {1, 3, 13, 17}, 502);
    auto logits = testing::makePoisoned(device(), {5, 1, 1, 1});
    const TensorView logit = logits.view().items(3, 1);

    auto op = ops::RestReference::create(device(), "rest test");
    ASSERT_TRUE(op) << op.error().message;
    auto commands = RecordedCommands::create(device(), "rest test");
    ASSERT_TRUE(commands) << commands.error().message;
    ASSERT_TRUE(commands->record(0, [&](Recorder& r) -> Result<void> {
        op->recordStart(r, large.views());
        op->recordStart(r, small.views());
        r.computeBarrier();
        op->recordMove(r, logit, large.views());
        op->recordMove(r, logit, small.views());
        return {};
    }));

    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::uint32_t seed = 600;
    int runs = 0;
    for (const float threshold : {0.0f, 1.75f, -0.5f}) {
        for (const bool restart : {true, false}) {
            // Below the threshold (neutral), exactly at it and above it (not neutral: the test is strict).
            for (const float z : {-threshold - 0.25f, -threshold, -threshold + 3.0f}) {
                const ops::RestReferenceControls controls{
                    .rate = 0.0625f + 0.1f * float(runs % 3), .threshold = threshold, .restart = restart};
                ++runs;
                ASSERT_TRUE(op->setControls(controls));
                std::vector<float> z5(5, nan);
                z5[3] = z;
                ASSERT_TRUE(logits.upload(z5));
                SCOPED_TRACE(::testing::Message() << "threshold " << threshold << ", restart " << restart << ", logit "
                                                  << z << ", rate " << controls.rate);
                std::vector<std::vector<float>> before;
                for (Scale* s : {&large, &small}) {
                    // A restart reads no reference: NaN there would show if it did.
                    const std::uint64_t n = s->references.shape().elements();
                    before.push_back(restart ? std::vector<float>(n, nan)
                                             : testing::randomUniform(n, -2.0f, 2.0f, ++seed));
                    ASSERT_TRUE(s->references.upload(before.back()));
                    ASSERT_TRUE(s->inputs.poison());
                }
                ASSERT_TRUE(commands->submitAndWait(0));
                for (std::size_t k = 0; k < 2; ++k) {
                    const Scale& s = k == 0 ? large : small;
                    const auto frames = testing::download(s.frames), references = testing::download(s.references),
                               inputs = testing::download(s.inputs);
                    const Expected e =
                        restReference(itemOf(frames, s.frame), itemOf(before[k], s.reference), z, controls);
                    EXPECT_MATCHES_REFERENCE(itemOf(inputs, s.input), e.input, 1e-6);
                    EXPECT_MATCHES_REFERENCE(itemOf(references, s.reference), e.reference, 1e-6);
                    // The other items are left as they were (poisoned inputs, NaN or random references).
                    for (std::size_t i = 0; i < references.size(); ++i) {
                        if (i < s.reference.offset || i >= s.reference.offset + s.reference.shape.perItem()) {
                            ASSERT_TRUE(references[i] == before[k][i] || (std::isnan(references[i]) && restart))
                                << "reference element " << i;
                        }
                    }
                    for (std::size_t i = 0; i < inputs.size(); ++i) {
                        if (i < s.input.offset || i >= s.input.offset + s.input.shape.perItem()) {
                            ASSERT_TRUE(std::isnan(inputs[i])) << "input element " << i;
                        }
                    }
                }
            }
        }
    }
}

TEST_F(RestReferenceTest, ControlsOutOfRangeAreRejected) {
    auto op = ops::RestReference::create(device(), "rest test");
    ASSERT_TRUE(op) << op.error().message;
    auto bad = op->setControls({.rate = 1.5f});
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().message.find("rate must be a number in [0, 1] (got 1.5)"), std::string::npos)
        << bad.error().message;
    EXPECT_FALSE(op->setControls({.rate = -0.1f}));
    EXPECT_FALSE(op->setControls({.rate = std::nanf("")}));
    EXPECT_FALSE(op->setControls({.threshold = INFINITY}));
    EXPECT_EQ(op->controls().rate, 0.02f); // the defaults stay
    EXPECT_TRUE(op->setControls({.rate = 1.0f, .threshold = -1e9f, .restart = false}));
    EXPECT_FALSE(op->controls().restart);
}

} // namespace
} // namespace vkface
