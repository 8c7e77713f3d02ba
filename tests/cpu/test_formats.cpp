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

static std::string zlib(const std::string& raw) {
    uLongf n = compressBound(uLong(raw.size()));
    std::string out(n, '\0');
    compress(reinterpret_cast<Bytef*>(out.data()), &n, reinterpret_cast<const Bytef*>(raw.data()), uLong(raw.size()));
    out.resize(n);
    return out;
}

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

// MetaImage, and the patient frame every reader keeps (docs/FORMATS.md, "The patient frame").
TEST(Loaders, MetaImageLocalDetachedAndCompressed) {
    fs::path d = temp_dir();
    const std::string head = "ObjectType = Image\nNDims = 3\nDimSize = 3 2 2\nElementSpacing = 0.5 1 2\n"
                             "ElementType = MET_SHORT\nBinaryDataByteOrderMSB = False\n";
    write(d / "a.mha", head + "ElementDataFile = LOCAL\n" + ramp_int16());
    expect_ramp(load_volume((d / "a.mha").string()), {0.5, 1, 2});
    write(d / "z.mha", head + "CompressedData = True\nElementDataFile = LOCAL\n" + gzip(ramp_int16()));
    expect_ramp(load_volume((d / "z.mha").string()), {0.5, 1, 2});
    write(d / "data.raw", ramp_int16());
    write(d / "b.mhd", head + "ElementDataFile = data.raw\n");
    expect_ramp(load_volume((d / "b.mhd").string()), {0.5, 1, 2});
    write(d / "data.zraw", zlib(ramp_int16()));
    write(d / "c.mhd", head + "CompressedData = True\nElementDataFile = data.zraw\n");
    expect_ramp(load_volume((d / "c.mhd").string()), {0.5, 1, 2});
    // Big-endian, and HeaderSize -1: the data are the file's last bytes.
    std::string be = ramp_int16();
    for (size_t i = 0; i < be.size(); i += 2) std::swap(be[i], be[i + 1]);
    write(d / "be.raw", "junk" + be);
    write(d / "be.mhd", "ObjectType = Image\nNDims = 3\nDimSize = 3 2 2\nElementSpacing = 0.5 1 2\nElementType = MET_SHORT\n"
                        "ElementByteOrderMSB = True\nHeaderSize = -1\nElementDataFile = be.raw\n");
    expect_ramp(load_volume((d / "be.mhd").string()), {0.5, 1, 2});
}

TEST(Loaders, MetaImageBadInput) {
    fs::path d = temp_dir();
    struct Case { const char* name; std::string header; const char* want; };
    const std::string ok = "NDims = 3\nDimSize = 3 2 2\nElementType = MET_SHORT\n";
    const Case cases[] = {
        {"ndims", "NDims = 2\nDimSize = 3 2\nElementType = MET_SHORT\nElementDataFile = LOCAL\n", "NDims"},
        {"type", "NDims = 3\nDimSize = 3 2 2\nElementType = MET_FLOAT_ARRAY\nElementDataFile = LOCAL\n", "ElementType"},
        {"dims", "NDims = 3\nDimSize = 3 0 2\nElementType = MET_SHORT\nElementDataFile = LOCAL\n", "DimSize"},
        {"channels", ok + "ElementNumberOfChannels = 3\nElementDataFile = LOCAL\n", "ElementNumberOfChannels"},
        {"no data file", ok, "ElementDataFile"},
        {"list", ok + "ElementDataFile = LIST\n", "ElementDataFile"},
        {"missing file", ok + "ElementDataFile = nowhere.raw\n", "nowhere.raw"},
        {"matrix", ok + "TransformMatrix = 1 0 0 0 1\nElementDataFile = LOCAL\n", "TransformMatrix"},
        {"zero axis", ok + "TransformMatrix = 1 0 0 0 0 0 0 0 1\nElementDataFile = LOCAL\n", "TransformMatrix"},
        {"truncated", ok + "ElementDataFile = LOCAL\n", "truncated"},
        {"malformed", "NDims 3\n", "malformed"},
    };
    for (const Case& c : cases) {
        fs::path p = d / (std::string(c.name) + ".mha");
        const std::string name = c.name;
        write(p, c.header + (name == "truncated" ? std::string(5, '\0') : name == "no data file" ? "" : ramp_int16()));
        try {
            load_volume(p.string());
            ADD_FAILURE() << c.name << ": accepted";
        } catch (const UserError& e) {
            EXPECT_NE(std::string(e.what()).find(c.want), std::string::npos) << c.name << ": " << e.what();
            EXPECT_NE(std::string(e.what()).find(p.filename().string()), std::string::npos) << c.name << ": " << e.what();
        }
    }
}

// The frame each format states, read into LPS: NRRD in LPS and RAS with an origin, NIfTI's sform
// and qform (RAS), MetaImage's Offset and TransformMatrix (LPS, axis i in values 0..2).
static void expect_frame(const Volume& v, glm::dvec3 origin, glm::dmat3 axes, const std::string& what) {
    const glm::dvec3 o = patient_origin(v);
    for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(o[a], origin[a], 1e-5) << what << " origin " << a;
        for (int b = 0; b < 3; ++b) EXPECT_NEAR(v.direction[a][b], axes[a][b], 1e-6) << what << " axis " << a << " component " << b;
    }
}

TEST(Loaders, PatientFrameOfEveryFormat) {
    fs::path d = temp_dir();
    // Axis i along y, j along -x, k along z (a quarter turn about z), spacing 0.5, 1, 2.
    const glm::dmat3 quarter(glm::dvec3(0, 1, 0), glm::dvec3(-1, 0, 0), glm::dvec3(0, 0, 1));
    const std::string nrrd = "NRRD0004\ntype: short\ndimension: 3\nsizes: 3 2 2\nendian: little\nencoding: raw\n";
    write(d / "lps.nrrd", nrrd + "space: left-posterior-superior\nspace directions: (0,0.5,0) (-1,0,0) (0,0,2)\n"
                                 "space origin: (10,-20,30)\n\n" + ramp_int16());
    Volume v = load_volume((d / "lps.nrrd").string());
    expect_ramp(v, {0.5, 1, 2});
    expect_frame(v, {10, -20, 30}, quarter, "NRRD LPS");
    // RAS: x and y negated.
    write(d / "ras.nrrd", nrrd + "space: RAS\nspace directions: (0,-0.5,0) (1,0,0) (0,0,2)\nspace origin: (-10,20,30)\n\n" + ramp_int16());
    expect_frame(load_volume((d / "ras.nrrd").string()), {10, -20, 30}, quarter, "NRRD RAS");
    // No origin: the box stays centred.
    write(d / "centred.nrrd", nrrd + "space: LPS\nspace directions: (0,0.5,0) (-1,0,0) (0,0,2)\n\n" + ramp_int16());
    EXPECT_EQ(load_volume((d / "centred.nrrd").string()).centre, glm::dvec3(0.0));

    // NIfTI, the same frame through the sform, then through the qform: in RAS axis i points to -y,
    // a quarter turn about -z, quaternion (cos 45, 0, 0, -sin 45).
    std::string hdr(352, '\0');
    auto put = [&](size_t off, auto x) { std::memcpy(&hdr[off], &x, sizeof x); };
    put(0, int32_t(348));
    put(40, int16_t(3)), put(42, int16_t(3)), put(44, int16_t(2)), put(46, int16_t(2));
    put(70, int16_t(4)), put(72, int16_t(16));
    put(76, 1.0f), put(80, 0.5f), put(84, 1.0f), put(88, 2.0f), put(108, 352.0f);
    std::memcpy(&hdr[344], "n+1", 4);
    const float srow[3][4] = {{0, 1, 0, -10}, {-0.5f, 0, 0, 20}, {0, 0, 2, 30}};  // RAS rows
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) put(280 + 16 * r + 4 * c, srow[r][c]);
    put(254, int16_t(1));
    write(d / "s.nii", hdr + ramp_int16());
    expect_frame(load_volume((d / "s.nii").string()), {10, -20, 30}, quarter, "NIfTI sform");
    put(254, int16_t(0)), put(252, int16_t(1));
    const float h = float(std::sqrt(0.5));
    put(256, 0.0f), put(260, 0.0f), put(264, -h), put(268, -10.0f), put(272, 20.0f), put(276, 30.0f);
    write(d / "q.nii", hdr + ramp_int16());
    expect_frame(load_volume((d / "q.nii").string()), {10, -20, 30}, quarter, "NIfTI qform");

    write(d / "m.mha", "NDims = 3\nDimSize = 3 2 2\nElementSpacing = 0.5 1 2\nElementType = MET_SHORT\n"
                       "Offset = 10 -20 30\nTransformMatrix = 0 1 0 -1 0 0 0 0 1\nElementDataFile = LOCAL\n" + ramp_int16());
    expect_frame(load_volume((d / "m.mha").string()), {10, -20, 30}, quarter, "MetaImage");
}
