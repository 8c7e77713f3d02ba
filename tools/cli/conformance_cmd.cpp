// slicecast conformance: the GPU paths against the CPU reference on any Vulkan device.
#include "cpu/error.h"
#include "renderer/conformance.h"
#include "tools/cli/args.h"
#include "tools/cli/commands.h"
#include <cmath>
#include <cstdio>

namespace sc {

int cmd_conformance(const std::vector<std::string>& args) {
    int device = -1, size = 96;
    std::string failures = "out/conformance", data = "../shared/data", only;
    for (size_t i = 0; i < args.size(); ++i) {
        auto value = [&]() -> std::string {
            if (i + 1 >= args.size()) throw UserError(args[i] + ": needs a value");
            return args[++i];
        };
        if (args[i] == "--device") device = int(parse_integer("--device", value(), 0, 1 << 20));
        else if (args[i] == "--size") size = int(parse_integer("--size", value(), 8, 2048));
        else if (args[i] == "--failures") failures = value();
        else if (args[i] == "--data") data = value();
        else if (args[i] == "--only") only = value();
        else throw UserError(args[i] + ": unknown option");
    }
    Context ctx;
    create_context(ctx, device, true);
    std::printf("device %s, subTexelPrecisionBits %u, validation on\n", ctx.properties.deviceName,
                ctx.properties.limits.subTexelPrecisionBits);
    std::printf("%-44s %10s %10s %12s %10s %11s %8s  %s\n", "case", "max abs", "rmse", "median bound", "err/bound", "bias/bound",
                "flagged", "result");
    int failed = 0, skipped = 0;
    for (const ConformanceCase& c : conformance_cases(size, data)) {
        if (c.name.find(only) == std::string::npos) continue;
        ConformanceResult r = run_conformance_case(ctx, c, failures);
        if (r.skipped) {
            std::printf("%-44s skipped: %s is absent\n", r.name.c_str(), c.data_file.c_str());
            ++skipped;
            continue;
        }
        failed += !r.passed;
        const char* why = r.validation_errors ? "FAIL (validation errors)" : r.failing_pixels ? "FAIL" : "FAIL (bias)";
        std::printf("%-44s %10.3g %10.3g %12.3g %10.3f %11.3f %7.2f%%  %s\n", r.name.c_str(), r.max_abs, r.rmse, r.median_bound,
                    r.worst_ratio, r.bias_bound > 0 ? std::abs(r.bias) / r.bias_bound : 0.0, 100 * r.flagged_fraction,
                    r.passed ? "pass" : why);
        std::fflush(stdout);
    }
    destroy_context(ctx);
    std::printf("%s", failed ? "conformance: FAILED" : "conformance: all cases pass");
    std::printf(skipped ? " (%d skipped: no shared data at %s; --data DIR)\n" : "\n", skipped, data.c_str());
    return failed ? 1 : 0;
}

}  // namespace sc
