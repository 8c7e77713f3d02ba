// NRRD reader: http://teem.sourceforge.net/nrrd/format.html (NRRD0001-0005).
// Attached (.nrrd) and detached (.nhdr, "data file:") headers, raw and gzip encodings,
// "byte skip", "line skip", "space directions" or "spacings".
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include "cpu/io.h"
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

namespace sc {
namespace {

std::string canonical_type(const std::string& t, const std::string& where) {
    static const std::map<std::string, std::string> names = {
        {"signed char", "int8"}, {"int8", "int8"}, {"int8_t", "int8"},
        {"uchar", "uint8"}, {"unsigned char", "uint8"}, {"uint8", "uint8"}, {"uint8_t", "uint8"},
        {"short", "int16"}, {"short int", "int16"}, {"signed short", "int16"}, {"signed short int", "int16"},
        {"int16", "int16"}, {"int16_t", "int16"},
        {"ushort", "uint16"}, {"unsigned short", "uint16"}, {"unsigned short int", "uint16"},
        {"uint16", "uint16"}, {"uint16_t", "uint16"},
        {"int", "int32"}, {"signed int", "int32"}, {"int32", "int32"}, {"int32_t", "int32"},
        {"uint", "uint32"}, {"unsigned int", "uint32"}, {"uint32", "uint32"}, {"uint32_t", "uint32"},
        {"float", "float32"}, {"double", "float64"}};
    auto it = names.find(t);
    if (it == names.end()) fail(where, "type: unsupported voxel type '" + t + "'");
    return it->second;
}

// "(1.4,0,0) (0,1.4,0) (0,0,2.5)" -> column vectors.
std::vector<glm::dvec3> parse_vectors(const std::string& s, const std::string& where) {
    std::vector<glm::dvec3> out;
    size_t pos = 0;
    while ((pos = s.find('(', pos)) != std::string::npos) {
        size_t close = s.find(')', pos);
        if (close == std::string::npos) fail(where, "unbalanced parenthesis");
        std::string inner = s.substr(pos + 1, close - pos - 1);
        for (char& c : inner) if (c == ',') c = ' ';
        auto v = parse_numbers(inner, where);
        if (v.size() != 3) fail(where, "each vector needs 3 components");
        out.push_back({v[0], v[1], v[2]});
        pos = close + 1;
    }
    return out;
}

long long parse_integer(const std::string& s, const std::string& where) {
    auto v = parse_numbers(s, where);
    if (v.size() != 1 || v[0] != std::floor(v[0]) || v[0] < -1) fail(where, "'" + s + "' is not an integer >= -1");
    return (long long)v[0];
}

struct Header {
    std::string path;
    std::map<std::string, std::string> fields;
    size_t data_offset = 0;  // where an attached payload starts
    bool ended = false;      // the empty line that ends the header was seen

    bool has(const std::string& key) const { return fields.count(key) > 0; }
    const std::string& field(const std::string& key) const {
        auto it = fields.find(key);
        if (it == fields.end()) fail(path, key + ": missing from the header");
        return it->second;
    }
};

// The header ends at the first empty line; an attached payload follows it.
Header parse_header(const std::string& file, const std::string& path) {
    if (file.rfind("NRRD000", 0) != 0) fail(path, "magic: not a NRRD file (no NRRD000x first line)");
    Header h{path, {}, 0, false};
    size_t pos = file.find('\n');
    if (pos == std::string::npos) fail(path, "header: truncated");
    ++pos;
    while (pos < file.size()) {
        std::string line = next_line(file, pos);
        if (line.empty()) {
            h.ended = true;
            break;
        }
        if (line[0] == '#') continue;
        size_t colon = line.find(": ");
        if (colon == std::string::npos) {
            if (line.find(":=") != std::string::npos) continue;  // key/value pairs carry no geometry
            fail(path, "header: malformed line '" + line + "'");
        }
        h.fields[trim(line.substr(0, colon))] = trim(line.substr(colon + 2));
    }
    h.data_offset = pos;
    return h;
}

// The world a NRRD `space` names, as the signs that turn it into LPS (the patient frame's world,
// docs/FORMATS.md): RAS and LAS flip x and y, or y. Other spaces (scanner-xyz, 3D-right-handed)
// are taken as LPS, with a warning.
glm::dvec3 to_lps(const Header& h, Volume& v) {
    if (!h.has("space")) return glm::dvec3(1.0);
    const std::string& space = h.field("space");
    if (space == "left-posterior-superior" || space == "LPS") return {1, 1, 1};
    if (space == "right-anterior-superior" || space == "RAS") return {-1, -1, 1};
    if (space == "left-anterior-superior" || space == "LAS") return {1, -1, 1};
    v.warnings.push_back("space '" + space + "' is taken as LPS");
    return glm::dvec3(1.0);
}

// Spacing and axis directions from "space directions" (column lengths and directions), origin
// from "space origin"; or spacing from "spacings"; or 1 mm with a warning.
void read_geometry(const Header& h, Volume& v) {
    glm::dmat3 direction(1.0);
    if (h.has("space directions")) {
        auto dirs = parse_vectors(h.field("space directions"), h.path + ": space directions");
        if (dirs.size() != 3) fail(h.path, "space directions: needs 3 vectors");
        for (int a = 0; a < 3; ++a) {
            v.spacing[a] = glm::length(dirs[a]);
            direction[a] = dirs[a];
        }
    } else if (h.has("spacings")) {
        auto sp = parse_numbers(h.field("spacings"), h.path + ": spacings");
        if (sp.size() != 3) fail(h.path, "spacings: needs 3 numbers");
        v.spacing = {sp[0], sp[1], sp[2]};
    } else {
        v.warnings.push_back("no space directions or spacings; spacing taken as 1 mm");
    }
    for (int a = 0; a < 3; ++a)
        if (!(v.spacing[a] > 0) || !std::isfinite(v.spacing[a]))
            fail(h.path, "spacing: axis " + std::to_string(a) + " has zero or invalid spacing");
    const glm::dvec3 flip = to_lps(h, v);
    for (int a = 0; a < 3; ++a) direction[a] *= flip;
    if (h.has("space origin")) {
        auto o = parse_vectors(h.field("space origin"), h.path + ": space origin");
        if (o.size() != 1) fail(h.path, "space origin: needs one vector");
        set_patient_frame(v, o[0] * flip, direction, h.path + ": space origin");
    } else {
        set_patient_frame(v, glm::dvec3(0.0), direction, h.path + ": space directions");
        v.centre = glm::dvec3(0.0);  // no origin: the box stays centred
    }
}

// The `bytes` of voxel data, after line skip, byte skip and decompression. `data_where` names
// the file the data came from, for messages.
std::string read_payload(const Header& h, const std::string& file, size_t bytes, std::string& data_where) {
    std::string encoding = h.field("encoding");
    if (encoding == "gz") encoding = "gzip";
    if (encoding != "raw" && encoding != "gzip") fail(h.path, "encoding: unsupported '" + encoding + "' (raw, gzip)");
    std::string payload;
    data_where = h.path;
    if (h.has("data file") || h.has("datafile")) {
        std::string name = h.has("data file") ? h.field("data file") : h.field("datafile");
        if (name.rfind("LIST", 0) == 0 || name.find('%') != std::string::npos)
            fail(h.path, "data file: multi-file data is not supported");
        std::filesystem::path p(name);
        if (p.is_relative()) p = std::filesystem::path(h.path).parent_path() / p;
        data_where = p.string();
        payload = read_file(p.string(), h.path + ": data file");
    } else {
        if (!h.ended) fail(h.path, "header: no empty line before the data (truncated header?)");
        payload = file.substr(h.data_offset);
    }
    size_t skip_lines = h.has("line skip") ? size_t(parse_integer(h.field("line skip"), h.path + ": line skip")) : 0;
    size_t at = 0;
    for (size_t l = 0; l < skip_lines; ++l) {
        at = payload.find('\n', at);
        if (at == std::string::npos) fail(data_where, "line skip: beyond the end of the data");
        ++at;
    }
    payload.erase(0, at);
    long long byte_skip = h.has("byte skip") ? parse_integer(h.field("byte skip"), h.path + ": byte skip") : 0;
    if (encoding == "gzip") {
        // For compressed encodings byte skip counts bytes of the decompressed stream.
        if (byte_skip < 0) fail(h.path, "byte skip: -1 is only supported for raw encoding");
        payload = gunzip(payload, bytes + size_t(byte_skip), data_where);
        payload.erase(0, size_t(byte_skip));
    } else if (byte_skip == -1) {  // -1: the data are the last bytes of the file
        if (payload.size() < bytes) fail(data_where, "data truncated: " + std::to_string(payload.size()) + " of " + std::to_string(bytes) + " bytes");
        payload.erase(0, payload.size() - bytes);
    } else {
        if (size_t(byte_skip) > payload.size()) fail(h.path, "byte skip: beyond the end of the data");
        payload.erase(0, size_t(byte_skip));
    }
    if (payload.size() < bytes)
        fail(data_where, "data truncated: " + std::to_string(payload.size()) + " of " + std::to_string(bytes) + " bytes");
    return payload;
}

}  // namespace

Volume load_nrrd(const std::string& path) {
    std::string file = read_file(path, path);
    Header h = parse_header(file, path);
    if (h.field("dimension") != "3") fail(path, "dimension: only 3-dimensional volumes are supported, got " + h.field("dimension"));
    std::string type = canonical_type(h.field("type"), path);
    auto sizes = parse_numbers(h.field("sizes"), path + ": sizes");
    if (sizes.size() != 3) fail(path, "sizes: needs 3 numbers");
    for (double s : sizes)
        if (s != std::floor(s) || s < 1 || s > 1e9) fail(path, "sizes: each must be a positive integer");
    Volume v;
    v.dims = glm::ivec3{int(sizes[0]), int(sizes[1]), int(sizes[2])};
    v.voxel_type = type;
    v.source = path;
    size_t count = checked_voxel_count(v.dims, path, voxel_type_size(type));
    read_geometry(h, v);
    bool big = h.has("endian") && h.field("endian") == "big";
    std::string data_where;
    std::string payload = read_payload(h, file, count * voxel_type_size(type), data_where);
    std::string().swap(file);  // the header and any attached data are in `payload` now: free before decoding
    v.voxels = decode_samples(payload.data(), count, type, big, data_where);
    return v;
}

}  // namespace sc
