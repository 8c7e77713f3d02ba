// The libFuzzer entry point of one target, chosen at compile time (SLICECAST_FUZZ_TARGET), built
// as fuzz_<target> by -DSLICECAST_FUZZ=ON and run by tools/fuzz.
#include "tests/fuzz/harness.h"
#include <cstdio>
#include <cstdlib>

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    sc::fuzz::prepare();
    if (!sc::fuzz::find_target(SLICECAST_FUZZ_TARGET)) {
        std::fprintf(stderr, "fuzz: no target '%s'\n", SLICECAST_FUZZ_TARGET);
        std::abort();
    }
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const sc::fuzz::Target run = sc::fuzz::find_target(SLICECAST_FUZZ_TARGET);
    run(data, size);
    return 0;
}
