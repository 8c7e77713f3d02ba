#include "renderer/context.h"
#include "cpu/error.h"
#include <atomic>
#include <cstring>

namespace sc {

const char* vk_result_name(VkResult r) {
    switch (r) {
#define CASE(x) case x: return #x
        CASE(VK_SUCCESS); CASE(VK_NOT_READY); CASE(VK_TIMEOUT); CASE(VK_INCOMPLETE);
        CASE(VK_ERROR_OUT_OF_HOST_MEMORY); CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY);
        CASE(VK_ERROR_INITIALIZATION_FAILED); CASE(VK_ERROR_DEVICE_LOST); CASE(VK_ERROR_MEMORY_MAP_FAILED);
        CASE(VK_ERROR_LAYER_NOT_PRESENT); CASE(VK_ERROR_EXTENSION_NOT_PRESENT); CASE(VK_ERROR_FEATURE_NOT_PRESENT);
        CASE(VK_ERROR_INCOMPATIBLE_DRIVER); CASE(VK_ERROR_TOO_MANY_OBJECTS); CASE(VK_ERROR_FORMAT_NOT_SUPPORTED);
#undef CASE
        default: return "VkResult (unnamed)";
    }
}

// Every context's errors together, so that the command line can fail a run that had any.
static std::atomic<int> g_validation_errors{0};
int process_validation_errors() { return g_validation_errors; }

static VKAPI_ATTR VkBool32 VKAPI_CALL on_validation_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                            VkDebugUtilsMessageTypeFlagsEXT,
                                                            const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
    auto* ctx = static_cast<Context*>(user);
    if (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) {
        ++ctx->validation_errors;
        ++g_validation_errors;
        std::fprintf(stderr, "validation error: %s\n", data->pMessage);
    } else if (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) {
        std::fprintf(stderr, "validation warning: %s\n", data->pMessage);
    }
    return VK_FALSE;
}

static bool layer_present(const char* name) {
    uint32_t n = 0;
    vkEnumerateInstanceLayerProperties(&n, nullptr);
    std::vector<VkLayerProperties> layers(n);
    vkEnumerateInstanceLayerProperties(&n, layers.data());
    for (auto& l : layers)
        if (!std::strcmp(l.layerName, name)) return true;
    return false;
}

static const char* type_name(VkPhysicalDeviceType t) {
    switch (t) {
        case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete GPU";
        case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated GPU";
        case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual GPU";
        case VK_PHYSICAL_DEVICE_TYPE_CPU: return "CPU";
        default: return "other";
    }
}

static int preference(VkPhysicalDeviceType t) {
    switch (t) {
        case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 4;
        case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 3;
        case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
        case VK_PHYSICAL_DEVICE_TYPE_CPU: return 1;
        default: return 0;
    }
}

static VkInstance make_instance(bool validation, VkDebugUtilsMessengerCreateInfoEXT* messenger_info) {
    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "slicecast";
    app.apiVersion = VK_API_VERSION_1_1;
    const char* layer = "VK_LAYER_KHRONOS_validation";
    const char* ext = VK_EXT_DEBUG_UTILS_EXTENSION_NAME;
    VkInstanceCreateInfo info{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    info.pApplicationInfo = &app;
    if (validation) {
        info.enabledLayerCount = 1;
        info.ppEnabledLayerNames = &layer;
        info.enabledExtensionCount = 1;
        info.ppEnabledExtensionNames = &ext;
        info.pNext = messenger_info;  // also reports errors in vkCreateInstance/vkDestroyInstance
    }
    VkInstance instance = VK_NULL_HANDLE;
    VkResult r = vkCreateInstance(&info, nullptr, &instance);
    if (r == VK_ERROR_INCOMPATIBLE_DRIVER)
        throw UserError("vulkan: no Vulkan driver found (install mesa-vulkan-drivers for lavapipe)");
    VK_CHECK(r);
    return instance;
}

std::vector<DeviceInfo> list_devices() {
    VkInstance instance = make_instance(false, nullptr);
    uint32_t n = 0;
    vkEnumeratePhysicalDevices(instance, &n, nullptr);
    std::vector<VkPhysicalDevice> devices(n);
    vkEnumeratePhysicalDevices(instance, &n, devices.data());
    std::vector<DeviceInfo> out;
    for (uint32_t i = 0; i < n; ++i) {
        VkPhysicalDeviceProperties p;
        vkGetPhysicalDeviceProperties(devices[i], &p);
        out.push_back({int(i), p.deviceName, type_name(p.deviceType),
                       std::to_string(VK_VERSION_MAJOR(p.driverVersion)) + "." + std::to_string(VK_VERSION_MINOR(p.driverVersion)) +
                           "." + std::to_string(VK_VERSION_PATCH(p.driverVersion)),
                       p.apiVersion});
    }
    vkDestroyInstance(instance, nullptr);
    return out;
}

void create_context(Context& ctx, int device_index, bool validation) {
    const char* env = std::getenv("SLICECAST_VALIDATION");
    ctx.validation = validation || (env && std::strcmp(env, "0") != 0 && *env);
    if (ctx.validation && !layer_present("VK_LAYER_KHRONOS_validation"))
        throw UserError("vulkan: validation requested but VK_LAYER_KHRONOS_validation is not installed (vulkan-validationlayers)");

    VkDebugUtilsMessengerCreateInfoEXT mi{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    mi.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT;
    mi.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                     VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    mi.pfnUserCallback = on_validation_message;
    mi.pUserData = &ctx;
    ctx.instance = make_instance(ctx.validation, &mi);
    if (ctx.validation) {
        auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(ctx.instance, "vkCreateDebugUtilsMessengerEXT"));
        VK_CHECK(create(ctx.instance, &mi, nullptr, &ctx.messenger));
    }

    uint32_t n = 0;
    vkEnumeratePhysicalDevices(ctx.instance, &n, nullptr);
    if (n == 0) throw UserError("vulkan: no Vulkan device found (install mesa-vulkan-drivers for lavapipe)");
    std::vector<VkPhysicalDevice> devices(n);
    vkEnumeratePhysicalDevices(ctx.instance, &n, devices.data());
    if (device_index >= int(n)) throw UserError("--device: " + std::to_string(device_index) + " out of range; there are " + std::to_string(n) + " devices (slicecast devices)");
    int chosen = device_index;
    if (chosen < 0) {
        int best = -1;
        for (uint32_t i = 0; i < n; ++i) {
            VkPhysicalDeviceProperties p;
            vkGetPhysicalDeviceProperties(devices[i], &p);
            if (preference(p.deviceType) > best) best = preference(p.deviceType), chosen = int(i);
        }
    }
    ctx.physical = devices[size_t(chosen)];
    vkGetPhysicalDeviceProperties(ctx.physical, &ctx.properties);
    vkGetPhysicalDeviceMemoryProperties(ctx.physical, &ctx.memory);
    // Subgroup ballots in compute, for raycast-gpu's lookups in rounds (render.skip_lookups).
    VkPhysicalDeviceSubgroupProperties subgroup{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES};
    VkPhysicalDeviceProperties2 properties2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
    properties2.pNext = &subgroup;
    if (ctx.properties.apiVersion >= VK_API_VERSION_1_1) {
        vkGetPhysicalDeviceProperties2(ctx.physical, &properties2);
        ctx.subgroup_ballot = (subgroup.supportedStages & VK_SHADER_STAGE_COMPUTE_BIT) && (subgroup.supportedOperations & VK_SUBGROUP_FEATURE_BALLOT_BIT);
    }

    uint32_t nq = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(ctx.physical, &nq, nullptr);
    std::vector<VkQueueFamilyProperties> families(nq);
    vkGetPhysicalDeviceQueueFamilyProperties(ctx.physical, &nq, families.data());
    ctx.queue_family = UINT32_MAX;
    for (uint32_t i = 0; i < nq && ctx.queue_family == UINT32_MAX; ++i)
        if ((families[i].queueFlags & (VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT)) == (VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT))
            ctx.queue_family = i;
    if (ctx.queue_family == UINT32_MAX) throw UserError(std::string("vulkan: ") + ctx.properties.deviceName + " has no graphics+compute queue");

    float priority = 1.0f;
    VkDeviceQueueCreateInfo qi{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    qi.queueFamilyIndex = ctx.queue_family;
    qi.queueCount = 1;
    qi.pQueuePriorities = &priority;
    // gl_ClipDistance for slices-va3d-clip, where the device has it.
    VkPhysicalDeviceFeatures supported{}, enabled{};
    vkGetPhysicalDeviceFeatures(ctx.physical, &supported);
    enabled.shaderClipDistance = supported.shaderClipDistance;
    ctx.clip_distance = supported.shaderClipDistance;
    // Fragment-shader invocation counts for the slicing benchmark, where the device has them.
    enabled.pipelineStatisticsQuery = supported.pipelineStatisticsQuery;
    ctx.pipeline_statistics = supported.pipelineStatisticsQuery;
    // r16 storage images, for raycast-gpu's storage-image variant on 16-bit volumes (volume_textures.h, reads_storage_images).
    enabled.shaderStorageImageExtendedFormats = supported.shaderStorageImageExtendedFormats;
    ctx.image_extended_formats = supported.shaderStorageImageExtendedFormats;
    VkDeviceCreateInfo di{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    di.pEnabledFeatures = &enabled;
    di.queueCreateInfoCount = 1;
    di.pQueueCreateInfos = &qi;
    VK_CHECK(vkCreateDevice(ctx.physical, &di, nullptr, &ctx.device));
    vkGetDeviceQueue(ctx.device, ctx.queue_family, 0, &ctx.queue);

    VkCommandPoolCreateInfo pi{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pi.queueFamilyIndex = ctx.queue_family;
    VK_CHECK(vkCreateCommandPool(ctx.device, &pi, nullptr, &ctx.command_pool));
}

void destroy_context(Context& ctx) {
    if (ctx.device) {
        vkDeviceWaitIdle(ctx.device);
        vkDestroyCommandPool(ctx.device, ctx.command_pool, nullptr);
        vkDestroyDevice(ctx.device, nullptr);
    }
    if (ctx.messenger) {
        auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(ctx.instance, "vkDestroyDebugUtilsMessengerEXT"));
        destroy(ctx.instance, ctx.messenger, nullptr);
    }
    if (ctx.instance) vkDestroyInstance(ctx.instance, nullptr);
    ctx.device = VK_NULL_HANDLE;
    ctx.messenger = VK_NULL_HANDLE;
    ctx.instance = VK_NULL_HANDLE;
}

static VkCommandBuffer begin_commands(Context& ctx, VkCommandBufferUsageFlags usage) {
    VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    ai.commandPool = ctx.command_pool;
    ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    ai.commandBufferCount = 1;
    VkCommandBuffer cmd;
    VK_CHECK(vkAllocateCommandBuffers(ctx.device, &ai, &cmd));
    VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    bi.flags = usage;
    VK_CHECK(vkBeginCommandBuffer(cmd, &bi));
    return cmd;
}

VkCommandBuffer begin_one_shot(Context& ctx) { return begin_commands(ctx, VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT); }
VkCommandBuffer begin_reusable(Context& ctx) { return begin_commands(ctx, 0); }

void submit_recorded_and_wait(Context& ctx, VkCommandBuffer cmd) { submit_recorded_and_wait(ctx, {cmd}); }

void submit_recorded_and_wait(Context& ctx, std::initializer_list<VkCommandBuffer> cmds) {
    VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    si.commandBufferCount = uint32_t(cmds.size());
    si.pCommandBuffers = cmds.begin();
    VK_CHECK(vkQueueSubmit(ctx.queue, 1, &si, VK_NULL_HANDLE));
    VK_CHECK(vkQueueWaitIdle(ctx.queue));
}

void end_one_shot(Context& ctx, VkCommandBuffer cmd) {
    VK_CHECK(vkEndCommandBuffer(cmd));
    submit_recorded_and_wait(ctx, cmd);
    vkFreeCommandBuffers(ctx.device, ctx.command_pool, 1, &cmd);
}

}  // namespace sc
