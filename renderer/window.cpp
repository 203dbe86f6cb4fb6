#include "renderer/window.hpp"

#include <fmt/format.h>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <limits>

namespace vkface::renderer {

namespace {

constexpr std::size_t kFramesInFlight = 2;

std::string& lastGlfwError() {
    static std::string message;
    return message;
}

void onGlfwError(int, const char* description) {
    lastGlfwError() = description ? description : "(no description)";
}

int& glfwUsers() {
    static int users = 0;
    return users;
}

using UniqueSwapchain = Unique<VkSwapchainKHR, vkDestroySwapchainKHR>;

// The window's surface belongs to the instance, not the device, so it has an owner of its own.
class UniqueSurface {
public:
    UniqueSurface() = default;
    UniqueSurface(VkInstance instance, VkSurfaceKHR surface)
        : instance_(instance)
        , surface_(surface) {}
    UniqueSurface(UniqueSurface&& o) noexcept
        : instance_(o.instance_)
        , surface_(std::exchange(o.surface_, VK_NULL_HANDLE)) {}
    UniqueSurface& operator=(UniqueSurface&& o) noexcept {
        if (this != &o) {
            reset();
            instance_ = o.instance_;
            surface_ = std::exchange(o.surface_, VK_NULL_HANDLE);
        }
        return *this;
    }
    ~UniqueSurface() { reset(); }
    VkSurfaceKHR get() const { return surface_; }

private:
    void reset() {
        if (surface_ != VK_NULL_HANDLE) {
            vkDestroySurfaceKHR(instance_, surface_, nullptr);
            surface_ = VK_NULL_HANDLE;
        }
    }
    VkInstance instance_ = VK_NULL_HANDLE;
    VkSurfaceKHR surface_ = VK_NULL_HANDLE;
};

struct Frame {
    VkCommandBuffer cmd = VK_NULL_HANDLE; // freed with the pool
    UniqueFence done;
    UniqueSemaphore acquired;
    FrameUniformBuffer uniforms;
    HostWeights weights;
    DescriptorArena arena;
};

} // namespace

Result<Window> Window::open(const std::string& title, std::uint32_t width, std::uint32_t height) {
    glfwSetErrorCallback(&onGlfwError);
    if (glfwUsers() == 0 && glfwInit() != GLFW_TRUE) {
        return makeError(fmt::format("cannot open a window: {} (is a display server running? set DISPLAY, or run "
                                     "under xvfb-run for a virtual one)",
                                     lastGlfwError()));
    }
    ++glfwUsers();
    Window out;
    out.resized_ = std::make_unique<bool>(false); // from here on, out's destructor ends GLFW if it is the last
    if (glfwVulkanSupported() != GLFW_TRUE) {
        return makeError(fmt::format("cannot open a Vulkan window: GLFW finds no Vulkan loader ({}); install "
                                     "libvulkan1",
                                     lastGlfwError()));
    }
    glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
    glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
    out.window_ = glfwCreateWindow(static_cast<int>(width), static_cast<int>(height), title.c_str(), nullptr, nullptr);
    if (!out.window_) {
        return makeError(fmt::format("cannot create a {}×{} window: {}", width, height, lastGlfwError()));
    }
    glfwSetWindowUserPointer(out.window_, out.resized_.get());
    glfwSetFramebufferSizeCallback(
        out.window_, [](GLFWwindow* w, int, int) { *static_cast<bool*>(glfwGetWindowUserPointer(w)) = true; });
    return out;
}

Window::Window(Window&& other) noexcept
    : window_(std::exchange(other.window_, nullptr))
    , resized_(std::move(other.resized_)) {}

Window& Window::operator=(Window&& other) noexcept {
    if (this != &other) {
        this->~Window();
        window_ = std::exchange(other.window_, nullptr);
        resized_ = std::move(other.resized_);
    }
    return *this;
}

Window::~Window() {
    if (window_) {
        glfwDestroyWindow(window_);
        window_ = nullptr;
    }
    // Every Window that open() counted (it owns resized_ from then on) gives its count back; the last ends GLFW.
    if (resized_) {
        resized_.reset();
        if (--glfwUsers() == 0) {
            glfwTerminate();
        }
    }
}

std::vector<std::string> Window::instanceExtensions() const {
    std::uint32_t count = 0;
    const char** names = glfwGetRequiredInstanceExtensions(&count);
    return std::vector<std::string>(names, names + count);
}

bool Window::shouldClose() const {
    return glfwWindowShouldClose(window_) == GLFW_TRUE;
}
void Window::requestClose() {
    glfwSetWindowShouldClose(window_, GLFW_TRUE);
}
void Window::pollEvents() {
    glfwPollEvents();
}
void Window::waitEvents(double seconds) {
    glfwWaitEventsTimeout(seconds);
}
void Window::setSize(std::uint32_t width, std::uint32_t height) {
    glfwSetWindowSize(window_, static_cast<int>(width), static_cast<int>(height));
}

VkExtent2D Window::framebufferSize() const {
    int w = 0, h = 0;
    glfwGetFramebufferSize(window_, &w, &h);
    return {static_cast<std::uint32_t>(std::max(w, 0)), static_cast<std::uint32_t>(std::max(h, 0))};
}

bool Window::takeResized() {
    return std::exchange(*resized_, false);
}

struct Presenter::State {
    DeviceContext* device = nullptr;
    Window* window = nullptr;
    const GpuAvatar* avatar = nullptr;
    VkSurfaceFormatKHR format{};
    VkFormat depthFormat = VK_FORMAT_UNDEFINED;
    VkExtent2D extent{0, 0};
    std::uint64_t frameIndex = 0;
    std::uint64_t presented = 0;
    std::uint32_t created = 0;
    bool stale = false;

    // Destroyed in reverse: the frames, then the swapchain's images, the swapchain, the surface.
    UniqueSurface surface;
    MeshPipeline pipeline;
    UniqueSwapchain swapchain;
    std::vector<VkImage> images;
    std::vector<UniqueImageView> views;
    DeviceImage depth;
    std::vector<UniqueFramebuffer> framebuffers;
    std::vector<UniqueSemaphore> rendered; // one per swapchain image: presentation waits on it
    UniqueCommandPool pool;
    std::array<Frame, kFramesInFlight> frames;

    ~State() {
        if (device) {
            vkDeviceWaitIdle(device->device());
        }
    }

    Result<void> createSwapchain();
    Result<bool> acquire(Frame& frame, std::uint32_t& image);
    Result<void> submitAndPresent(Frame& frame, std::uint32_t image, const FrameSetup& setup, WeightSource source);
    // With host weights, `device` is unused.
    Result<void> draw(const FrameSetup& setup, std::span<const float> host, WeightSource device);
};

Result<void> Presenter::State::draw(const FrameSetup& setup, std::span<const float> host, WeightSource source) {
    Frame& frame = frames[frameIndex % kFramesInFlight];
    std::uint32_t image = 0;
    VKFACE_ASSIGN(bool ready, acquire(frame, image));
    if (!ready) {
        return {};
    }
    if (source.buffer == VK_NULL_HANDLE) {
        // The frame's fence has signalled, so nothing reads its weights any more.
        frame.weights.set(host);
        source = frame.weights.source();
    }
    return submitAndPresent(frame, image, setup, source);
}

Result<void> Presenter::State::createSwapchain() {
    const VkDevice vk = device->device();
    VK_TRY(vkDeviceWaitIdle(vk), "waiting for the device before resizing the window's swapchain");
    VkSurfaceCapabilitiesKHR caps;
    VK_TRY(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(device->physicalDevice(), surface.get(), &caps),
           "reading the window surface's capabilities");
    const VkExtent2D size = window->framebufferSize();
    extent = caps.currentExtent.width != std::numeric_limits<std::uint32_t>::max()
                 ? caps.currentExtent
                 : VkExtent2D{std::clamp(size.width, caps.minImageExtent.width, caps.maxImageExtent.width),
                              std::clamp(size.height, caps.minImageExtent.height, caps.maxImageExtent.height)};
    if (extent.width == 0 || extent.height == 0) {
        return {};
    }
    std::uint32_t count = caps.minImageCount + 1;
    if (caps.maxImageCount > 0) {
        count = std::min(count, caps.maxImageCount);
    }
    VkCompositeAlphaFlagBitsKHR alpha = VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR;
    for (VkCompositeAlphaFlagBitsKHR a :
         {VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR, VK_COMPOSITE_ALPHA_INHERIT_BIT_KHR,
          VK_COMPOSITE_ALPHA_PRE_MULTIPLIED_BIT_KHR, VK_COMPOSITE_ALPHA_POST_MULTIPLIED_BIT_KHR}) {
        if (caps.supportedCompositeAlpha & a) {
            alpha = a;
            break;
        }
    }
    VkSwapchainCreateInfoKHR info{VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR};
    info.surface = surface.get();
    info.minImageCount = count;
    info.imageFormat = format.format;
    info.imageColorSpace = format.colorSpace;
    info.imageExtent = extent;
    info.imageArrayLayers = 1;
    info.imageUsage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT;
    info.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
    info.preTransform = caps.currentTransform;
    info.compositeAlpha = alpha;
    info.presentMode = VK_PRESENT_MODE_FIFO_KHR; // every device has it; it paces the loop at the display's rate
    info.clipped = VK_TRUE;
    info.oldSwapchain = swapchain.get();
    VkSwapchainKHR handle = VK_NULL_HANDLE;
    VK_TRY(vkCreateSwapchainKHR(vk, &info, nullptr, &handle),
           fmt::format("creating the window's {}×{} swapchain", extent.width, extent.height));
    framebuffers.clear();
    views.clear();
    rendered.clear();
    swapchain = UniqueSwapchain(vk, handle);
    ++created;

    std::uint32_t imageCount = 0;
    VK_TRY(vkGetSwapchainImagesKHR(vk, handle, &imageCount, nullptr), "listing the swapchain's images");
    images.resize(imageCount);
    VK_TRY(vkGetSwapchainImagesKHR(vk, handle, &imageCount, images.data()), "listing the swapchain's images");
    VKFACE_ASSIGN(depth, DeviceImage::create(*device, extent, depthFormat, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
                                             VK_IMAGE_ASPECT_DEPTH_BIT, "window depth"));
    for (VkImage image : images) {
        VkImageViewCreateInfo viewInfo{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
        viewInfo.image = image;
        viewInfo.viewType = VK_IMAGE_VIEW_TYPE_2D;
        viewInfo.format = format.format;
        viewInfo.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
        VkImageView view = VK_NULL_HANDLE;
        VK_TRY(vkCreateImageView(vk, &viewInfo, nullptr, &view), "creating a view of a swapchain image");
        views.emplace_back(vk, view);
        const VkImageView attachments[] = {view, depth.view()};
        VkFramebufferCreateInfo fbInfo{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
        fbInfo.renderPass = pipeline.renderPass();
        fbInfo.attachmentCount = 2;
        fbInfo.pAttachments = attachments;
        fbInfo.width = extent.width;
        fbInfo.height = extent.height;
        fbInfo.layers = 1;
        VkFramebuffer framebuffer = VK_NULL_HANDLE;
        VK_TRY(vkCreateFramebuffer(vk, &fbInfo, nullptr, &framebuffer), "creating a window framebuffer");
        framebuffers.emplace_back(vk, framebuffer);
        VkSemaphoreCreateInfo semInfo{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
        VkSemaphore semaphore = VK_NULL_HANDLE;
        VK_TRY(vkCreateSemaphore(vk, &semInfo, nullptr, &semaphore), "creating a semaphore");
        rendered.emplace_back(vk, semaphore);
    }
    stale = false;
    return {};
}

// Waits for the frame's previous use, recreates the swapchain if it is stale, and acquires an image. False
// when there is nothing to draw into (a minimised window, or a swapchain that just went out of date).
Result<bool> Presenter::State::acquire(Frame& frame, std::uint32_t& image) {
    const VkFence done = frame.done.get();
    VKFACE_TRY(device->waitFence(done, "the previous window frame"));
    if (window->takeResized()) {
        stale = true;
    }
    const VkExtent2D size = window->framebufferSize();
    if (size.width == 0 || size.height == 0) {
        return false;
    }
    if (stale || !swapchain) {
        VKFACE_TRY(createSwapchain());
        if (!swapchain || extent.width == 0) {
            return false;
        }
    }
    const VkResult r =
        vkAcquireNextImageKHR(device->device(), swapchain.get(), std::numeric_limits<std::uint64_t>::max(),
                              frame.acquired.get(), VK_NULL_HANDLE, &image);
    if (r == VK_ERROR_OUT_OF_DATE_KHR) {
        stale = true;
        return false;
    }
    if (r == VK_SUBOPTIMAL_KHR) {
        stale = true;
    } else if (r != VK_SUCCESS) {
        return vkError(r, "acquiring a swapchain image");
    }
    return true;
}

Result<void> Presenter::State::submitAndPresent(Frame& frame, std::uint32_t image, const FrameSetup& setup,
                                                WeightSource source) {
    frame.uniforms.write(setup.uniforms);
    frame.arena.reset();
    VK_TRY(vkResetCommandBuffer(frame.cmd, 0), "resetting a window command buffer");
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    VK_TRY(vkBeginCommandBuffer(frame.cmd, &begin), "beginning a window command buffer");
    Recorder recorder(*device, frame.cmd, frame.arena);
    avatar->record(recorder, source);
    VKFACE_TRY(recorder.finish());
    pipeline.recordDraw(frame.cmd, framebuffers[image].get(), extent, setup.clearColor, *avatar, frame.uniforms.set());
    VK_TRY(vkEndCommandBuffer(frame.cmd), "recording a window frame");

    const VkFence done = frame.done.get();
    VK_TRY(vkResetFences(device->device(), 1, &done), "resetting a window frame's fence");
    const VkSemaphore wait = frame.acquired.get();
    const VkSemaphore signal = rendered[image].get();
    const VkPipelineStageFlags waitStage = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
    VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    submit.waitSemaphoreCount = 1;
    submit.pWaitSemaphores = &wait;
    submit.pWaitDstStageMask = &waitStage;
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &frame.cmd;
    submit.signalSemaphoreCount = 1;
    submit.pSignalSemaphores = &signal;
    VKFACE_TRY(device->queueSubmit(submit, done, "a window frame"));

    const VkSwapchainKHR chain = swapchain.get();
    VkPresentInfoKHR present{VK_STRUCTURE_TYPE_PRESENT_INFO_KHR};
    present.waitSemaphoreCount = 1;
    present.pWaitSemaphores = &signal;
    present.swapchainCount = 1;
    present.pSwapchains = &chain;
    present.pImageIndices = &image;
    const VkResult r = device->queuePresent(present);
    if (r == VK_ERROR_OUT_OF_DATE_KHR || r == VK_SUBOPTIMAL_KHR) {
        stale = true;
    } else if (r != VK_SUCCESS) {
        return vkError(r, "presenting a window frame");
    }
    ++presented;
    ++frameIndex;
    return {};
}

Presenter::Presenter() = default;
Presenter::Presenter(Presenter&&) noexcept = default;
Presenter& Presenter::operator=(Presenter&&) noexcept = default;
Presenter::~Presenter() = default;

Result<Presenter> Presenter::create(DeviceContext& device, Window& window, const GpuAvatar& avatar) {
    Presenter out;
    out.state_ = std::make_unique<State>();
    State& s = *out.state_;
    s.device = &device;
    s.window = &window;
    s.avatar = &avatar;
    const VkDevice vk = device.device();

    VkSurfaceKHR surface = VK_NULL_HANDLE;
    VK_TRY(glfwCreateWindowSurface(device.instance(), window.handle(), nullptr, &surface),
           "creating the window's Vulkan surface (was the device created with the window's instance extensions?)");
    s.surface = UniqueSurface(device.instance(), surface);
    VkBool32 supported = VK_FALSE;
    VK_TRY(vkGetPhysicalDeviceSurfaceSupportKHR(device.physicalDevice(), device.queueFamily(), surface, &supported),
           "asking whether the device can present to the window");
    if (!supported) {
        return makeError(fmt::format("the device '{}' cannot present to this window from its queue; pick another "
                                     "device with --device",
                                     device.info().name),
                         VK_ERROR_FEATURE_NOT_PRESENT);
    }
    std::uint32_t formatCount = 0;
    VK_TRY(vkGetPhysicalDeviceSurfaceFormatsKHR(device.physicalDevice(), surface, &formatCount, nullptr),
           "listing the window surface's formats");
    std::vector<VkSurfaceFormatKHR> formats(formatCount);
    VK_TRY(vkGetPhysicalDeviceSurfaceFormatsKHR(device.physicalDevice(), surface, &formatCount, formats.data()),
           "listing the window surface's formats");
    if (formats.empty()) {
        return makeError("the window surface offers no image formats", VK_ERROR_FORMAT_NOT_SUPPORTED);
    }
    s.format = formats[0];
    for (const VkSurfaceFormatKHR& f : formats) {
        if ((f.format == VK_FORMAT_B8G8R8A8_SRGB || f.format == VK_FORMAT_R8G8B8A8_SRGB) &&
            f.colorSpace == VK_COLOR_SPACE_SRGB_NONLINEAR_KHR) {
            s.format = f;
            break;
        }
    }
    VKFACE_ASSIGN(s.depthFormat, chooseDepthFormat(device));
    VKFACE_ASSIGN(s.pipeline, MeshPipeline::create(
                                  device, {s.format.format, s.depthFormat, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR}, "window"));

    VkCommandPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    poolInfo.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    poolInfo.queueFamilyIndex = device.queueFamily();
    VkCommandPool pool = VK_NULL_HANDLE;
    VK_TRY(vkCreateCommandPool(vk, &poolInfo, nullptr, &pool), "creating the window's command pool");
    s.pool = UniqueCommandPool(vk, pool);
    for (std::size_t i = 0; i < kFramesInFlight; ++i) {
        Frame& f = s.frames[i];
        VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
        alloc.commandPool = pool;
        alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
        alloc.commandBufferCount = 1;
        VK_TRY(vkAllocateCommandBuffers(vk, &alloc, &f.cmd), "allocating a window command buffer");
        VkFenceCreateInfo fenceInfo{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
        fenceInfo.flags = VK_FENCE_CREATE_SIGNALED_BIT;
        VkFence fence = VK_NULL_HANDLE;
        VK_TRY(vkCreateFence(vk, &fenceInfo, nullptr, &fence), "creating a window fence");
        f.done = UniqueFence(vk, fence);
        VkSemaphoreCreateInfo semInfo{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
        VkSemaphore semaphore = VK_NULL_HANDLE;
        VK_TRY(vkCreateSemaphore(vk, &semInfo, nullptr, &semaphore), "creating a semaphore");
        f.acquired = UniqueSemaphore(vk, semaphore);
        VKFACE_ASSIGN(f.uniforms, FrameUniformBuffer::create(device, s.pipeline, fmt::format("window frame {}", i)));
        VKFACE_ASSIGN(f.weights, HostWeights::create(device, avatar.inputCount(), fmt::format("window weights {}", i)));
        VKFACE_ASSIGN(f.arena, DescriptorArena::create(device, fmt::format("window frame {}", i)));
    }
    VKFACE_TRY(s.createSwapchain());
    return out;
}

Result<void> Presenter::drawFrame(const FrameSetup& setup, std::span<const float> weights) {
    return state_->draw(setup, weights, {});
}

Result<void> Presenter::drawFrame(const FrameSetup& setup, WeightSource weights) {
    return state_->draw(setup, {}, weights);
}

VkExtent2D Presenter::extent() const {
    return state_->extent;
}
std::uint64_t Presenter::framesPresented() const {
    return state_->presented;
}
std::uint32_t Presenter::swapchainsCreated() const {
    return state_->created;
}

} // namespace vkface::renderer
