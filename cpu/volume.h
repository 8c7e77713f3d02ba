#pragma once
// A scalar volume on a regular grid, axis-aligned and centred on the world origin
// (docs/CONVENTIONS.md, "Space and voxels"). Voxels are kept in the type they were stored in
// (docs/FORMATS.md, "Voxel types"): a value is stored * scale + offset.
#include <glm/glm.hpp>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <variant>
#include <vector>

namespace sc {

// Voxels of one stored type, read-only once made: owned (the vector a loader filled) or borrowed
// from memory another owner keeps alive (a numpy array, docs/PYTHON.md), read the same way.
template <class T>
class Voxels {
public:
    Voxels() = default;
    Voxels(std::vector<T> v) : owned_(std::move(v)), data_(owned_.data()), size_(owned_.size()) {}
    // `owner` keeps `data` alive as long as any copy of these voxels.
    Voxels(const T* data, size_t size, std::shared_ptr<const void> owner) : owner_(std::move(owner)), data_(data), size_(size) {}
    Voxels(const Voxels& o) : owned_(o.owned_), owner_(o.owner_), data_(o.owner_ ? o.data_ : owned_.data()), size_(o.size_) {}
    Voxels(Voxels&& o) noexcept { swap(o); }
    Voxels& operator=(Voxels o) noexcept {
        swap(o);
        return *this;
    }
    const T* data() const { return data_; }
    size_t size() const { return size_; }
    bool empty() const { return size_ == 0; }
    const T& operator[](size_t i) const { return data_[i]; }
    const T* begin() const { return data_; }
    const T* end() const { return data_ + size_; }
    bool borrowed() const { return owner_ != nullptr; }
    // Writable voxels of an owned volume (phantoms and tests fill a volume made by float_volume).
    T* writable() { return owner_ ? nullptr : owned_.data(); }

private:
    void swap(Voxels& o) noexcept {
        // A moved vector keeps its buffer, so data_ stays valid for owned voxels too.
        std::swap(owned_, o.owned_);
        std::swap(owner_, o.owner_);
        std::swap(data_, o.data_);
        std::swap(size_, o.size_);
    }
    std::vector<T> owned_;
    std::shared_ptr<const void> owner_;
    const T* data_ = nullptr;
    size_t size_ = 0;
};

// The types kept as stored; the alternatives' order is VoxelType's.
using VoxelData = std::variant<Voxels<uint8_t>, Voxels<int8_t>, Voxels<uint16_t>, Voxels<int16_t>, Voxels<float>>;
enum class VoxelType { Uint8, Int8, Uint16, Int16, Float32 };

struct Volume {
    glm::ivec3 dims{0};              // voxels per axis, x fastest in memory
    glm::dvec3 spacing{1.0};         // mm between voxel centres
    VoxelData voxels;                // dims.x * dims.y * dims.z stored values
    double scale = 1, offset = 0;    // value = stored * scale + offset (NIfTI scl_slope, scl_inter)
    // The patient frame (docs/FORMATS.md, "The patient frame"): voxel (i, j, k) lies at
    // centre + direction * ((i, j, k) * spacing - half_extent) in the file's world, LPS, mm.
    // Columns of `direction`: the unit vectors of the index axes. A file without an orientation
    // leaves the identity; one without an origin, the box centred on the origin (as the centred frame).
    glm::dvec3 centre{0.0};
    glm::dmat3 direction{1.0};
    std::string voxel_type = "float32";  // the type in the file, for `info`
    std::string source;              // file name or phantom description
    std::vector<std::string> warnings;
};

inline VoxelType voxel_type(const Volume& v) { return VoxelType(v.voxels.index()); }
inline const char* kept_type_name(VoxelType t) {
    static const char* names[] = {"uint8", "int8", "uint16", "int16", "float32"};
    return names[int(t)];
}
inline size_t voxel_count(const Volume& v) {
    return std::visit([](const auto& d) { return d.size(); }, v.voxels);
}
inline size_t stored_bytes(const Volume& v) {
    return std::visit([](const auto& d) { return d.size() * sizeof(d[0]); }, v.voxels);
}

inline size_t voxel_index(const Volume& v, int i, int j, int k) {
    return (size_t(k) * size_t(v.dims.y) + size_t(j)) * size_t(v.dims.x) + size_t(i);
}
// The value of voxel n. A switch rather than std::visit: it is the reference's inner loop, and the
// type does not change under it, so the branch predicts.
inline double voxel_value(const Volume& v, size_t n) {
    double s = 0;
    switch (v.voxels.index()) {
        case 0: s = (*std::get_if<0>(&v.voxels))[n]; break;
        case 1: s = (*std::get_if<1>(&v.voxels))[n]; break;
        case 2: s = (*std::get_if<2>(&v.voxels))[n]; break;
        case 3: s = (*std::get_if<3>(&v.voxels))[n]; break;
        case 4: s = (*std::get_if<4>(&v.voxels))[n]; break;
    }
    return s * v.scale + v.offset;
}
// The stored integer of voxel n of an integer volume (0 for float).
inline int stored_integer(const Volume& v, size_t n) {
    switch (v.voxels.index()) {
        case 0: return (*std::get_if<0>(&v.voxels))[n];
        case 1: return (*std::get_if<1>(&v.voxels))[n];
        case 2: return (*std::get_if<2>(&v.voxels))[n];
        case 3: return (*std::get_if<3>(&v.voxels))[n];
    }
    return 0;
}
inline double voxel(const Volume& v, int i, int j, int k) { return voxel_value(v, voxel_index(v, i, j, k)); }

// A float volume of `dims` (every voxel 0): phantoms and tests.
Volume float_volume(glm::ivec3 dims, glm::dvec3 spacing = glm::dvec3(1.0));
// Its voxels, to write; the volume must own Float32 voxels.
std::span<float> float_voxels(Volume& v);

// Half the size of the reconstruction domain: the box between the outermost voxel centres.
inline glm::dvec3 half_extent(const Volume& v) { return glm::dvec3(v.dims - 1) * 0.5 * v.spacing; }

// Where voxel (0, 0, 0) lies in the patient frame.
inline glm::dvec3 patient_origin(const Volume& v) { return v.centre - v.direction * half_extent(v); }
// Sets the patient frame from a file's origin (voxel (0, 0, 0), LPS) and axis directions (any
// length: normalised here); dims and spacing must be set. Refuses a zero or non-finite axis,
// naming `where`. Axes that are not orthogonal (a sheared grid) are kept; the patient frame
// refuses them (cpu/camera.cpp).
void set_patient_frame(Volume& v, glm::dvec3 origin, glm::dmat3 direction, const std::string& where);
// Whether the axes are orthonormal to within 1e-4 (a rotation, or a rotation and a reflection).
bool orthonormal_axes(const Volume& v);
// Whether an axis leaves its own world axis (a rotation, not only flips).
bool rotated_axes(const Volume& v);
// The loader's warnings, and whether the frame rendered in leaves the file's rotation out.
std::vector<std::string> frame_warnings(const Volume& v, bool patient_frame);

// Continuous voxel index of a world point: voxel (i,j,k) sits at ((i - (n-1)/2) s, ...).
inline glm::dvec3 world_to_index(const Volume& v, glm::dvec3 p) {
    return p / v.spacing + glm::dvec3(v.dims - 1) * 0.5;
}

struct ValueRange { double min = 0, max = 0; };
ValueRange value_range(const Volume& v);

// Rejects dimensions that are not positive, whose product overflows, or whose voxels of
// `voxel_bytes` each would exceed the memory budget. Names `where` in the error.
size_t checked_voxel_count(glm::ivec3 dims, const std::string& where, size_t voxel_bytes = sizeof(float));

// The largest volume slicecast loads, in bytes of stored voxels. SLICECAST_MEMORY_BUDGET_MB overrides.
size_t memory_budget_bytes();

}  // namespace sc
