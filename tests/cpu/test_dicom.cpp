// The DICOM reader (docs/FORMATS.md, "DICOM") on small series written here: slices written out of
// order along a rotated normal, rescaled, several series in a folder, an Enhanced multi-frame file,
// compressed transfer syntaxes, the geometry it refuses, and the shared multi-frame file.
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include <dcmtk/dcmdata/dcdeftag.h>
#include <dcmtk/dcmdata/dcfilefo.h>
#include <dcmtk/dcmdata/dcpixel.h>
#include <dcmtk/dcmdata/dcpixseq.h>
#include <dcmtk/dcmdata/dcpxitem.h>
#include <dcmtk/dcmdata/dcrleerg.h>
#include <dcmtk/dcmdata/dcxfer.h>
#include <dcmtk/dcmjpeg/djencode.h>
#include <dcmtk/dcmjpls/djencode.h>
#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>
#include <filesystem>
#include <unistd.h>

using namespace sc;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
    fs::path d = fs::temp_directory_path() / ("slicecast-dicom-" + std::to_string(::getpid())) / name;
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

// Elements take their VR from DCMTK's dictionary, which also pads them (PS3.5 7.1.1).
void put(DcmItem& ds, const DcmTagKey& t, const std::string& s) { ASSERT_TRUE(ds.putAndInsertString(t, s.c_str()).good()); }
void put_us(DcmItem& ds, const DcmTagKey& t, uint16_t v) { ASSERT_TRUE(ds.putAndInsertUint16(t, v).good()); }
std::string ds3(glm::dvec3 v) {
    char b[96];
    std::snprintf(b, sizeof b, "%.10g\\%.10g\\%.10g", v.x, v.y, v.z);
    return b;
}
std::string ds6(glm::dvec3 a, glm::dvec3 b) { return ds3(a) + "\\" + ds3(b); }
// A sequence holding a copy of each item.
void put_sequence(DcmItem& ds, const DcmTagKey& t, const std::vector<DcmItem>& items) {
    auto* sq = new DcmSequenceOfItems(t);
    for (const DcmItem& it : items) sq->append(new DcmItem(it));
    ASSERT_TRUE(ds.insert(sq, true).good());
}

// The test grid: 5 columns x 4 rows x 6 slices, axes turned 30 degrees about (1, 2, 3), pixel
// spacing 0.6 (x) by 0.7 (y), slices 1.25 mm apart (Slice Thickness says 5: not to be used).
struct Grid {
    int nx = 5, ny = 4, nz = 6;
    glm::dmat3 axes = glm::dmat3(glm::rotate(glm::dmat4(1.0), glm::radians(30.0), glm::normalize(glm::dvec3(1, 2, 3))));
    glm::dvec3 origin{-50.5, 20.25, 100};
    double sx = 0.6, sy = 0.7, sz = 1.25;
    glm::dvec3 position(int k) const { return origin + double(k) * sz * axes[2]; }
};
uint16_t stored(int i, int j, int k) { return uint16_t(100 * k + 10 * j + i); }

// The attributes every image here shares: a CT image of the grid's rows and columns, 16 bits stored.
DcmDataset image_header(const Grid& g, const std::string& series, const std::string& sop, const char* sop_class) {
    DcmDataset ds;
    put(ds, DCM_SOPClassUID, sop_class);
    put(ds, DCM_SOPInstanceUID, sop);
    put(ds, DCM_Modality, "CT");
    put(ds, DCM_StudyInstanceUID, "1.2.826.0.1.3680043.9.7777.1");
    put(ds, DCM_SeriesInstanceUID, series);
    put_us(ds, DCM_SamplesPerPixel, 1);
    put(ds, DCM_PhotometricInterpretation, "MONOCHROME2");
    put_us(ds, DCM_Rows, uint16_t(g.ny));
    put_us(ds, DCM_Columns, uint16_t(g.nx));
    put_us(ds, DCM_BitsAllocated, 16);
    put_us(ds, DCM_BitsStored, 16);
    put_us(ds, DCM_HighBit, 15);
    put_us(ds, DCM_PixelRepresentation, 0);
    return ds;
}

void write_dataset(const fs::path& p, DcmDataset& ds, E_TransferSyntax ts = EXS_LittleEndianExplicit) {
    DcmFileFormat ff(&ds);
    OFCondition c = ff.saveFile(p.string().c_str(), ts);
    ASSERT_TRUE(c.good()) << p << ": " << c.text();
}

void put_pixels(DcmItem& ds, const std::vector<uint16_t>& px) {
    ASSERT_TRUE(ds.putAndInsertUint16Array(DCM_PixelData, px.data(), unsigned(px.size())).good());
}

const char* kCtImage = "1.2.840.10008.5.1.4.1.1.2";
const char* kEnhancedCt = "1.2.840.10008.5.1.4.1.1.2.1";

// One file per slice, named so that directory order is not slice order; `rescale(k)` gives slice
// k's slope and intercept, `position(k)` where it lies.
template <class Rescale, class Position>
void write_series(const fs::path& dir, const Grid& g, const std::string& series, Rescale rescale, Position position) {
    const int order[] = {3, 0, 5, 1, 4, 2};
    for (int n = 0; n < g.nz; ++n) {
        int k = order[n % 6] + 6 * (n / 6);
        DcmDataset ds = image_header(g, series, series + "." + std::to_string(k + 1), kCtImage);
        put(ds, DCM_ImagePositionPatient, ds3(position(k)));
        put(ds, DCM_ImageOrientationPatient, ds6(g.axes[0], g.axes[1]));
        put(ds, DCM_PixelSpacing, "0.7\\0.6");
        put(ds, DCM_SliceThickness, "5");
        auto [slope, intercept] = rescale(k);
        put(ds, DCM_RescaleSlope, slope);
        put(ds, DCM_RescaleIntercept, intercept);
        std::vector<uint16_t> px;
        for (int j = 0; j < g.ny; ++j)
            for (int i = 0; i < g.nx; ++i) px.push_back(stored(i, j, k));
        put_pixels(ds, px);
        write_dataset(dir / ("img" + std::to_string(n * 7 % 10) + "_" + std::to_string(n) + ".dcm"), ds);
    }
}
void write_series(const fs::path& dir, const Grid& g, const std::string& series) {
    write_series(dir, g, series, [](int) { return std::pair<std::string, std::string>("1", "-1024"); },
                 [&](int k) { return g.position(k); });
}

// Voxel (i, j, k) of `v` in the patient frame (cpu/volume.h).
glm::dvec3 patient_position(const Volume& v, int i, int j, int k) {
    return v.centre + v.direction * (glm::dvec3(i, j, k) * v.spacing - half_extent(v));
}

// The loaded volume is the grid: dimensions, spacing from the positions, every voxel where its
// slice's Image Position and the orientation put it (to the 10 digits written), values in HU.
void expect_grid(const Volume& v, const Grid& g, double slope, double intercept) {
    ASSERT_EQ(v.dims, glm::ivec3(g.nx, g.ny, g.nz));
    EXPECT_NEAR(v.spacing.x, g.sx, 1e-9);
    EXPECT_NEAR(v.spacing.y, g.sy, 1e-9);
    EXPECT_NEAR(v.spacing.z, g.sz, 1e-7);  // positions written to 10 digits
    for (int k = 0; k < g.nz; ++k)
        for (int j = 0; j < g.ny; ++j)
            for (int i = 0; i < g.nx; ++i) {
                ASSERT_EQ(voxel(v, i, j, k), stored(i, j, k) * slope + intercept) << i << " " << j << " " << k;
                glm::dvec3 want = g.position(k) + double(i) * g.sx * g.axes[0] + double(j) * g.sy * g.axes[1];
                ASSERT_LT(glm::length(patient_position(v, i, j, k) - want), 1e-7) << i << " " << j << " " << k;
            }
}

std::string refusal(const std::string& path, const std::string& series = {}) {
    try {
        load_volume(path, series);
    } catch (const UserError& e) {
        return e.what();
    }
    return "(read without error)";
}

}  // namespace

TEST(Dicom, SeriesSortedAlongTheNormalAndRescaled) {
    Grid g;
    fs::path d = fresh_dir("series");
    write_series(d, g, "1.2.826.0.1.3680043.9.7777.2");
    Volume v = load_volume(d.string());
    expect_grid(v, g, 1, -1024);
    // Stored type kept, the rescale as the volume's scale and offset.
    EXPECT_EQ(v.voxel_type, "uint16");
    EXPECT_EQ(voxel_type(v), VoxelType::Uint16);
    EXPECT_EQ(v.offset, -1024);
    EXPECT_TRUE(v.warnings.empty()) << v.warnings[0];
}

TEST(Dicom, SlicesWithTheirOwnRescaleBecomeFloat) {
    Grid g;
    fs::path d = fresh_dir("rescale");
    write_series(d, g, "1.2.826.0.1.3680043.9.7777.3",
                 [](int k) { return std::pair<std::string, std::string>(k < 3 ? "1" : "0.5", k < 3 ? "-1024" : "-1000"); },
                 [&](int k) { return g.position(k); });
    Volume v = load_volume(d.string());
    ASSERT_EQ(voxel_type(v), VoxelType::Float32);
    for (int k = 0; k < g.nz; ++k)
        EXPECT_EQ(voxel(v, 1, 2, k), k < 3 ? stored(1, 2, k) - 1024.0 : stored(1, 2, k) * 0.5 - 1000.0);
}

TEST(Dicom, SeveralSeriesAreListedOrChosen) {
    Grid g;
    fs::path d = fresh_dir("two");
    fs::create_directories(d / "a");
    fs::create_directories(d / "b");
    write_series(d / "a", g, "1.2.826.0.1.3680043.9.7777.4");
    Grid other = g;
    other.origin += glm::dvec3(0, 0, 300);
    write_series(d / "b", other, "1.2.826.0.1.3680043.9.7777.5");
    for (const char* sub : {"a", "b"})
        for (const auto& f : fs::directory_iterator(d / sub)) fs::rename(f.path(), d / (std::string(sub) + f.path().filename().string()));
    fs::remove(d / "a");
    fs::remove(d / "b");
    std::string why = refusal(d.string());
    EXPECT_NE(why.find("2 series in this folder; choose one with volume.series"), std::string::npos) << why;
    EXPECT_NE(why.find("1.2.826.0.1.3680043.9.7777.4 (6 files, CT)"), std::string::npos) << why;
    EXPECT_NE(why.find("1.2.826.0.1.3680043.9.7777.5"), std::string::npos) << why;
    expect_grid(load_volume(d.string(), "1.2.826.0.1.3680043.9.7777.5"), other, 1, -1024);
    EXPECT_NE(refusal(d.string(), "9.9").find("volume.series: no series with UID 9.9"), std::string::npos);
}

TEST(Dicom, GeometryItCannotGridIsRefused) {
    Grid g;
    auto refused = [&](const std::string& name, auto position) {
        fs::path d = fresh_dir(name);
        write_series(d, g, "1.2.826.0.1.3680043.9.7777.6",
                     [](int) { return std::pair<std::string, std::string>("1", "0"); }, position);
        return refusal(d.string());
    };
    // Slice 4 0.1 mm further on: beyond the 0.01 mm + 1% of 1.25 mm a step may differ by.
    std::string why = refused("uneven", [&](int k) { return g.position(k) + (k >= 4 ? 0.1 : 0.0) * g.axes[2]; });
    EXPECT_NE(why.find("non-uniform spacing is not supported"), std::string::npos) << why;
    EXPECT_NE(why.find("(0020,0032) Image Position (Patient)"), std::string::npos) << why;
    // Each slice 0.2 mm further along the rows: a tilted gantry.
    why = refused("tilt", [&](int k) { return g.position(k) + 0.2 * k * g.axes[1]; });
    EXPECT_NE(why.find("gantry tilt"), std::string::npos) << why;
    why = refused("duplicate", [&](int k) { return g.position(std::min(k, 4)); });
    EXPECT_NE(why.find("at the same position"), std::string::npos) << why;
    // Within the tolerance (0.005 mm of rounding): read, the spacing the mean step, first to last.
    fs::path d = fresh_dir("jitter");
    write_series(d, g, "1.2.826.0.1.3680043.9.7777.7", [](int) { return std::pair<std::string, std::string>("1", "0"); },
                 [&](int k) { return g.position(k) + (k % 2 ? 0.005 : 0.0) * g.axes[2]; });
    EXPECT_NEAR(load_volume(d.string()).spacing.z, g.sz + 0.005 / (g.nz - 1), 1e-7);

    fs::path src = fresh_dir("single-source");
    write_series(src, g, "1.2.826.0.1.3680043.9.7777.10");
    fs::path one = fresh_dir("single") / "one.dcm";
    fs::copy_file(fs::directory_iterator(src)->path(), one);
    EXPECT_NE(refusal(one.string()).find("a single image, not a volume"), std::string::npos);
    EXPECT_NE(refusal(fresh_dir("empty").string()).find("no DICOM series in this folder"), std::string::npos);
}

// An Enhanced CT file: orientation and pixel spacing in the shared functional groups, each frame's
// position in its own, the frames stored out of order, a rescale in the shared groups.
TEST(Dicom, EnhancedMultiFrame) {
    Grid g;
    fs::path d = fresh_dir("enhanced");
    DcmDataset ds = image_header(g, "1.2.826.0.1.3680043.9.7777.8", "1.2.826.0.1.3680043.9.7777.8.1", kEnhancedCt);
    put(ds, DCM_NumberOfFrames, std::to_string(g.nz));
    DcmItem orientation, measures, transform, shared;
    put(orientation, DCM_ImageOrientationPatient, ds6(g.axes[0], g.axes[1]));
    put(measures, DCM_PixelSpacing, "0.7\\0.6");
    put(measures, DCM_SliceThickness, "5");
    put(transform, DCM_RescaleSlope, "2");
    put(transform, DCM_RescaleIntercept, "-1000");
    put(transform, DCM_RescaleType, "HU");
    put_sequence(shared, DCM_PlaneOrientationSequence, {orientation});
    put_sequence(shared, DCM_PixelMeasuresSequence, {measures});
    put_sequence(shared, DCM_PixelValueTransformationSequence, {transform});
    put_sequence(ds, DCM_SharedFunctionalGroupsSequence, {shared});
    const int order[] = {2, 5, 0, 3, 1, 4};
    std::vector<DcmItem> frames;
    std::vector<uint16_t> px;
    for (int f = 0; f < g.nz; ++f) {
        DcmItem position, frame;
        put(position, DCM_ImagePositionPatient, ds3(g.position(order[f])));
        put_sequence(frame, DCM_PlanePositionSequence, {position});
        frames.push_back(frame);
        for (int j = 0; j < g.ny; ++j)
            for (int i = 0; i < g.nx; ++i) px.push_back(stored(i, j, order[f]));
    }
    put_sequence(ds, DCM_PerFrameFunctionalGroupsSequence, frames);
    put_pixels(ds, px);
    write_dataset(d / "enhanced.dcm", ds);
    Volume v = load_volume((d / "enhanced.dcm").string());
    expect_grid(v, g, 2, -1000);
    EXPECT_EQ(voxel_type(v), VoxelType::Uint16);
}

// Every slice transcoded by DCMTK's encoders to a lossless compressed syntax reads back voxel for
// voxel; deflate is DCMTK's own stream encoding.
TEST(Dicom, CompressedTransferSyntaxes) {
    DcmRLEEncoderRegistration::registerCodecs();
    DJEncoderRegistration::registerCodecs();
    DJLSEncoderRegistration::registerCodecs();
    // Larger slices than the other tests': DCMTK 3.6.7's JPEG-LS encoder writes past its output
    // buffer (fixPaddingIfNecessary, seen with valgrind) when a frame's code stream is longer than
    // the raw frame, as it is for 5 x 4 pixels; it crashed the test on a fresh CI machine.
    Grid g;
    g.nx = 32;
    g.ny = 24;
    fs::path plain = fresh_dir("plain");
    write_series(plain, g, "1.2.826.0.1.3680043.9.7777.9");
    const std::pair<const char*, E_TransferSyntax> syntaxes[] = {{"rle", EXS_RLELossless},
                                                                 {"jpeg-lossless", EXS_JPEGProcess14SV1},
                                                                 {"jpeg-ls", EXS_JPEGLSLossless},
                                                                 {"deflate", EXS_DeflatedLittleEndianExplicit}};
    for (auto [name, ts] : syntaxes) {
        fs::path d = fresh_dir(name);
        for (const auto& f : fs::directory_iterator(plain)) {
            DcmFileFormat ff;
            ASSERT_TRUE(ff.loadFile(f.path().string().c_str()).good());
            if (DcmXfer(ts).isEncapsulated()) {
                ASSERT_TRUE(ff.getDataset()->chooseRepresentation(ts, nullptr).good()) << name;
            }
            ASSERT_TRUE(ff.saveFile((d / f.path().filename()).string().c_str(), ts).good()) << name;
        }
        expect_grid(load_volume(d.string()), g, 1, -1024);
    }
}

// A JPEG 2000 file, which DCMTK cannot decode, is refused by name of its transfer syntax.
TEST(Dicom, UndecodableTransferSyntaxIsRefused) {
    Grid g;
    fs::path d = fresh_dir("jpeg2000");
    for (int k = 0; k < 2; ++k) {
        DcmDataset ds = image_header(g, "1.2.826.0.1.3680043.9.7777.11", "1.2.826.0.1.3680043.9.7777.11." + std::to_string(k), kCtImage);
        put(ds, DCM_ImagePositionPatient, ds3(g.position(k)));
        put(ds, DCM_ImageOrientationPatient, ds6(g.axes[0], g.axes[1]));
        auto* sequence = new DcmPixelSequence(DcmTag(DCM_PixelSequenceTag));
        sequence->insert(new DcmPixelItem(DcmTag(DCM_Item, EVR_OB)));  // the empty offset table
        auto* fragment = new DcmPixelItem(DcmTag(DCM_Item, EVR_OB));
        Uint8 code[8] = {0xff, 0x4f, 0xff, 0x51, 0, 0, 0, 0};  // a J2K code stream's start, cut short
        ASSERT_TRUE(fragment->putUint8Array(code, sizeof code).good());
        sequence->insert(fragment);
        auto* pixels = new DcmPixelData(DCM_PixelData);
        pixels->putOriginalRepresentation(EXS_JPEG2000LosslessOnly, nullptr, sequence);
        ASSERT_TRUE(ds.insert(pixels, true).good());
        write_dataset(d / (std::to_string(k) + ".dcm"), ds, EXS_JPEG2000LosslessOnly);
    }
    std::string why = refusal(d.string());
    EXPECT_NE(why.find("JPEG 2000"), std::string::npos) << why;
    EXPECT_NE(why.find("cannot be decoded"), std::string::npos) << why;
}

TEST(Dicom, SharedMultiFrameFile) {
    const std::string path = SLICECAST_SOURCE_DIR "/../shared/data/dicom-emri-multiframe/emri_small.dcm";
    if (!fs::exists(path)) GTEST_SKIP() << path << " is absent";
    Volume v = load_volume(path);
    EXPECT_EQ(v.dims, glm::ivec3(64, 64, 10));
    EXPECT_EQ(v.voxel_type, "uint16");
    ValueRange r = value_range(v);
    EXPECT_EQ(r.min, 0);  // ../shared/data/README.md: 0...467
    EXPECT_EQ(r.max, 467);
    // No Pixel Spacing, orientation or positions in the file: 1 mm pixels, Spacing Between Slices
    // (1.2 mm) between frames, each said in a warning.
    EXPECT_EQ(v.spacing, glm::dvec3(1, 1, 1.2));
    EXPECT_EQ(v.warnings.size(), 3u);
}

// Real CT as a scanner would send it: the shared lung1 volume (512 x 512 x 48, HU) written as a
// series of signed 16-bit slices with Rescale Intercept -1024, in its own patient frame, read back
// voxel for voxel and placed where the NRRD puts it.
TEST(Dicom, SharedCtAsASeriesReadsBackAsTheNrrd) {
    const std::string nrrd = SLICECAST_SOURCE_DIR "/../shared/data/ct-lung1-hu/lung1_image.nrrd";
    if (!fs::exists(nrrd)) GTEST_SKIP() << nrrd << " is absent";
    Volume ct = load_volume(nrrd);
    fs::path d = fresh_dir("lung1");
    const glm::dvec3 origin = patient_origin(ct);
    const size_t per = size_t(ct.dims.x) * ct.dims.y;
    for (int k = 0; k < ct.dims.z; ++k) {
        DcmDataset ds;
        put(ds, DCM_SOPClassUID, kCtImage);
        put(ds, DCM_SOPInstanceUID, "1.2.826.0.1.3680043.9.7777.20." + std::to_string(k + 1));
        put(ds, DCM_Modality, "CT");
        put(ds, DCM_SeriesInstanceUID, "1.2.826.0.1.3680043.9.7777.20");
        put_us(ds, DCM_SamplesPerPixel, 1);
        put(ds, DCM_PhotometricInterpretation, "MONOCHROME2");
        put_us(ds, DCM_Rows, uint16_t(ct.dims.y));
        put_us(ds, DCM_Columns, uint16_t(ct.dims.x));
        put_us(ds, DCM_BitsAllocated, 16);
        put_us(ds, DCM_BitsStored, 16);
        put_us(ds, DCM_HighBit, 15);
        put_us(ds, DCM_PixelRepresentation, 1);
        put(ds, DCM_RescaleIntercept, "-1024");
        put(ds, DCM_RescaleSlope, "1");
        put(ds, DCM_ImagePositionPatient, ds3(origin + double(k) * ct.spacing.z * ct.direction[2]));
        put(ds, DCM_ImageOrientationPatient, ds6(ct.direction[0], ct.direction[1]));
        char spacing[64];
        std::snprintf(spacing, sizeof spacing, "%.10g\\%.10g", ct.spacing.y, ct.spacing.x);
        put(ds, DCM_PixelSpacing, spacing);
        // Signed values in OW words: the same bits as their two's-complement uint16.
        std::vector<uint16_t> px(per);
        for (size_t n = 0; n < per; ++n) px[n] = uint16_t(int16_t(voxel_value(ct, size_t(k) * per + n) + 1024));
        put_pixels(ds, px);
        write_dataset(d / ("slice" + std::to_string(ct.dims.z - k) + ".dcm"), ds);
    }
    Volume v = load_volume(d.string());
    ASSERT_EQ(v.dims, ct.dims);
    EXPECT_EQ(voxel_type(v), VoxelType::Int16);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(v.spacing[a], ct.spacing[a], 1e-8) << a;
    EXPECT_LT(glm::length(v.centre - ct.centre), 1e-6);
    for (int c = 0; c < 3; ++c) EXPECT_LT(glm::length(v.direction[c] - ct.direction[c]), 1e-9) << c;
    size_t differ = 0;
    for (size_t n = 0; n < voxel_count(ct); ++n) differ += voxel_value(v, n) != voxel_value(ct, n);
    EXPECT_EQ(differ, 0u);
}
