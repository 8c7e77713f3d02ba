// The registration's target images (cpu/target.h): L from an L channel, -ln I from an I channel
// or a single 16-bit channel, DICOM radiographs, invalid where there is no signal, and the refusals.
#include "cpu/error.h"
#include "cpu/image.h"
#include "cpu/target.h"
#include <OpenImageIO/imageio.h>
#include <dcmtk/dcmdata/dcdeftag.h>
#include <dcmtk/dcmdata/dcfilefo.h>
#include <dcmtk/dcmdata/dcuid.h>
#include <gtest/gtest.h>
#include <cmath>
#include <filesystem>

using namespace sc;

namespace {
std::string scratch(const std::string& name) { return (std::filesystem::temp_directory_path() / ("slicecast-target-" + name)).string(); }

// read_target(path) must refuse with a message holding `why`.
void expect_refused(const std::string& path, const std::string& why) {
    try {
        read_target(path);
        ADD_FAILURE() << path << " was read; expected: " << why;
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
}
}  // namespace

TEST(Target, ReadsLineIntegralsFromEveryKind) {
    // slicecast's own X-ray EXR: L and I; L is taken as stored.
    Image x = make_image(3, 2, {"L", "I"});
    for (int p = 0; p < 6; ++p) x.pixels[size_t(2 * p)] = 0.5f * float(p), x.pixels[size_t(2 * p + 1)] = std::exp(-0.5f * float(p));
    write_exr(x, scratch("l.exr"));
    Target a = read_target(scratch("l.exr"));
    ASSERT_EQ(a.width, 3);
    ASSERT_EQ(a.height, 2);
    for (int p = 0; p < 6; ++p) EXPECT_FLOAT_EQ(a.line_integral[size_t(p)], 0.5f * float(p));
    EXPECT_EQ(a.valid_count, 6u);
    // An I channel alone: L = -ln I, and I = 0 is no signal.
    Image i = make_image(3, 1, {"I"});
    i.pixels = {1.0f, 0.25f, 0.0f};
    write_exr(i, scratch("i.exr"));
    Target b = read_target(scratch("i.exr"));
    EXPECT_FLOAT_EQ(b.line_integral[0], 0.0f);
    EXPECT_NEAR(b.line_integral[1], std::log(4.0), 1e-6);
    EXPECT_EQ(b.valid[2], 0);
    EXPECT_EQ(b.valid_count, 2u);
    // A 16-bit PNG: the intensity at full scale 65535.
    const std::string png = scratch("d.png");
    auto out = OIIO::ImageOutput::create(png);
    ASSERT_TRUE(out);
    OIIO::ImageSpec spec(2, 1, 1, OIIO::TypeDesc::UINT16);
    const uint16_t px[2] = {65535, 16384};
    ASSERT_TRUE(out->open(png, spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT16, px));
    out->close();
    Target c = read_target(png);
    EXPECT_NEAR(c.line_integral[0], 0.0, 1e-6);
    EXPECT_NEAR(c.line_integral[1], -std::log(16384.0 / 65535.0), 1e-5);
    for (const char* f : {"l.exr", "i.exr", "d.png"}) std::filesystem::remove(scratch(f));
}

TEST(Target, RefusesWhatIsNoTarget) {
    expect_refused(scratch("missing.exr"), "no such file");
    Image rgb = make_image(2, 2, {"R", "G", "B", "A"});
    write_exr(rgb, scratch("rgb.exr"));
    expect_refused(scratch("rgb.exr"), "channels: needs an L or I channel");  // four channels, no L or I
    Image dark = make_image(2, 2, {"I"});  // every intensity 0
    write_exr(dark, scratch("dark.exr"));
    expect_refused(scratch("dark.exr"), "no valid pixel");
    for (const char* f : {"rgb.exr", "dark.exr"}) std::filesystem::remove(scratch(f));
}

namespace {

// A 4 x 2 DX image of 16-bit values 0, 100, ..., 700 with the given relationship and sign
// (empty: left out), photometric interpretation and frames.
std::string dicom_radiograph(const std::string& name, const char* relationship, int sign, const char* photometric = "MONOCHROME2",
                             int frames = 1) {
    DcmFileFormat ff;
    DcmDataset& ds = *ff.getDataset();
    auto put = [&](const DcmTagKey& t, const std::string& v) { EXPECT_TRUE(ds.putAndInsertString(t, v.c_str()).good()); };
    put(DCM_SOPClassUID, UID_DigitalXRayImageStorageForPresentation);
    put(DCM_SOPInstanceUID, "1.2.826.0.1.3680043.9.7777.9.1");
    put(DCM_Modality, "DX");
    put(DCM_PhotometricInterpretation, photometric);
    EXPECT_TRUE(ds.putAndInsertUint16(DCM_SamplesPerPixel, 1).good());
    EXPECT_TRUE(ds.putAndInsertUint16(DCM_Rows, 2).good());
    EXPECT_TRUE(ds.putAndInsertUint16(DCM_Columns, 4).good());
    EXPECT_TRUE(ds.putAndInsertUint16(DCM_BitsAllocated, 16).good());
    EXPECT_TRUE(ds.putAndInsertUint16(DCM_BitsStored, 16).good());
    EXPECT_TRUE(ds.putAndInsertUint16(DCM_HighBit, 15).good());
    EXPECT_TRUE(ds.putAndInsertUint16(DCM_PixelRepresentation, 0).good());
    if (frames > 1) put(DCM_NumberOfFrames, std::to_string(frames));
    if (relationship) {
        put(DCM_PixelIntensityRelationship, relationship);
        EXPECT_TRUE(ds.putAndInsertSint16(DCM_PixelIntensityRelationshipSign, Sint16(sign)).good());
    }
    std::vector<uint16_t> px;
    for (int f = 0; f < frames; ++f)
        for (int i = 0; i < 8; ++i) px.push_back(uint16_t(100 * i));
    EXPECT_TRUE(ds.putAndInsertUint16Array(DCM_PixelData, px.data(), unsigned(px.size())).good());
    const std::string path = scratch(name + ".dcm");
    EXPECT_TRUE(ff.saveFile(path.c_str(), EXS_LittleEndianExplicit).good());
    return path;
}

std::vector<float> line_integrals(const std::string& path) { return read_target(path).line_integral; }

}  // namespace

// DICOM radiographs (PS3.3 C.8.11.3): LIN values are I (L = -ln value, 0 no signal); LOG values
// are L up to a gain and an offset, falling as I rises where the sign is +1; without the
// relationship a display image's attenuation is white (MONOCHROME2) or black (MONOCHROME1).
TEST(Target, ReadsDicomRadiographs) {
    const Target lin = read_target(dicom_radiograph("lin", "LIN", 1));
    ASSERT_EQ(lin.width, 4);
    ASSERT_EQ(lin.height, 2);
    EXPECT_EQ(lin.valid[0], 0);
    EXPECT_EQ(lin.valid_count, 7u);
    EXPECT_FLOAT_EQ(lin.line_integral[3], -std::log(300.0f));
    EXPECT_FLOAT_EQ(line_integrals(dicom_radiograph("log", "LOG", 1))[5], -500.0f);
    EXPECT_FLOAT_EQ(line_integrals(dicom_radiograph("log-minus", "LOG", -1))[5], 500.0f);
    EXPECT_FLOAT_EQ(line_integrals(dicom_radiograph("mono2", nullptr, 1))[2], 200.0f);
    EXPECT_FLOAT_EQ(line_integrals(dicom_radiograph("mono1", nullptr, 1, "MONOCHROME1"))[2], -200.0f);
    expect_refused(dicom_radiograph("lin-minus", "LIN", -1), "-1 with LIN");
    expect_refused(dicom_radiograph("odd", "SQRT", 1), "'SQRT' is not LIN or LOG");
    expect_refused(dicom_radiograph("colour", nullptr, 1, "PALETTE COLOR"), "MONOCHROME1 or MONOCHROME2");
    expect_refused(dicom_radiograph("frames", "LOG", 1, "MONOCHROME2", 2), "an X-ray image has one frame");
}
