// NIfTI-1 reader (single-file .nii and .nii.gz): https://nifti.nimh.nih.gov/nifti-1/ (nifti1.h).
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include "cpu/io.h"
#include <zlib.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <bit>

namespace sc {
namespace {

std::string read_gzip_file(const std::string& path) {
    gzFile f = gzopen(path.c_str(), "rb");
    if (!f) fail(path, std::string("cannot open: ") + std::strerror(errno));
    std::string out;
    char buf[1 << 16];
    int n;
    while ((n = gzread(f, buf, sizeof buf)) > 0) out.append(buf, size_t(n));
    int err = 0;
    std::string msg = gzerror(f, &err);  // copied: gzclose frees the message
    gzclose(f);
    if (n < 0 || (err != Z_OK && err != Z_STREAM_END)) fail(path, "gzip data is corrupt (" + msg + ")");
    return out;
}

struct Reader {
    const std::string& bytes;
    bool swap;
    template <class T>
    T at(size_t offset) const { return load_value<T>(bytes.data() + offset, swap); }
};

const char* datatype_name(int code) {
    switch (code) {
        case 2: return "uint8";
        case 4: return "int16";
        case 8: return "int32";
        case 16: return "float32";
        case 64: return "float64";
        case 256: return "int8";
        case 512: return "uint16";
        case 768: return "uint32";
        default: return nullptr;
    }
}

// The patient frame from the sform (sform_code > 0) or else the qform (qform_code > 0), nifti1.h
// "method 3" and "method 2"; with neither, the box stays centred and axis-aligned. NIfTI's world
// is RAS: x and y are negated into LPS. With an sform the spacing is its column lengths.
void read_frame(const Reader& r, Volume& v, const std::string& path) {
    const int qform = r.at<int16_t>(252), sform = r.at<int16_t>(254);
    const glm::dvec3 lps(-1, -1, 1);
    glm::dmat3 axes(1.0);
    glm::dvec3 origin(0.0);
    if (sform > 0) {
        for (int row = 0; row < 3; ++row) {
            for (int col = 0; col < 3; ++col) axes[col][row] = r.at<float>(280 + 16 * row + 4 * col);
            origin[row] = r.at<float>(280 + 16 * row + 12);
        }
        for (int a = 0; a < 3; ++a) {
            v.spacing[a] = glm::length(axes[a]);
            if (!(v.spacing[a] > 0) || !std::isfinite(v.spacing[a])) fail(path, "srow: axis " + std::to_string(a) + " is zero or not finite");
        }
    } else if (qform > 0) {
        // The rotation of the unit quaternion (a, b, c, d), a = sqrt(1 - b^2 - c^2 - d^2); the third
        // axis negated when qfac = pixdim[0] is -1.
        const double b = r.at<float>(256), c = r.at<float>(260), d = r.at<float>(264);
        const double a = std::sqrt(std::max(0.0, 1.0 - (b * b + c * c + d * d)));
        const double qfac = r.at<float>(76) < 0 ? -1.0 : 1.0;
        axes = glm::dmat3(a * a + b * b - c * c - d * d, 2 * (b * c + a * d), 2 * (b * d - a * c),   // column 0
                          2 * (b * c - a * d), a * a + c * c - b * b - d * d, 2 * (c * d + a * b),   // column 1
                          2 * (b * d + a * c), 2 * (c * d - a * b), a * a + d * d - c * c - b * b);  // column 2
        axes[2] *= qfac;
        for (int i = 0; i < 3; ++i) origin[i] = r.at<float>(268 + 4 * i);
    } else {
        return;
    }
    for (int a = 0; a < 3; ++a) axes[a] *= lps;
    set_patient_frame(v, origin * lps, axes, path + (sform > 0 ? ": srow" : ": quatern"));
}

}  // namespace

Volume load_nifti(const std::string& path) {
    bool gz = path.size() > 3 && path.compare(path.size() - 3, 3, ".gz") == 0;
    std::string file = gz ? read_gzip_file(path) : read_file(path, path);
    if (file.size() < 348) fail(path, "header: truncated (" + std::to_string(file.size()) + " of 348 bytes)");
    int32_t sizeof_hdr;
    std::memcpy(&sizeof_hdr, file.data(), 4);
    bool swap = sizeof_hdr != 348;
    Reader r{file, swap};
    if (r.at<int32_t>(0) != 348) fail(path, "sizeof_hdr: not 348, not a NIfTI-1 file");
    std::string magic(file.data() + 344, 3);
    if (magic == "ni1") fail(path, "magic: two-file NIfTI (.hdr/.img) is not supported");
    if (magic != "n+1") fail(path, "magic: expected 'n+1'");

    int ndim = r.at<int16_t>(40);
    if (ndim < 1 || ndim > 7) fail(path, "dim[0]: invalid dimension count " + std::to_string(ndim));
    glm::ivec3 dims(1);
    for (int a = 0; a < std::min(ndim, 3); ++a) dims[a] = r.at<int16_t>(42 + 2 * a);
    for (int a = 3; a < ndim; ++a)
        if (r.at<int16_t>(42 + 2 * a) > 1) fail(path, "dim: volumes with more than 3 dimensions are not supported");
    int datatype = r.at<int16_t>(70);
    const char* type = datatype_name(datatype);
    if (!type) fail(path, "datatype: unsupported NIfTI datatype " + std::to_string(datatype));
    size_t count = checked_voxel_count(dims, path + ": dim", voxel_type_size(type));

    Volume v;
    v.dims = dims;
    v.voxel_type = type;
    v.source = path;
    for (int a = 0; a < 3; ++a) {
        double s = std::abs(double(r.at<float>(80 + 4 * a)));
        if (a >= ndim) s = 1.0;
        if (!(s > 0) || !std::isfinite(s)) fail(path, "pixdim[" + std::to_string(a + 1) + "]: zero or invalid spacing");
        v.spacing[a] = s;
    }
    read_frame(r, v, path);

    float vox_offset = r.at<float>(108);
    if (!(vox_offset >= 348) || !std::isfinite(vox_offset)) fail(path, "vox_offset: must be at least 348");
    if (vox_offset > double(file.size())) fail(path, "vox_offset: " + std::to_string(vox_offset) + " lies past the end of the file");
    size_t offset = size_t(vox_offset), bytes = count * voxel_type_size(type);
    if (file.size() < offset + bytes)
        fail(path, "data truncated: " + std::to_string(file.size() > offset ? file.size() - offset : 0) + " of " +
                       std::to_string(bytes) + " bytes");
    bool big_endian = swap != (std::endian::native == std::endian::big);
    v.voxels = decode_samples(file.data() + offset, count, type, big_endian, path);

    // scl_slope = 0 means "no scaling" (nifti1.h). Kept beside the stored voxels, applied where
    // a value is read (cpu/volume.h).
    float slope = r.at<float>(112), inter = r.at<float>(116);
    if (std::isfinite(slope) && slope != 0 && std::isfinite(inter) && (slope != 1 || inter != 0)) {
        v.scale = slope;
        v.offset = inter;
    }
    return v;
}

}  // namespace sc
