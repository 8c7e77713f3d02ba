#pragma once
// Vulkan calls that fail are bugs or broken drivers, not user errors: print the call, the
// result and file:line, then abort, in every build.
#include <vulkan/vulkan.h>
#include <cstdio>
#include <cstdlib>

namespace sc {
const char* vk_result_name(VkResult r);
}

#define VK_CHECK(call)                                                                               \
    do {                                                                                             \
        VkResult vk_check_result_ = (call);                                                          \
        if (vk_check_result_ != VK_SUCCESS) {                                                        \
            std::fprintf(stderr, "%s:%d: %s failed: %s\n", __FILE__, __LINE__, #call,                \
                         ::sc::vk_result_name(vk_check_result_));                                    \
            std::abort();                                                                            \
        }                                                                                            \
    } while (0)
