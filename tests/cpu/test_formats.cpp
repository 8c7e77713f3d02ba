// The volume file readers of docs/FORMATS.md: every format, voxel type and byte order, the shared
// volumes, and bad input.
#include "cpu/formats/loaders.h"
#include "cpu/error.h"
#include <gtest/gtest.h>
#include <zlib.h>
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <unistd.h>

using namespace sc;
namespace fs = std::filesystem;

static fs::path temp_dir() {
    fs::path d = fs::temp_directory_path() / ("slicecast-test-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
}

static void write(const fs::path& p, const std::string& bytes) { std::ofstream(p, std::ios::binary) << bytes; }

static std::string gzip(const std::string& raw) {
    std::string out(compressBound(uLong(raw.size())) + 64, '\0');
    z_stream zs{};
    deflateInit2(&zs, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);  // 16: gzip wrapper
    zs.next_in = (Bytef*)raw.data(), zs.avail_in = uInt(raw.size());
    zs.next_out = (Bytef*)out.data(), zs.avail_out = uInt(out.size());
    deflate(&zs, Z_FINISH);
    out.resize(zs.total_out);
    deflateEnd(&zs);
    return out;
}

// 3x2x2 int16 ramp: value = index - 5 (negative values test the sign).
static std::string ramp_int16() {
    std::string b(12 * 2, '\0');
    for (int i = 0; i < 12; ++i) { int16_t v = int16_t(i - 5); std::memcpy(&b[size_t(2 * i)], &v, 2); }
    return b;
}

static void expect_ramp(const Volume& v, glm::dvec3 spacing) {
    ASSERT_EQ(v.dims, glm::ivec3(3, 2, 2));
    for (int i = 0; i < 12; ++i) EXPECT_EQ(voxel_value(v, size_t(i)), double(i - 5));
    EXPECT_NEAR(v.spacing.x, spacing.x, 1e-12);
    EXPECT_NEAR(v.spacing.y, spacing.y, 1e-12);
    EXPECT_NEAR(v.spacing.z, spacing.z, 1e-12);
}

TEST(Loaders, NrrdAttachedRawAndGzip) {
    fs::path d = temp_dir();
    std::string h = "NRRD0004\ntype: short\ndimension: 3\nsizes: 3 2 2\nspacings: 0.5 1 2\nendian: little\n";
    write(d / "a.nrrd", h + "encoding: raw\n\n" + ramp_int16());
    expect_ramp(load_volume((d / "a.nrrd").string()), {0.5, 1, 2});
    write(d / "g.nrrd", h + "encoding: gzip\n\n" + gzip(ramp_int16()));
    expect_ramp(load_volume((d / "g.nrrd").string()), {0.5, 1, 2});
}

TEST(Loaders, NrrdDetachedWithByteSkipAndSpaceDirections) {
    fs::path d = temp_dir();
    write(d / "data.raw", std::string(7, 'x') + ramp_int16());
    write(d / "h.nhdr", "NRRD0005\ntype: int16\ndimension: 3\nsizes: 3 2 2\n"
                        "space directions: (0.7,0,0) (0,0.8,0) (0,0,3)\nendian: little\nencoding: raw\n"
                        "byte skip: 7\ndata file: data.raw\n");
    expect_ramp(load_volume((d / "h.nhdr").string()), {0.7, 0.8, 3});
}

TEST(Loaders, NiftiWithScaling) {
    fs::path d = temp_dir();
    std::string hdr(352, '\0');
    auto put = [&](size_t off, auto v) { std::memcpy(&hdr[off], &v, sizeof v); };
    put(0, int32_t(348));
    put(40, int16_t(3)), put(42, int16_t(3)), put(44, int16_t(2)), put(46, int16_t(2));
    put(70, int16_t(4)), put(72, int16_t(16));
    put(76, 1.0f), put(80, 0.5f), put(84, 1.0f), put(88, 2.0f);
    put(108, 352.0f), put(112, 2.0f), put(116, 1.0f);  // value = 2 * raw + 1
    std::memcpy(&hdr[344], "n+1", 4);
    write(d / "v.nii", hdr + ramp_int16());
    Volume v = load_volume((d / "v.nii").string());
    ASSERT_EQ(v.dims, glm::ivec3(3, 2, 2));
    // Kept as int16 with the slope and intercept beside it.
    EXPECT_EQ(voxel_type(v), VoxelType::Int16);
    EXPECT_EQ(voxel_value(v, 0), 2.0 * -5 + 1);
    EXPECT_EQ(voxel_value(v, 11), 2.0 * 6 + 1);
    EXPECT_DOUBLE_EQ(v.spacing.z, 2.0);
    write(d / "v.nii.gz", gzip(hdr + ramp_int16()));
    EXPECT_EQ(voxel_value(load_volume((d / "v.nii.gz").string()), 11), 13.0);
}

TEST(Loaders, RawWithSidecar) {
    fs::path d = temp_dir();
    write(d / "r.raw", ramp_int16());
    write(d / "r.raw.json", R"({"sizes": [3, 2, 2], "type": "int16", "spacing": [1, 2, 3]})");
    expect_ramp(load_volume((d / "r.raw").string()), {1, 2, 3});
    write(d / "r.raw.json", R"({"sizes": [3, 2, 2], "type": "int16", "spacin": [1, 2, 3]})");
    EXPECT_THROW(load_volume((d / "r.raw").string()), UserError);
}

// Every shared volume but the DICOM file loads, with the dimensions its README states.
TEST(Loaders, SharedVolumes) {
    fs::path data = fs::path(SLICECAST_SOURCE_DIR) / ".." / "shared" / "data";
    if (!fs::exists(data)) GTEST_SKIP() << "../shared/data is absent: shared volumes not tested";
    struct Expect { const char* file; glm::ivec3 dims; };
    const Expect expected[] = {{"ct-lung1-hu/lung1_image.nrrd", {512, 512, 48}}, {"ct-chest-lidc2/lidc2.nhdr", {256, 256, 133}},
                               {"ct-head-quarter/headsq.nhdr", {64, 64, 93}}, {"ct-stent/stent.nrrd", {128, 128, 256}},
                               {"mr-colin27/ch2.nii.gz", {181, 217, 181}}, {"mr-brainsmall/brainsmall.nhdr", {128, 128, 84}},
                               {"mr-kmeans-t1/KmeansTest_T1UCharRaw.nii.gz", {128, 128, 62}}};
    for (const Expect& e : expected) {
        Volume v = load_volume((data / e.file).string());
        EXPECT_EQ(v.dims, e.dims) << e.file;
        ValueRange r = value_range(v);
        EXPECT_LT(r.min, r.max) << e.file;
    }
}

// Every voxel type the issue names, in both byte orders, through NRRD headers.
template <class T>
static std::string encode(const std::vector<double>& values, bool big) {
    std::string out;
    for (double v : values) {
        T x = T(v);
        char b[sizeof(T)];
        std::memcpy(b, &x, sizeof(T));
        if (big) std::reverse(b, b + sizeof(T));
        out.append(b, sizeof(T));
    }
    return out;
}

TEST(Loaders, EveryVoxelTypeAndEndianness) {
    fs::path d = temp_dir();
    std::vector<double> values = {0, 1, 2, 3, 4, 5, 6, 100};
    std::vector<double> signed_values = {-128, -1, 0, 1, 2, 3, 4, 127};
    struct Case { const char* nrrd_type; std::string (*enc)(const std::vector<double>&, bool); bool is_signed; VoxelType kept; };
    // 8- and 16-bit integers and float stay as they are; 32-bit integers become float.
    const Case cases[] = {{"uint8", encode<uint8_t>, false, VoxelType::Uint8},    {"int8", encode<int8_t>, true, VoxelType::Int8},
                          {"uint16", encode<uint16_t>, false, VoxelType::Uint16}, {"int16", encode<int16_t>, true, VoxelType::Int16},
                          {"int32", encode<int32_t>, true, VoxelType::Float32},   {"float", encode<float>, true, VoxelType::Float32}};
    for (const Case& c : cases)
        for (bool big : {false, true}) {
            const auto& vals = c.is_signed ? signed_values : values;
            std::string h = std::string("NRRD0004\ntype: ") + c.nrrd_type + "\ndimension: 3\nsizes: 2 2 2\nencoding: raw\nendian: " +
                            (big ? "big" : "little") + "\n\n";
            fs::path p = d / (std::string(c.nrrd_type) + (big ? "-be" : "-le") + ".nrrd");
            write(p, h + c.enc(vals, big));
            Volume v = load_volume(p.string());
            EXPECT_EQ(voxel_type(v), c.kept) << p;
            for (size_t i = 0; i < 8; ++i) EXPECT_EQ(voxel_value(v, i), vals[i]) << p << " voxel " << i;
        }
}

TEST(Loaders, NiftiBadInput) {
    fs::path d = temp_dir();
    std::string hdr(352, '\0');
    auto put = [&](size_t off, auto v) { std::memcpy(&hdr[off], &v, sizeof v); };
    put(0, int32_t(348));
    put(40, int16_t(3)), put(42, int16_t(4)), put(44, int16_t(4)), put(46, int16_t(4));
    put(70, int16_t(512)), put(80, 1.0f), put(84, 1.0f), put(88, 1.0f), put(108, 352.0f);
    std::memcpy(&hdr[344], "n+1", 4);
    write(d / "short.nii", hdr + std::string(10, '\0'));
    try {
        load_volume((d / "short.nii").string());
        ADD_FAILURE() << "truncated data accepted";
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
    }
    put(70, int16_t(1536));  // float128: unsupported
    write(d / "type.nii", hdr + std::string(128, '\0'));
    try {
        load_volume((d / "type.nii").string());
        ADD_FAILURE() << "unsupported datatype accepted";
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find("datatype"), std::string::npos) << e.what();
    }
}
