#include "tests/fuzz/harness.h"
#include "cpu/error.h"
#include "cpu/fli/file.h"
#include "cpu/formats/loaders.h"
#include "cpu/poses.h"
#include "cpu/scene.h"
#include "cpu/target.h"
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace sc::fuzz {
namespace {
namespace fs = std::filesystem;

// A folder of this process's own, made once.
const fs::path& folder() {
    static const fs::path dir = [] {
        fs::path d = fs::temp_directory_path() / ("slicecast-fuzz-" + std::to_string(getpid()));
        fs::create_directories(d);
        return d;
    }();
    return dir;
}

std::string write(const std::string& name, const std::string& bytes) {
    fs::path p = folder() / name;
    std::ofstream(p, std::ios::binary | std::ios::trunc).write(bytes.data(), std::streamsize(bytes.size()));
    return p.string();
}

// The input cut at kSeparator into at most `parts` pieces (the last keeps the rest).
std::vector<std::string> split(const uint8_t* data, size_t size, size_t parts) {
    std::string all(reinterpret_cast<const char*>(data), size);
    std::vector<std::string> out;
    size_t start = 0, sep = std::strlen(kSeparator);
    while (out.size() + 1 < parts) {
        size_t at = all.find(kSeparator, start);
        if (at == std::string::npos) break;
        out.push_back(all.substr(start, at - start));
        start = at + sep;
    }
    out.push_back(all.substr(start));
    out.resize(parts);
    return out;
}

// Runs `body`; a UserError is the expected outcome of bad input, so it is swallowed.
template <class F>
void expecting_user_errors(F body) {
    try {
        body();
    } catch (const UserError&) {
    }
}

void nrrd(const uint8_t* d, size_t n) {
    std::string path = write("volume.nrrd", std::string(reinterpret_cast<const char*>(d), n));
    expecting_user_errors([&] { load_volume(path); });
}

// The header, then the data file it may name as "data.raw" (or "data.raw.gz").
void nrrd_detached(const uint8_t* d, size_t n) {
    auto parts = split(d, n, 2);
    std::string path = write("volume.nhdr", parts[0]);
    write("data.raw", parts[1]);
    write("data.raw.gz", parts[1]);
    expecting_user_errors([&] { load_volume(path); });
}

// A .nii, or a .nii.gz when the input starts with the gzip magic.
void nifti(const uint8_t* d, size_t n) {
    bool gz = n >= 2 && d[0] == 0x1f && d[1] == 0x8b;
    std::string path = write(gz ? "volume.nii.gz" : "volume.nii", std::string(reinterpret_cast<const char*>(d), n));
    expecting_user_errors([&] { load_volume(path); });
}

// A MetaImage header (with LOCAL data after it), then the data file it may name as "data.raw".
void metaimage(const uint8_t* d, size_t n) {
    auto parts = split(d, n, 2);
    std::string path = write("volume.mha", parts[0]);
    write("data.raw", parts[1]);
    expecting_user_errors([&] { load_volume(path); });
}

// The JSON sidecar, then the raw data.
void raw(const uint8_t* d, size_t n) {
    auto parts = split(d, n, 2);
    write("volume.raw.json", parts[0]);
    std::string path = write("volume.raw", parts[1]);
    expecting_user_errors([&] { load_volume(path); });
}

// The scene JSON, then one --set assignment per line. Only the scene is parsed: a volume it
// names is another target's input.
void scene(const uint8_t* d, size_t n) {
    auto parts = split(d, n, 2);
    std::vector<std::string> sets;
    std::string line;
    for (char c : parts[1] + "\n") {
        if (c != '\n') line += c;
        else if (!line.empty()) sets.push_back(line), line.clear();
    }
    std::string path = write("scene.json", parts[0]);
    expecting_user_errors([&] { load_scene(path, sets); });
}

// A pose file, CSV or JSON by its first byte, against the default scene.
void poses(const uint8_t* d, size_t n) {
    std::string text(reinterpret_cast<const char*>(d), n);
    bool json_file = !text.empty() && (text[0] == '[' || text[0] == '{');
    std::string path = write(json_file ? "poses.json" : "poses.csv", text);
    static const nlohmann::json base = {{"volume", {{"phantom", "shepp-logan"}, {"size", {8, 8, 8}}}}};
    expecting_user_errors([&] { read_poses(path, base); });
}

// One DICOM file, or with separators up to four files of a folder read as a series.
void dicom(const uint8_t* d, size_t n) {
    auto parts = split(d, n, 4);
    if (parts[1].empty() && parts[2].empty() && parts[3].empty()) {
        std::string path = write("volume.dcm", parts[0]);
        expecting_user_errors([&] { load_volume(path); });
        return;
    }
    fs::path series = folder() / "series";
    fs::remove_all(series);
    fs::create_directories(series);
    for (size_t i = 0; i < parts.size(); ++i)
        std::ofstream(series / (std::to_string(i) + ".dcm"), std::ios::binary).write(parts[i].data(), std::streamsize(parts[i].size()));
    expecting_user_errors([&] { load_volume(series.string()); });
}

// A DICOM radiograph as registration reads its target (cpu/target.cpp, load_dicom_plane). Inputs
// without the preamble's "DICM" are left out: read_target hands those to OpenImageIO.
void xray_target(const uint8_t* d, size_t n) {
    if (n < 132 || std::memcmp(d + 128, "DICM", 4) != 0) return;
    std::string path = write("target.dcm", std::string(reinterpret_cast<const char*>(d), n));
    expecting_user_errors([&] { read_target(path); });
}

void fli(const uint8_t* d, size_t n) {
    std::string path = write("database.fli", std::string(reinterpret_cast<const char*>(d), n));
    expecting_user_errors([&] { read_fli(path); });
}

}  // namespace

const std::vector<NamedTarget>& targets() {
    static const std::vector<NamedTarget> all = {{"nrrd", nrrd}, {"nrrd_detached", nrrd_detached}, {"nifti", nifti}, {"raw", raw},
                                                 {"metaimage", metaimage}, {"scene", scene}, {"poses", poses},         {"fli", fli},
                                                 {"dicom", dicom}, {"xray_target", xray_target}};
    return all;
}

Target find_target(const std::string& name) {
    for (const NamedTarget& t : targets())
        if (name == t.name) return t.run;
    return nullptr;
}

void prepare() {
    // 64 MiB of float voxels: every corpus volume fits, and no header can make a loader allocate
    // more than the fuzzer's memory limit allows.
    setenv("SLICECAST_MEMORY_BUDGET_MB", "64", 1);
    folder();
}

}  // namespace sc::fuzz
