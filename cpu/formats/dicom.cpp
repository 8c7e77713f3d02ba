// DICOM reader on DCMTK (docs/FORMATS.md, "DICOM"): a folder holding one series of single-frame
// images, or one file with many frames (Enhanced CT/MR, or a classic multi-frame image). DCMTK
// parses the files and decodes the pixel data (uncompressed, deflate, RLE, JPEG and JPEG-LS; not
// JPEG 2000, which free DCMTK has no decoder for); the geometry is read here, from the attributes
// of DICOM PS3.3 C.7.6.2 (Image Plane) and C.7.6.16 (Multi-frame Functional Groups).
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include <dcmtk/dcmdata/dcdeftag.h>
#include <dcmtk/dcmdata/dcfilefo.h>
#include <dcmtk/dcmdata/dcrledrg.h>
#include <dcmtk/dcmdata/dcxfer.h>
#include <dcmtk/dcmjpeg/djdecode.h>
#include <dcmtk/dcmjpls/djdecode.h>
#include <dcmtk/oflog/oflog.h>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>

namespace sc {
namespace {

// The pixel bytes are read in the host's order as DCMTK holds them (little endian here).
static_assert(std::endian::native == std::endian::little);

std::string tag_name(const DcmTagKey& t) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "(%04x,%04x)", t.getGroup(), t.getElement());
    return buf + (" " + std::string(DcmTag(t).getTagName()));
}

// The text of an element, all its values joined by backslashes; "" when absent or empty.
std::string text(DcmItem* item, const DcmTagKey& t) {
    OFString s;
    if (!item || item->findAndGetOFStringArray(t, s).bad()) return "";
    return trim(std::string(s.c_str()));
}

// The numbers of a DS or IS element; empty when absent.
std::vector<double> numbers(DcmItem* item, const DcmTagKey& t, const std::string& where) {
    std::string s = text(item, t);
    std::replace(s.begin(), s.end(), '\\', ' ');
    auto v = parse_numbers(s, where + ": " + tag_name(t));
    for (double x : v)
        if (!std::isfinite(x)) fail(where + ": " + tag_name(t), "not a finite number");
    return v;
}

unsigned short_value(DcmItem* item, const DcmTagKey& t, const std::string& where) {
    Uint16 u = 0;
    if (item->findAndGetUint16(t, u).bad()) fail(where, tag_name(t) + ": missing");
    return u;
}

// Item `index` (from 0) of sequence `seq` in `item`, or null.
DcmItem* sequence_item(DcmItem* item, const DcmTagKey& seq, long index = 0) {
    DcmItem* out = nullptr;
    if (!item || item->findAndGetSequenceItem(seq, out, index).bad()) return nullptr;
    return out;
}

// Looks `tag` up in the functional-group sequence `seq` of a frame, then of the shared groups,
// then at the top level (C.7.6.16: per-frame overrides shared, which replaces the classic one).
std::vector<double> grouped(DcmItem* frame, DcmItem* shared, DcmItem* top, const DcmTagKey& seq,
                            const DcmTagKey& tag, const std::string& where) {
    for (DcmItem* g : {frame, shared})
        if (DcmItem* in = sequence_item(g, seq); in && in->tagExists(tag)) return numbers(in, tag, where);
    return numbers(top, tag, where);
}

// One image plane: where it lies, how its pixels are spaced and rescaled, and which frame of
// which file holds its pixels.
struct Plane {
    std::string where;  // file, and frame for a multi-frame image
    std::optional<glm::dvec3> position;
    std::vector<double> orientation, pixel_spacing;  // 6 and 2 values, or empty
    double slope = 1, intercept = 0;
    size_t file = 0, frame = 0;
};

// What one file's header says about its pixels.
struct ImageFile {
    std::string path;
    unsigned columns = 0, rows = 0, frames = 1, bits_allocated = 0, bits_stored = 0;
    bool is_signed = false;
    double slice_spacing = 0;  // Spacing Between Slices (or Slice Thickness), for frames without positions
    std::optional<glm::dvec3> position;  // the classic Image Position (Patient), of the first frame
};

void quiet_and_register_codecs() {
    static bool done = [] {
        // DCMTK logs warnings to stderr; the failures below say what matters, once.
        OFLog::configure(OFLogger::FATAL_LOG_LEVEL);
        DJDecoderRegistration::registerCodecs();
        DJLSDecoderRegistration::registerCodecs();
        DcmRLEDecoderRegistration::registerCodecs();
        return true;
    }();
    (void)done;
}

// Reads `path`; with `headers_only`, values over 4 KiB (the pixel data) stay on disk.
std::unique_ptr<DcmFileFormat> read_dicom(const std::string& path, bool headers_only) {
    auto ff = std::make_unique<DcmFileFormat>();
    OFCondition c = ff->loadFile(path.c_str(), EXS_Unknown, EGL_noChange, headers_only ? 4096 : DCM_MaxReadLength);
    if (c.bad()) fail(path, std::string("not a DICOM image DCMTK can read (") + c.text() + ")");
    return ff;
}

// The header of one file and its planes, appended to `files` and `planes`.
void read_header(const std::string& path, std::vector<ImageFile>& files, std::vector<Plane>& planes) {
    auto ff = read_dicom(path, true);
    DcmDataset* ds = ff->getDataset();
    if (!ds->tagExists(DCM_PixelData)) fail(path, "not a DICOM image: no (7fe0,0010) Pixel Data");
    ImageFile f;
    f.path = path;
    if (unsigned spp = short_value(ds, DCM_SamplesPerPixel, path); spp != 1)
        fail(path, tag_name(DCM_SamplesPerPixel) + ": only single-channel (grey) images are supported, got " + std::to_string(spp));
    f.columns = short_value(ds, DCM_Columns, path);
    f.rows = short_value(ds, DCM_Rows, path);
    f.bits_allocated = short_value(ds, DCM_BitsAllocated, path);
    f.bits_stored = short_value(ds, DCM_BitsStored, path);
    f.is_signed = short_value(ds, DCM_PixelRepresentation, path) == 1;
    if (f.bits_allocated != 8 && f.bits_allocated != 16 && f.bits_allocated != 32)
        fail(path, tag_name(DCM_BitsAllocated) + ": " + std::to_string(f.bits_allocated) + " is not supported (8, 16 or 32)");
    if (f.bits_stored == 0 || f.bits_stored > f.bits_allocated)
        fail(path, tag_name(DCM_BitsStored) + ": must be 1 to Bits Allocated (" + std::to_string(f.bits_allocated) + ")");
    if (f.columns == 0 || f.rows == 0) fail(path, tag_name(DCM_Rows) + ", " + tag_name(DCM_Columns) + ": must be positive");
    if (auto n = numbers(ds, DCM_NumberOfFrames, path); !n.empty()) {
        if (n.size() != 1 || n[0] < 1 || n[0] != std::floor(n[0]) || n[0] > 1e6)
            fail(path, tag_name(DCM_NumberOfFrames) + ": must be a positive whole number");
        f.frames = unsigned(n[0]);
    }
    // Before anything is made per frame: the file's voxels must fit the memory budget.
    checked_voxel_count(glm::ivec3(int(f.columns), int(f.rows), int(f.frames)), path, f.bits_allocated / 8);
    DcmItem* shared = sequence_item(ds, DCM_SharedFunctionalGroupsSequence);
    for (const DcmTagKey& t : {DCM_SpacingBetweenSlices, DCM_SliceThickness}) {
        auto s = grouped(nullptr, shared, ds, DCM_PixelMeasuresSequence, t, path);
        if (f.slice_spacing == 0 && s.size() == 1 && s[0] > 0) f.slice_spacing = s[0];
    }
    if (auto pos = numbers(ds, DCM_ImagePositionPatient, path); pos.size() == 3) f.position = glm::dvec3(pos[0], pos[1], pos[2]);
    for (unsigned k = 0; k < f.frames; ++k) {
        DcmItem* frame = sequence_item(ds, DCM_PerFrameFunctionalGroupsSequence, long(k));
        Plane p;
        p.where = f.frames > 1 ? path + " frame " + std::to_string(k + 1) : path;
        auto pos = grouped(frame, shared, ds, DCM_PlanePositionSequence, DCM_ImagePositionPatient, p.where);
        if (pos.size() == 3 && (f.frames == 1 || frame)) p.position = glm::dvec3(pos[0], pos[1], pos[2]);
        p.orientation = grouped(frame, shared, ds, DCM_PlaneOrientationSequence, DCM_ImageOrientationPatient, p.where);
        p.pixel_spacing = grouped(frame, shared, ds, DCM_PixelMeasuresSequence, DCM_PixelSpacing, p.where);
        auto slope = grouped(frame, shared, ds, DCM_PixelValueTransformationSequence, DCM_RescaleSlope, p.where);
        auto intercept = grouped(frame, shared, ds, DCM_PixelValueTransformationSequence, DCM_RescaleIntercept, p.where);
        if (!slope.empty()) p.slope = slope[0];
        if (!intercept.empty()) p.intercept = intercept[0];
        if (p.slope == 0) fail(p.where, tag_name(DCM_RescaleSlope) + ": must not be 0");
        p.file = files.size();
        p.frame = k;
        planes.push_back(p);
    }
    files.push_back(f);
}

bool has_dicm_magic(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    char magic[132] = {};
    return in.read(magic, sizeof magic) && std::memcmp(magic + 128, "DICM", 4) == 0;
}

// The files of the series in `folder` (the one whose UID is `series`, or the only one). Files
// that are not DICOM are passed over; a file with DICOM's "DICM" that cannot be read is an error.
std::vector<std::string> series_files(const std::string& folder, const std::string& series) {
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(folder))
        if (e.is_regular_file()) names.push_back(e.path().string());
    std::sort(names.begin(), names.end());
    std::map<std::string, std::vector<std::string>> by_uid;
    std::map<std::string, std::string> label;
    for (const std::string& f : names) {
        DcmFileFormat ff;
        if (ff.loadFileUntilTag(f.c_str(), EXS_Unknown, EGL_noChange, 4096, ERM_autoDetect, DCM_PixelData).bad()) {
            if (has_dicm_magic(f)) read_dicom(f, true);  // throws, saying why
            continue;
        }
        DcmDataset* ds = ff.getDataset();
        std::string uid = text(ds, DCM_SeriesInstanceUID);
        if (uid.empty()) continue;
        by_uid[uid].push_back(f);
        std::string desc = text(ds, DCM_SeriesDescription);
        label[uid] = text(ds, DCM_Modality) + (desc.empty() ? "" : " '" + desc + "'");
    }
    if (by_uid.empty()) fail(folder, "no DICOM series in this folder (no file with a Series Instance UID)");
    if (!series.empty()) {
        auto it = by_uid.find(series);
        if (it == by_uid.end()) fail(folder, "volume.series: no series with UID " + series + " in this folder");
        return it->second;
    }
    if (by_uid.size() > 1) {
        std::string list;
        for (auto& [uid, files] : by_uid)
            list += (list.empty() ? "" : ", ") + uid + " (" + std::to_string(files.size()) + " files" +
                    (label[uid].empty() ? "" : ", " + label[uid]) + ")";
        fail(folder, std::to_string(by_uid.size()) + " series in this folder; choose one with volume.series: " + list);
    }
    return by_uid.begin()->second;
}

// The decoded pixel bytes of `f` (every frame), uncompressed by DCMTK's codecs where needed.
// `keep` holds the parsed file the bytes belong to.
const uint8_t* decoded_pixels(const ImageFile& f, std::unique_ptr<DcmFileFormat>& keep) {
    keep = read_dicom(f.path, false);
    DcmDataset* ds = keep->getDataset();
    const E_TransferSyntax original = ds->getOriginalXfer();
    if (DcmXfer(original).isEncapsulated() &&
        (ds->chooseRepresentation(EXS_LittleEndianExplicit, nullptr).bad() || !ds->canWriteXfer(EXS_LittleEndianExplicit)))
        fail(f.path, std::string("pixel data: transfer syntax ") + DcmXfer(original).getXferName() +
                         " cannot be decoded (DCMTK decodes RLE, JPEG and JPEG-LS; not JPEG 2000)");
    DcmElement* px = nullptr;
    if (ds->findAndGetElement(DCM_PixelData, px).bad() || !px) fail(f.path, "(7fe0,0010) Pixel Data: missing");
    const size_t want = size_t(f.columns) * f.rows * f.frames * (f.bits_allocated / 8);
    if (px->getLength() < want)
        fail(f.path, "(7fe0,0010) Pixel Data: " + std::to_string(px->getLength()) + " bytes, fewer than the " +
                         std::to_string(want) + " its rows, columns, frames and bits allocated need");
    Uint8* bytes = nullptr;
    if (px->getUint8Array(bytes).bad() || !bytes) {
        Uint16* words = nullptr;  // OW: words in host order, so little-endian bytes here
        if (px->getUint16Array(words).bad() || !words) fail(f.path, "(7fe0,0010) Pixel Data: could not be read");
        bytes = reinterpret_cast<Uint8*>(words);
    }
    return bytes;
}

// Stored values of one frame, widened to T with the image's bits-stored masking or sign extension.
template <class Stored, class T>
void copy_frame(const ImageFile& f, const uint8_t* bytes, size_t frame, T* out, double slope, double intercept, bool rescale) {
    const size_t n = size_t(f.columns) * f.rows;
    const unsigned bits = f.bits_stored, width = 8 * sizeof(Stored);
    for (size_t i = 0; i < n; ++i) {
        // Bits above Bits Stored may hold overlays or garbage (PS3.5 8.1.1): drop them, and
        // sign-extend a signed value from its top stored bit.
        using U = std::make_unsigned_t<Stored>;
        U u;
        std::memcpy(&u, bytes + (frame * n + i) * sizeof(Stored), sizeof u);
        if (bits < width) {
            const U mask = U((U(1) << bits) - 1);
            u &= mask;
            if (std::is_signed_v<Stored> && (u >> (bits - 1)) & 1u) u |= U(~mask);
        }
        Stored s = Stored(u);
        out[i] = rescale ? T(s * slope + intercept) : T(s);
    }
}

// Calls use.template operator()<Stored>() with the type the file's samples are stored in (Bits
// Allocated 8, 16 or 32, as read_header checks, and Pixel Representation).
template <class F>
void with_stored_type(const ImageFile& f, F&& use) {
    switch (int(f.bits_allocated) * (f.is_signed ? -1 : 1)) {
        case 8: use.template operator()<uint8_t>(); break;
        case -8: use.template operator()<int8_t>(); break;
        case 16: use.template operator()<uint16_t>(); break;
        case -16: use.template operator()<int16_t>(); break;
        case 32: use.template operator()<uint32_t>(); break;
        default: use.template operator()<int32_t>(); break;
    }
}

}  // namespace

DicomPlane load_dicom_plane(const std::string& path) {
    quiet_and_register_codecs();
    std::vector<ImageFile> files;
    std::vector<Plane> planes;
    read_header(path, files, planes);
    const ImageFile& f = files[0];
    if (f.frames != 1) fail(path, tag_name(DCM_NumberOfFrames) + ": an X-ray image has one frame, this file " + std::to_string(f.frames));
    std::unique_ptr<DcmFileFormat> keep;
    const uint8_t* bytes = decoded_pixels(f, keep);
    DicomPlane out;
    out.width = int(f.columns), out.height = int(f.rows);
    out.values.resize(size_t(f.columns) * f.rows);
    const Plane& p = planes[0];
    with_stored_type(f, [&]<class Stored>() { copy_frame<Stored>(f, bytes, 0, out.values.data(), p.slope, p.intercept, true); });
    DcmDataset* ds = keep->getDataset();
    out.intensity_relationship = text(ds, DCM_PixelIntensityRelationship);
    out.photometric = text(ds, DCM_PhotometricInterpretation);
    if (Sint16 sign = 0; ds->findAndGetSint16(DCM_PixelIntensityRelationshipSign, sign).good()) {  // SS, not a number string
        if (sign != 1 && sign != -1) fail(path, tag_name(DCM_PixelIntensityRelationshipSign) + ": must be 1 or -1");
        out.intensity_sign = sign;
    }
    return out;
}

bool is_dicom(const std::string& path) {
    std::error_code ec;
    return std::filesystem::is_directory(path, ec) || has_dicm_magic(path);
}

Volume load_dicom(const std::string& path, const std::string& series) {
    quiet_and_register_codecs();
    std::error_code ec;
    const bool folder = std::filesystem::is_directory(path, ec);
    if (!folder && !series.empty()) fail(path, "volume.series: only for a folder of DICOM files");
    std::vector<ImageFile> files;
    std::vector<Plane> planes;
    for (const std::string& f : folder ? series_files(path, series) : std::vector<std::string>{path})
        read_header(f, files, planes);
    const ImageFile& first = files[0];
    for (const ImageFile& f : files) {
        if (f.columns != first.columns || f.rows != first.rows)
            fail(f.path, "(0028,0010) Rows, (0028,0011) Columns: " + std::to_string(f.columns) + " x " + std::to_string(f.rows) +
                             " differs from " + std::to_string(first.columns) + " x " + std::to_string(first.rows) + " in " + first.path);
        if (f.bits_allocated != first.bits_allocated || f.bits_stored != first.bits_stored || f.is_signed != first.is_signed)
            fail(f.path, "(0028,0100) Bits Allocated, (0028,0101) Bits Stored, (0028,0103) Pixel Representation: differ from the series' first file " + first.path);
    }
    if (planes.size() < 2)
        fail(path, folder ? "the series holds a single image, not a volume"
                          : "a single image, not a volume: name the folder that holds its series");

    Volume v;
    v.source = path;
    v.dims = glm::ivec3(int(first.columns), int(first.rows), int(planes.size()));

    // Orientation: the same for every plane (to DS precision), else the series is not one grid.
    std::vector<double> iop = planes[0].orientation;
    glm::dvec3 row(1, 0, 0), col(0, 1, 0);
    if (iop.size() == 6) {
        row = {iop[0], iop[1], iop[2]};
        col = {iop[3], iop[4], iop[5]};
    } else if (iop.empty()) {
        v.warnings.push_back("no (0020,0037) Image Orientation (Patient); the axes taken as the patient axes");
    } else {
        fail(planes[0].where, "(0020,0037) Image Orientation (Patient): needs 6 numbers");
    }
    for (const Plane& p : planes) {
        bool same = p.orientation.size() == iop.size();
        for (size_t i = 0; same && i < iop.size(); ++i) same = std::abs(p.orientation[i] - iop[i]) <= 1e-4;
        if (!same) fail(p.where, "(0020,0037) Image Orientation (Patient): differs from " + planes[0].where + "'s");
    }
    if (glm::length(row) < 1e-6 || glm::length(col) < 1e-6)
        fail(planes[0].where, "(0020,0037) Image Orientation (Patient): a zero direction");
    row = glm::normalize(row);
    col = glm::normalize(col);
    glm::dvec3 normal = glm::cross(row, col);
    if (std::abs(glm::dot(row, col)) > 1e-3 || glm::length(normal) < 1e-6)
        fail(planes[0].where, "(0020,0037) Image Orientation (Patient): row and column directions are not perpendicular");
    normal = glm::normalize(normal);

    // Pixel Spacing is (between rows, between columns) = (y, x) (PS3.3 10.7.1.3).
    auto ps = planes[0].pixel_spacing;
    if (ps.size() == 2) {
        if (!(ps[0] > 0 && ps[1] > 0)) fail(planes[0].where, "(0028,0030) Pixel Spacing: each must be positive");
        v.spacing.x = ps[1];
        v.spacing.y = ps[0];
    } else if (ps.empty()) {
        v.warnings.push_back("no (0028,0030) Pixel Spacing; 1 mm taken between pixels");
    } else {
        fail(planes[0].where, "(0028,0030) Pixel Spacing: needs 2 numbers");
    }
    for (const Plane& p : planes)
        if (p.pixel_spacing != ps) fail(p.where, "(0028,0030) Pixel Spacing: differs from " + planes[0].where + "'s");

    // Slices in order along the normal; the spacing from their positions, not Slice Thickness.
    bool positioned = std::all_of(planes.begin(), planes.end(), [](const Plane& p) { return p.position.has_value(); });
    glm::dvec3 origin(0.0);
    if (positioned) {
        std::stable_sort(planes.begin(), planes.end(), [&](const Plane& a, const Plane& b) {
            return glm::dot(*a.position, normal) < glm::dot(*b.position, normal);
        });
        const double along = glm::dot(*planes.back().position - *planes.front().position, normal);
        const double spacing = along / double(planes.size() - 1);
        // A step may differ from the mean by 0.01 mm and 1% of it (positions are decimal strings
        // rounded by the scanner); the same bound holds the part of a step across the normal.
        const double tolerance = 0.01 + 0.01 * spacing;
        for (size_t k = 0; k + 1 < planes.size(); ++k)
            if (glm::dot(*planes[k + 1].position - *planes[k].position, normal) < 1e-3)
                fail(planes[k + 1].where, "(0020,0032) Image Position (Patient): at the same position as " + planes[k].where +
                                              " (two images of one slice: several acquisitions or echoes in one series?)");
        for (size_t k = 0; k + 1 < planes.size(); ++k) {
            glm::dvec3 step = *planes[k + 1].position - *planes[k].position;
            double s = glm::dot(step, normal);
            if (std::abs(s - spacing) > tolerance)
                fail(planes[k + 1].where, "(0020,0032) Image Position (Patient): slice spacing " + std::to_string(s) +
                                              " mm differs from the series' mean " + std::to_string(spacing) +
                                              " mm; non-uniform spacing is not supported");
            if (glm::length(step - s * normal) > tolerance)
                fail(planes[k + 1].where, "(0020,0032) Image Position (Patient): the slices step across their normal by " +
                                              std::to_string(glm::length(step - s * normal)) +
                                              " mm (gantry tilt or a sheared grid), which is not supported");
        }
        v.spacing.z = spacing;
        origin = *planes.front().position;
    } else {
        // A multi-frame image without per-frame positions: frames in stored order.
        if (files.size() > 1) fail(planes[0].where, "(0020,0032) Image Position (Patient): missing, so the slices cannot be ordered");
        v.spacing.z = first.slice_spacing > 0 ? first.slice_spacing : 1.0;
        origin = first.position.value_or(glm::dvec3(0.0));
        v.warnings.push_back(std::string("no per-frame (0020,0032) Image Position (Patient); frames taken in stored order, ") +
                             (first.slice_spacing > 0 ? "spaced by (0018,0088) Spacing Between Slices or (0018,0050) Slice Thickness"
                                                      : "1 mm apart"));
    }
    set_patient_frame(v, origin, glm::dmat3(row, col, normal), path + ": (0020,0037) Image Orientation (Patient)");

    // Voxels: kept in the stored type with one Rescale Slope and Intercept as the volume's scale
    // and offset; float32 with the rescale applied when they differ between slices. Each file is
    // decoded once, its frames copied to their slices, and released before the next.
    const bool uniform = std::all_of(planes.begin(), planes.end(), [&](const Plane& p) {
        return p.slope == planes[0].slope && p.intercept == planes[0].intercept;
    });
    checked_voxel_count(v.dims, path, uniform && first.bits_allocated < 32 ? first.bits_allocated / 8 : sizeof(float));
    std::vector<std::vector<std::pair<size_t, size_t>>> slices_of(files.size());  // (frame, slice) per file
    for (size_t k = 0; k < planes.size(); ++k) slices_of[planes[k].file].push_back({planes[k].frame, k});
    const size_t per = size_t(first.columns) * first.rows;
    auto fill = [&]<class Stored, class T>(std::vector<T>& out, bool rescale) {
        out.resize(per * planes.size());
        for (size_t b = 0; b < files.size(); ++b) {
            std::unique_ptr<DcmFileFormat> keep;
            const uint8_t* bytes = decoded_pixels(files[b], keep);
            for (auto [frame, k] : slices_of[b])
                copy_frame<Stored>(files[b], bytes, frame, out.data() + k * per, planes[k].slope, planes[k].intercept, rescale);
        }
    };
    auto as_float = [&]<class Stored>() {
        std::vector<float> out;
        fill.template operator()<Stored>(out, true);
        v.voxels = std::move(out);
        v.voxel_type = "float32";
    };
    auto as_stored = [&]<class Stored>() {
        if (!uniform) return as_float.template operator()<Stored>();
        std::vector<Stored> out;
        fill.template operator()<Stored>(out, false);
        v.voxels = std::move(out);
        v.voxel_type = kept_type_name(voxel_type(v));
        v.scale = planes[0].slope;
        v.offset = planes[0].intercept;
    };
    // 32-bit samples become float32 (the volume keeps no 32-bit integers; docs/FORMATS.md).
    with_stored_type(first, [&]<class Stored>() {
        if constexpr (sizeof(Stored) == 4) as_float.template operator()<Stored>();
        else as_stored.template operator()<Stored>();
    });
    if (!uniform) v.warnings.push_back("Rescale Slope/Intercept differ between slices; voxels rescaled to float32");
    return v;
}

}  // namespace sc
