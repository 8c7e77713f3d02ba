// MetaImage reader (ITK's MetaIO format, https://itk.org/Wiki/ITK/MetaIO/Documentation): `.mha`
// (header and data in one file, ElementDataFile = LOCAL) and `.mhd` (header; the data in the file
// ElementDataFile names), raw or zlib-compressed (CompressedData = True). Three dimensions, one
// channel. The frame: Offset (or Position, Origin) is the LPS position of voxel (0, 0, 0) and
// TransformMatrix (or Rotation, Orientation) holds the unit direction of index axis i in its
// values 3i..3i+2, as ITK's MetaImageIO reads it; AnatomicalOrientation is a label, not read.
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include "cpu/io.h"
#include <cmath>
#include <filesystem>
#include <map>

namespace sc {
namespace {

struct Header {
    std::string path;
    std::map<std::string, std::string> fields;  // keys as written (MetaIO keys are case-sensitive)
    size_t data_offset = 0;                     // LOCAL: where the data start in the header's file

    bool has(const std::string& key) const { return fields.count(key) > 0; }
    // The first of `keys` present (MetaIO has synonyms), or "" when none is.
    std::string any(std::initializer_list<const char*> keys) const {
        for (const char* k : keys)
            if (has(k)) return k;
        return "";
    }
    const std::string& field(const std::string& key) const {
        auto it = fields.find(key);
        if (it == fields.end()) fail(path, key + ": missing from the header");
        return it->second;
    }
    std::vector<double> numbers(const std::string& key, size_t count) const {
        auto v = parse_numbers(field(key), path + ": " + key);
        if (v.size() != count) fail(path, key + ": needs " + std::to_string(count) + " numbers, got " + std::to_string(v.size()));
        for (double x : v)
            if (!std::isfinite(x)) fail(path, key + ": not a finite number");
        return v;
    }
    bool boolean(const std::string& key, bool fallback) const {
        if (!has(key)) return fallback;
        const std::string& s = field(key);
        if (s == "True" || s == "true" || s == "1") return true;
        if (s == "False" || s == "false" || s == "0") return false;
        fail(path, key + ": must be True or False, got '" + s + "'");
    }
};

// "Key = Value" lines up to ElementDataFile, which ends the header (MetaIO requires it last).
Header parse_header(const std::string& file, const std::string& path) {
    Header h{path, {}, 0};
    size_t pos = 0;
    while (pos < file.size()) {
        std::string line = next_line(file, pos);
        if (trim(line).empty()) continue;
        size_t eq = line.find('=');
        if (eq == std::string::npos) {
            std::string shown = line.substr(0, 60);
            for (char& ch : shown)
                if (ch < 32 || ch > 126) ch = '?';
            fail(path, "header: malformed line '" + shown + "' (not 'Key = Value')");
        }
        std::string key = trim(line.substr(0, eq));
        h.fields[key] = trim(line.substr(eq + 1));
        if (key == "ElementDataFile") {
            h.data_offset = pos;
            return h;
        }
    }
    fail(path, "ElementDataFile: missing from the header (it must be its last field)");
}

std::string element_type(const std::string& t, const std::string& where) {
    static const std::map<std::string, std::string> names = {
        {"MET_UCHAR", "uint8"},   {"MET_CHAR", "int8"},   {"MET_USHORT", "uint16"}, {"MET_SHORT", "int16"},
        {"MET_UINT", "uint32"},   {"MET_INT", "int32"},   {"MET_ULONG", "uint32"},  {"MET_LONG", "int32"},
        {"MET_FLOAT", "float32"}, {"MET_DOUBLE", "float64"}};
    auto it = names.find(t);
    if (it == names.end()) fail(where, "ElementType: unsupported '" + t + "' (scalar MET_UCHAR to MET_DOUBLE)");
    return it->second;
}

}  // namespace

Volume load_metaimage(const std::string& path) {
    std::string file = read_file(path, path);
    Header h = parse_header(file, path);
    if (h.has("ObjectType") && h.field("ObjectType") != "Image")
        fail(path, "ObjectType: only Image is supported, got '" + h.field("ObjectType") + "'");
    if (h.field("NDims") != "3") fail(path, "NDims: only 3-dimensional volumes are supported, got " + h.field("NDims"));
    if (h.has("ElementNumberOfChannels") && h.field("ElementNumberOfChannels") != "1")
        fail(path, "ElementNumberOfChannels: only scalar volumes (1 channel) are supported");
    if (!h.boolean("BinaryData", true)) fail(path, "BinaryData: ASCII voxel data are not supported");
    auto sizes = h.numbers("DimSize", 3);
    for (double s : sizes)
        if (s != std::floor(s) || s < 1 || s > 1e9) fail(path, "DimSize: each must be a positive integer");
    Volume v;
    v.dims = glm::ivec3(int(sizes[0]), int(sizes[1]), int(sizes[2]));
    v.voxel_type = element_type(h.field("ElementType"), path);
    v.source = path;
    const size_t count = checked_voxel_count(v.dims, path, voxel_type_size(v.voxel_type));
    const size_t bytes = count * voxel_type_size(v.voxel_type);

    // ElementSpacing, or ElementSize (the voxel's extent) where no spacing is given; 1 mm otherwise.
    std::string spacing_key = h.any({"ElementSpacing", "ElementSize"});
    if (!spacing_key.empty()) {
        auto s = h.numbers(spacing_key, 3);
        v.spacing = {s[0], s[1], s[2]};
        for (int a = 0; a < 3; ++a)
            if (!(v.spacing[a] > 0)) fail(path, spacing_key + ": each must be positive");
    } else {
        v.warnings.push_back("no ElementSpacing; spacing taken as 1 mm");
    }
    std::string origin_key = h.any({"Offset", "Position", "Origin"});
    std::string matrix_key = h.any({"TransformMatrix", "Rotation", "Orientation"});
    glm::dmat3 direction(1.0);
    if (!matrix_key.empty()) {
        auto m = h.numbers(matrix_key, 9);
        for (int i = 0; i < 3; ++i) direction[i] = glm::dvec3(m[3 * i], m[3 * i + 1], m[3 * i + 2]);
    }
    glm::dvec3 origin(0.0);
    if (!origin_key.empty()) {
        auto o = h.numbers(origin_key, 3);
        origin = {o[0], o[1], o[2]};
    }
    set_patient_frame(v, origin, direction, path + ": " + (matrix_key.empty() ? std::string("TransformMatrix") : matrix_key));

    // The data: after the header (LOCAL) or in the named file; HeaderSize bytes skipped (-1: the
    // data are the file's last bytes), then inflated when compressed.
    const std::string order_key = h.any({"BinaryDataByteOrderMSB", "ElementByteOrderMSB"});
    const bool big = !order_key.empty() && h.boolean(order_key, false);
    const bool compressed = h.boolean("CompressedData", false);
    const std::string name = h.field("ElementDataFile");
    std::string payload, data_where = path;
    if (name == "LOCAL") {
        payload = file.substr(h.data_offset);
    } else {
        if (name.rfind("LIST", 0) == 0 || name.find('%') != std::string::npos || name.find(' ') != std::string::npos)
            fail(path, "ElementDataFile: data split over several files (LIST or a pattern) are not supported");
        std::filesystem::path p(name);
        if (p.is_relative()) p = std::filesystem::path(path).parent_path() / p;
        data_where = p.string();
        payload = read_file(data_where, path + ": ElementDataFile");
    }
    std::string().swap(file);
    long long skip = 0;
    if (h.has("HeaderSize")) {
        auto hs = h.numbers("HeaderSize", 1);
        if (hs[0] != std::floor(hs[0]) || hs[0] < -1) fail(path, "HeaderSize: must be an integer >= -1");
        skip = (long long)hs[0];
    }
    if (skip == -1) {
        if (compressed) fail(path, "HeaderSize: -1 (data at the end of the file) is only supported for uncompressed data");
        if (payload.size() < bytes) fail(data_where, "data truncated: " + std::to_string(payload.size()) + " of " + std::to_string(bytes) + " bytes");
        payload.erase(0, payload.size() - bytes);
    } else {
        if (size_t(skip) > payload.size()) fail(path, "HeaderSize: beyond the end of the data");
        payload.erase(0, size_t(skip));
    }
    if (compressed) payload = gunzip(payload, bytes, data_where);
    if (payload.size() < bytes)
        fail(data_where, "data truncated: " + std::to_string(payload.size()) + " of " + std::to_string(bytes) + " bytes");
    v.voxels = decode_samples(payload.data(), count, v.voxel_type, big, data_where);
    return v;
}

}  // namespace sc
