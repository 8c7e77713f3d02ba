#include "cpu/formats/loaders.h"
#include "cpu/error.h"
#include "cpu/phantom.h"
#include <zlib.h>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace sc {

static bool ends_with(const std::string& s, const std::string& tail) {
    return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

Volume load_volume(const std::string& path, const std::string& series) {
    if (is_dicom(path)) return load_dicom(path, series);
    if (!series.empty()) fail(path, "volume.series: only for DICOM (a folder holding series)");
    if (ends_with(path, ".nrrd") || ends_with(path, ".nhdr")) return load_nrrd(path);
    if (ends_with(path, ".nii") || ends_with(path, ".nii.gz")) return load_nifti(path);
    if (ends_with(path, ".mha") || ends_with(path, ".mhd")) return load_metaimage(path);
    if (ends_with(path, ".raw") || ends_with(path, ".raw.gz") || ends_with(path, ".bin")) return load_raw(path);
    fail(path, "unknown volume format (expected .nrrd, .nhdr, .nii, .nii.gz, .mha, .mhd, a DICOM file or folder, or .raw with a .json sidecar)");
}

Volume load_scene_volume(const VolumeSpec& spec) {
    return spec.file.empty() ? make_phantom(spec.phantom, spec.size, spec.extent_mm) : load_volume(spec.file, spec.series);
}

std::string gunzip(const std::string& data, size_t expected, const std::string& where) {
    std::string out(expected, '\0');
    z_stream zs{};
    if (inflateInit2(&zs, 15 + 32) != Z_OK) fail(where, "zlib initialisation failed");  // 32: gzip or zlib header
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
    zs.avail_in = uInt(data.size());
    zs.next_out = reinterpret_cast<Bytef*>(out.data());
    size_t produced = 0;
    int rc = Z_OK;
    // avail_out is 32-bit: feed the output in chunks.
    while (produced < expected) {
        size_t chunk = std::min<size_t>(expected - produced, size_t(1) << 30);
        zs.next_out = reinterpret_cast<Bytef*>(out.data() + produced);
        zs.avail_out = uInt(chunk);
        rc = inflate(&zs, Z_NO_FLUSH);
        produced += chunk - zs.avail_out;
        if (rc == Z_STREAM_END) {
            // A gzip file may hold several members; continue into the next one.
            if (produced < expected && zs.avail_in > 0 && inflateReset(&zs) == Z_OK) continue;
            break;
        }
        if (rc != Z_OK) {
            inflateEnd(&zs);
            fail(where, std::string("gzip data is corrupt (") + (zs.msg ? zs.msg : "inflate error") + ")");
        }
        if (zs.avail_in == 0 && zs.avail_out > 0) break;
    }
    inflateEnd(&zs);
    if (produced < expected)
        fail(where, "data truncated: " + std::to_string(produced) + " of " + std::to_string(expected) +
                        " bytes after decompression");
    return out;
}

std::string trim(std::string s) {
    size_t a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
    return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

std::string next_line(const std::string& text, size_t& pos) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) eol = text.size();
    std::string line = text.substr(pos, eol - pos);
    pos = std::min(eol + 1, text.size());
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return line;
}

std::vector<double> parse_numbers(const std::string& s, const std::string& where) {
    std::vector<double> out;
    std::istringstream in(s);
    std::string tok;
    while (in >> tok) {
        char* end = nullptr;
        double v = std::strtod(tok.c_str(), &end);
        if (end == tok.c_str() || *end) fail(where, "'" + tok + "' is not a number");
        out.push_back(v);
    }
    return out;
}

size_t voxel_type_size(const std::string& t) {
    if (t == "uint8" || t == "int8") return 1;
    if (t == "uint16" || t == "int16") return 2;
    if (t == "int32" || t == "uint32" || t == "float32") return 4;
    if (t == "float64") return 8;
    return 0;
}


template <class T, class To = T>
static std::vector<To> decode_as(const char* bytes, size_t count, bool swap) {
    std::vector<To> out(count);
    for (size_t i = 0; i < count; ++i) out[i] = To(load_value<T>(bytes + i * sizeof(T), swap));
    return out;
}

VoxelData decode_samples(const char* bytes, size_t count, const std::string& type, bool big_endian, const std::string& where) {
    bool swap = big_endian != (std::endian::native == std::endian::big);
    if (type == "uint8") return decode_as<uint8_t>(bytes, count, swap);
    if (type == "int8") return decode_as<int8_t>(bytes, count, swap);
    if (type == "uint16") return decode_as<uint16_t>(bytes, count, swap);
    if (type == "int16") return decode_as<int16_t>(bytes, count, swap);
    std::vector<float> out;
    // The rest become float (docs/FORMATS.md, "Voxel types"): 32-bit integers beyond 2^24 round.
    if (type == "uint32") out = decode_as<uint32_t, float>(bytes, count, swap);
    else if (type == "int32") out = decode_as<int32_t, float>(bytes, count, swap);
    else if (type == "float32") out = decode_as<float>(bytes, count, swap);
    else if (type == "float64") out = decode_as<double, float>(bytes, count, swap);
    else fail(where, "type: unsupported voxel type '" + type + "'");
    for (size_t i = 0; i < count; ++i)
        if (!std::isfinite(out[i])) fail(where, "data: voxel " + std::to_string(i) + " is NaN or Inf (or beyond float range)");
    return out;
}

}  // namespace sc
