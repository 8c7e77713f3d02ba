#pragma once
// The Vulkan instance, one device and its compute/graphics queue, headless (no surface).
// Created once per process; destroyed in reverse order by destroy_context().
#include "renderer/vk_check.h"
#include <atomic>
#include <initializer_list>
#include <string>
#include <vector>

namespace sc {

// Messages of error severity the validation layer reported to any context of this process.
int process_validation_errors();

struct Context {
    VkInstance instance = VK_NULL_HANDLE;
    VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
    VkPhysicalDevice physical = VK_NULL_HANDLE;
    VkPhysicalDeviceProperties properties{};
    VkPhysicalDeviceMemoryProperties memory{};
    VkDevice device = VK_NULL_HANDLE;
    uint32_t queue_family = 0;
    VkQueue queue = VK_NULL_HANDLE;
    VkCommandPool command_pool = VK_NULL_HANDLE;
    bool validation = false;
    bool clip_distance = false;        // shaderClipDistance enabled
    bool pipeline_statistics = false;  // pipelineStatisticsQuery enabled
    bool image_extended_formats = false;  // shaderStorageImageExtendedFormats enabled (r16 storage images)
    bool subgroup_ballot = false;  // compute shaders have subgroup ballots (Vulkan 1.1, VkPhysicalDeviceSubgroupProperties)
    std::atomic<int> validation_errors{0};  // messages of error severity seen by the messenger
};

struct DeviceInfo {
    int index;
    std::string name, type, driver;
    uint32_t api_version;
};

// The validation layer is enabled when `validation` is true or SLICECAST_VALIDATION=1.
// device_index < 0 picks a real GPU where one is present, else the CPU device (lavapipe).
void create_context(Context& ctx, int device_index = -1, bool validation = false);
void destroy_context(Context& ctx);
std::vector<DeviceInfo> list_devices();

// Records with `record`, submits, and waits for the queue to finish.
template <class F>
void submit_and_wait(Context& ctx, F&& record);
VkCommandBuffer begin_one_shot(Context& ctx);
void end_one_shot(Context& ctx, VkCommandBuffer cmd);
// A command buffer to record once and submit many times (the caller ends and later frees it).
VkCommandBuffer begin_reusable(Context& ctx);
// Submits a recorded command buffer and waits for the queue to finish.
void submit_recorded_and_wait(Context& ctx, VkCommandBuffer cmd);
// Several, in this order, in one submission (a barrier in a later one orders it after the earlier).
void submit_recorded_and_wait(Context& ctx, std::initializer_list<VkCommandBuffer> cmds);

template <class F>
void submit_and_wait(Context& ctx, F&& record) {
    VkCommandBuffer cmd = begin_one_shot(ctx);
    record(cmd);
    end_one_shot(ctx, cmd);
}

}  // namespace sc
