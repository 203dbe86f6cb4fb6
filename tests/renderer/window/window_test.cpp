// The window: a swapchain on a real (virtual) display, resized and closed, with validation on. ctest runs
// this binary under xvfb-run, so it needs no display of its own.
#include "renderer/window.hpp"
#include "tests/renderer/renderer_fixture.hpp"
#include "tests/support/device_fixture.hpp"

#include <gtest/gtest.h>

namespace vkface::renderer {
namespace {

TEST(Window, ShowsResizesAndClosesCleanly) {
    const std::size_t messagesAtStart = vkface::testing::validationLog().size();
    {
        auto window = Window::open("vkface window test", 320, 240);
        ASSERT_TRUE(window) << window.error().message;
        DeviceOptions options = vkface::testing::testDeviceOptions();
        options.instanceExtensions = window->instanceExtensions();
        options.deviceExtensions = {VK_KHR_SWAPCHAIN_EXTENSION_NAME};
        auto device = DeviceContext::create(options);
        ASSERT_TRUE(device) << device.error().message;

        const AvatarMesh mesh = testing::randomMesh(24, 20, 3, 0.4f, 1);
        auto gpu = GpuAvatar::create(**device, mesh, identityRetarget(3));
        ASSERT_TRUE(gpu) << gpu.error().message;
        auto presenter = Presenter::create(**device, *window, *gpu);
        ASSERT_TRUE(presenter) << presenter.error().message;
        EXPECT_EQ(presenter->extent().width, 320u);
        EXPECT_EQ(presenter->extent().height, 240u);

        auto drawSome = [&](int frames) {
            for (int i = 0; i < frames; ++i) {
                window->pollEvents();
                const VkExtent2D e = presenter->extent();
                const std::vector<float> w = {0.1f * float(i), 0.5f, 1.0f - 0.1f * float(i)};
                auto r = presenter->drawFrame(frameSetup({}, mesh, e.width, e.height), w);
                ASSERT_TRUE(r) << r.error().message;
            }
        };
        drawSome(4);
        EXPECT_EQ(presenter->framesPresented(), 4u);

        // A resize is noticed and the swapchain follows the window's new size.
        window->setSize(400, 300);
        for (int i = 0; i < 50 && presenter->extent().width != 400; ++i) {
            drawSome(1);
        }
        drawSome(3);
        EXPECT_EQ(presenter->extent().width, 400u);
        EXPECT_EQ(presenter->extent().height, 300u);
        EXPECT_GE(presenter->swapchainsCreated(), 2u);
        EXPECT_GE(presenter->framesPresented(), 7u);

        window->requestClose();
        window->pollEvents();
        EXPECT_TRUE(window->shouldClose());
        // Closing order: presenter (swapchain, surface), the avatar's buffers, the device, then the window.
        *presenter = Presenter();
        *gpu = GpuAvatar();
        device->reset();
    }
    EXPECT_EQ(vkface::testing::validationLog().size(), messagesAtStart)
        << vkface::testing::validationLog().since(messagesAtStart);
}

} // namespace
} // namespace vkface::renderer
