#pragma once
// One function per parser the fuzzers drive (tests/fuzz/README.md): each writes the input's
// files into a private folder, parses them as slicecast would, and accepts a UserError (the one
// line a user sees). Anything else escaping (another exception type, a crash, a sanitizer
// report, an allocation past the fuzzer's limit) is a defect.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace sc::fuzz {

// Inputs made of several files hold them one after another, split at this line.
constexpr const char* kSeparator = "\n@@@@\n";

using Target = void (*)(const uint8_t* data, size_t size);
struct NamedTarget {
    const char* name;
    Target run;
};
// Every target: nrrd, nrrd_detached, nifti, raw, metaimage, scene, poses, fli, dicom, xray_target.
const std::vector<NamedTarget>& targets();
Target find_target(const std::string& name);

// Called once before any input: a small memory budget, so that a header claiming a huge volume
// is refused as the user would see it, not allocated.
void prepare();

}  // namespace sc::fuzz
