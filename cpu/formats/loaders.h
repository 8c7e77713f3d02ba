#pragma once
// Volume file loaders: NRRD (.nrrd, .nhdr), NIfTI-1 (.nii, .nii.gz), MetaImage (.mha, .mhd), DICOM
// (a folder holding a series, or a multi-frame file), raw data with a JSON sidecar.
// Every failure is a UserError naming the file and the field.
#include "cpu/scene.h"
#include "cpu/volume.h"
#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

namespace sc {

// `series`: the Series Instance UID to read from a DICOM folder holding several (volume.series).
Volume load_volume(const std::string& path, const std::string& series = {});
// The scene's volume: its file, or the phantom it names.
Volume load_scene_volume(const VolumeSpec& spec);

Volume load_nrrd(const std::string& path);
Volume load_nifti(const std::string& path);
Volume load_metaimage(const std::string& path);
// Whether `path` is a folder (read as a DICOM series) or a file with the DICOM preamble's "DICM".
bool is_dicom(const std::string& path);
Volume load_dicom(const std::string& path, const std::string& series);
// One single-frame grey DICOM image (a radiograph: DX, CR, XA, RF), its values with Rescale Slope
// and Intercept applied, row 0 first, and what its header says of them: Pixel Intensity
// Relationship (0028,1040) "LIN" or "LOG" and its sign (0028,1041), Photometric Interpretation.
struct DicomPlane {
    int width = 0, height = 0;
    std::vector<double> values;
    std::string intensity_relationship;  // "" where absent
    int intensity_sign = 1;              // +1: a lower value is less X-ray intensity
    std::string photometric;
};
DicomPlane load_dicom_plane(const std::string& path);
// `path` is the raw data; its sidecar is `path + ".json"` or the path with its extension
// replaced by ".json": {"sizes": [nx,ny,nz], "type": "uint16", "spacing": [sx,sy,sz],
// "endian": "little"|"big", "encoding": "raw"|"gzip", "byte_skip": 0}.
Volume load_raw(const std::string& path);

// Shared by the loaders.
// Inflates gzip or zlib data; `expected` bytes are required (a short stream is "truncated").
std::string gunzip(const std::string& data, size_t expected, const std::string& where);
size_t voxel_type_size(const std::string& type);  // 0 when unsupported
std::string trim(std::string s);  // without leading and trailing blanks (and a CR)
// The line of `text` that starts at `pos`, without its LF or CRLF; `pos` moves past it.
std::string next_line(const std::string& text, size_t& pos);
// The whitespace-separated numbers of `s`; a token that is not a number fails, naming `where`.
std::vector<double> parse_numbers(const std::string& s, const std::string& where);
// One value of type T read from unaligned bytes, its bytes reversed when `swap` (the file's byte
// order is not this machine's).
template <class T>
T load_value(const char* p, bool swap) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, p, sizeof(T));
    if (swap) std::reverse(b, b + sizeof(T));
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
}
// Decodes `count` samples of `type` at `bytes`: 8- and 16-bit integers and float32 as they are,
// 32-bit integers and float64 to float; rejects NaN and Inf.
VoxelData decode_samples(const char* bytes, size_t count, const std::string& type, bool big_endian, const std::string& where);

}  // namespace sc
