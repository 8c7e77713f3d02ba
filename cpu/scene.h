#pragma once
// A scene: one volume, one transfer function, one X-ray mapping, one camera, one render setting,
// one output. Plain data; parse_scene() fills it from JSON with every key checked.
#include "cpu/transfer.h"
#include <glm/glm.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace sc {

struct VolumeSpec {
    std::string file;     // a volume file, or empty for a phantom
    std::string phantom;  // "shepp-logan" | "marschner-lobb"
    glm::ivec3 size{128};
    double extent_mm = 256.0;
    // volume.frame: "centred" (default): the box axis-aligned and centred on the origin, whatever
    // the file says; "patient": the file's own world (LPS, docs/FORMATS.md "The patient frame").
    bool patient_frame = false;
    std::string series;  // volume.series: the Series Instance UID, for a DICOM folder holding several
    bool cells_domain = false;  // volume.domain "voxel-cells" (cpu/field.h, domain_half_extent)
    // volume.transform: world from volume, a rigid 4 x 4 applied after the volume's own frame
    // (centred or patient): a point x of that frame lies at transform x in the world the camera is in.
    glm::dmat4 transform{1.0};
};

// mu = max(0, mu_scale value + mu_offset) up to `knee`, beyond it growing by mu_scale_above per
// unit (cpu/field.h, mu_of); xray.model fills it from Hounsfield units (cpu/attenuation.h).
struct XrayMapping {
    double mu_scale = 0.01;  // 1/mm per unit of value
    double mu_offset = 0.0;  // 1/mm
    double knee = HUGE_VAL;  // the value where the slope changes; none by default
    double mu_scale_above = 0.01;  // 1/mm per unit beyond the knee (the models keep it >= 0)
    bool operator==(const XrayMapping&) const = default;
};

// camera.projection "detector" and "matrix" (docs/CONVENTIONS.md, "Projection geometry"): a point
// source and a flat detector, pinholes like "perspective" but with their own principal point.
enum class Geometry { Orbit, Detector, Matrix };
struct Detector {
    glm::ivec2 pixels{0};       // columns, rows: the image size
    glm::dvec2 spacing_mm{1.0};  // along u (columns) and v (rows)
    glm::dvec2 offset_mm{0.0};   // where the detector's centre lies from the central ray's foot, along u and v
};

struct Camera {
    Geometry geometry = Geometry::Orbit;
    bool perspective = true;  // detector and matrix are perspective too
    double fov_deg = 30.0;
    double height_mm = 0.0;    // orthographic image height; 0: the volume's bounding-sphere diameter
    double azimuth_deg = 0.0;
    double elevation_deg = 0.0;
    double distance_mm = 0.0;  // 0: twice the bounding-sphere diameter
    glm::dvec3 target_mm{0.0};
    bool has_target = false;     // target_mm given; else the volume's centre
    // Detector: the isocentre is target_mm; the pose is C-arm angles or a rigid transform.
    double source_to_detector_mm = 0, source_to_isocenter_mm = 0;
    Detector detector;
    double primary_deg = 0;    // LAO positive, RAO negative
    double secondary_deg = 0;  // cranial positive, caudal negative
    bool has_pose = false;
    glm::dmat4 pose{1.0};      // C-arm frame to world (replaces the angles and target_mm)
    // Matrix: P, 3 x 4, world mm (x, y, z, 1) to (u w, v w, w); pixel (i, j) at (i + 1/2, j + 1/2).
    glm::dmat3 matrix_m{1.0};  // P's left 3 x 3 block
    glm::dvec3 matrix_p{0.0};  // P's last column
    bool patient_frame = false;  // given in the volume's patient frame (volume.frame "patient")
    glm::dmat4 volume_transform{1.0};  // volume.transform (the camera is in the world it maps the volume into)
};

enum class Mode { Composite, Xray, Mip, Iso };
// The channels of a frame (docs/CONVENTIONS.md, "Output"): L and I for X-ray, else premultiplied RGBA.
inline std::vector<std::string> output_channels(Mode m) {
    return m == Mode::Xray ? std::vector<std::string>{"L", "I"} : std::vector<std::string>{"R", "G", "B", "A"};
}
enum class Filter { Nearest, Trilinear, Tricubic };

// render.fli: how the fragmented-line renderer reads its database (thesis section 4.2.3).
enum class FliDirectionFilter { Nearest, Bilinear };
enum class FliPositionFilter { Nearest, Trilinear, BilinearMajorAxis };
struct FliSettings {
    std::string database;  // relative to the scene file
    FliDirectionFilter direction = FliDirectionFilter::Bilinear;
    FliPositionFilter position = FliPositionFilter::Trilinear;
};

// render.integration, X-ray only (docs/CONVENTIONS.md, "Integration"): the sampled sum, or an
// exact integral of the nearest-voxel (Siddon) or trilinear field (cpu/reference/exact.h).
enum class Integration { Sampled, Siddon, TrilinearExact };

// render.shading (docs/CONVENTIONS.md, "Shading"): Blinn-Phong with a head light, the normal the
// gradient of the interpolated field by central differences one voxel apart (cpu/field.h). Iso
// is always shaded with these coefficients; composite only where render.shading is given.
struct Shading {
    bool composite = false;  // render.shading given: composite samples are shaded
    double ambient = 0.1, diffuse = 0.7, specular = 0.2, shininess = 32;
    double gradient_threshold = 0;  // value per mm: a sample whose gradient is no longer is unshaded
    // gradient_opacity [lo, hi] (value per mm): a sample's opacity and colour scale by
    // clamp((|g| - lo) / (hi - lo), 0, 1); hi = 0: off.
    double opacity_lo = 0, opacity_hi = 0;
};

struct RenderSettings {
    std::string method = "raycast-gpu";  // raycast-cpu, raycast-gpu, slices-va3d, slices-va3d-clip, shells, slices-oa2d, slices-oa2d-trilinear, fli
    Mode mode = Mode::Composite;
    double step = 0.5;  // voxels of the finest axis
    Filter filter = Filter::Trilinear;
    bool pre_classification = false;
    // render.classification "pre-integrated" (cpu/preintegration.h): each pair of consecutive
    // samples is a segment whose integral is looked up (composite) or computed exactly (xray).
    bool pre_integrated = false;
    // render.preintegration_table: entries per axis of the composite pre-integration table
    // (cpu/preintegration.h); more entries follow the transfer function's narrow peaks closer.
    int preint_table_size = 512;
    double isovalue = 0.5;
    bool early_termination = true;
    bool jitter = false;
    uint32_t seed = 0;
    long long slices = 0;  // slices-oa2d-trilinear: how many; 0 (absent): one per voxel layer
    // raycast-gpu only: "fetch-only" takes the same samples and only fetches the volume at each
    // (the image is the sum of the values, not a rendering): the device's sampling limit, the
    // roofline of docs/BENCHMARKS.md.
    bool fetch_only = false;
    // raycast-gpu: post-classification reads the transfer table as a storage image ("image", where
    // the volume is read as one), through a 1D sampler ("sampler") or from a storage buffer
    // ("buffer"), the first and last interpolated in the shader; "auto" (the default, all false)
    // is "image" where the volume is an image; docs/BENCHMARKS.md, "Roofline".
    bool table_buffer = false;
    bool table_sampler = false;
    // raycast-gpu: the scalar volume is read as a storage image and filtered in the shader
    // ("image", glsl/volume_image.glsl, where the device and the volume allow it: renderer/
    // volume_textures.h, reads_storage_images), through a 3D sampler ("sampler") or from a
    // storage buffer and filtered in the shader ("buffer", glsl/volume_buffer.glsl). "auto" (the
    // default, all false): "image" on a CPU device, where it measured fastest, else "sampler".
    bool volume_buffer = false;
    bool volume_sampler = false;
    bool volume_image = false;
    glm::ivec2 workgroup{8, 8};  // raycast-gpu: invocations per workgroup along x and y (render.workgroup "WxH")
    bool skip_empty = true;  // ray casting jumps over bricks that cannot contribute (cpu/empty_space.h)
    double skip_min_empty = 0.5;  // raycast-gpu: the skipping loop only where at least this share of bricks is empty
    // raycast-gpu: when a ray looks up the occupancy: at the sample it is due at ("ray"), or in
    // rounds once every ray of its subgroup is due, sampling on in between ("subgroup", glsl/
    // raycast.comp). "auto" (the default, both false): "subgroup" on a CPU device with subgroup
    // ballots, where it measured fastest, else "ray" (docs/BENCHMARKS.md, "Lane by lane").
    bool skip_lookups_ray = false;
    bool skip_lookups_subgroup = false;
    int skip_brick = 4;      // voxels along a brick's edge for skipping (4: fastest on the lidc2 scenes, docs/BENCHMARKS.md)
    // GPU paths: the volume in bricks of this many cells per edge (cpu/brick_atlas.h); 0: only
    // where the device cannot hold it whole (renderer/volume_textures.cpp chooses the size).
    int brick_voxels = 0;
    // GPU paths: the most device memory (MiB) the volume's 3D textures may take; 0: the device's
    // largest device-local heap. A volume over it is bricked, and refused if its bricks are too.
    double device_memory_mb = 0;
    FliSettings fli;       // method fli
    Integration integration = Integration::Sampled;
    // Poses per dispatch and read-back when a sequence, a pose list or bench --poses renders
    // several (raycast-gpu; the other methods render them one by one). docs/BENCHMARKS.md, "Batches".
    int batch = 1;
    Shading shading;
};

struct Output {
    int width = 512, height = 512;
    std::string file = "out/default.exr";
};

struct Scene {
    std::string path;  // where it was read from, for messages
    VolumeSpec volume;
    TransferFunction tf;
    XrayMapping xray;
    Camera camera;
    RenderSettings render;
    Output output;
};

// `overrides` are "key.path=value" strings applied to the JSON before it is checked; value is
// parsed as JSON where it can be, else taken as a string.
Scene parse_scene(const nlohmann::json& j, const std::string& path, const std::vector<std::string>& overrides = {});
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {});

// obj[key] as a rigid 4 x 4 (16 numbers or 4 rows of 4, row-major), the check volume.transform and
// camera.pose take; errors name "file: key".
glm::dmat4 parse_rigid_transform(const nlohmann::json& obj, const std::string& key, const std::string& file);

// Moves the volume (volume.transform) and the camera's view of it together, as parsing does.
inline void set_volume_transform(Scene& s, const glm::dmat4& world_from_volume) {
    s.volume.transform = world_from_volume;
    s.camera.volume_transform = world_from_volume;
}

const char* mode_name(Mode m);
// render.shading as a scene gives it: what `slicecast info` prints and a sweep's reference takes.
nlohmann::json shading_json(const Shading& sh);
const char* filter_name(Filter f);

// Opacity at which compositing stops when early termination is on.
constexpr double kEarlyTerminationAlpha = 0.99;

}  // namespace sc
