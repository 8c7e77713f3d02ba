// The Python module `slicecast` (docs/PYTHON.md), on pybind11: volumes from numpy arrays or
// files, and a renderer that keeps its Vulkan device and its set-up (uploaded volume, pipelines)
// between calls. Every UserError becomes a ValueError carrying its one line.
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include "cpu/image.h"
#include "cpu/io.h"
#include "cpu/phantom.h"
#include "cpu/camera.h"
#include "cpu/poses.h"
#include "cpu/target.h"
#include "renderer/context.h"
#include "renderer/register.h"
#include "renderer/render.h"
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <mutex>

namespace py = pybind11;
using nlohmann::json;

namespace sc {
namespace {

using VolumePtr = std::shared_ptr<const Volume>;

// A Python-visible volume: shared, so that a renderer may keep the one it set up.
struct PyVolume {
    VolumePtr v;
};

// The array's voxels in a type slicecast keeps: borrowed (the array kept alive, no copy) unless
// `copy`. The last reference may go while the GIL is released (a renderer dropping the volume it
// set up), so the array is released with the GIL taken.
template <class T>
Voxels<T> keep_as(const py::array& a, bool copy) {
    const T* data = static_cast<const T*>(a.data());
    const size_t n = size_t(a.size());
    if (copy) return std::vector<T>(data, data + n);
    std::shared_ptr<const void> owner(new py::object(a), [](const py::object* o) {
        py::gil_scoped_acquire locked;
        delete o;
    });
    return Voxels<T>(data, n, std::move(owner));
}

// int32, uint32 and float64 become float32, as the file loaders make them (docs/FORMATS.md).
template <class From>
std::vector<float> convert_to_float(const py::array& a) {
    const From* in = static_cast<const From*>(a.data());
    std::vector<float> out(size_t(a.size()));
    for (size_t i = 0; i < out.size(); ++i) {
        if constexpr (std::is_floating_point_v<From>)
            if (!(std::abs(in[i]) <= double(std::numeric_limits<float>::max())))
                fail("array", "float64 value " + std::to_string(in[i]) + " at index " + std::to_string(i) + " is beyond float32 range");
        out[i] = float(in[i]);
    }
    return out;
}

template <class T>
void refuse_non_finite(const Voxels<T>& v) {
    if constexpr (std::is_floating_point_v<T>)
        for (size_t i = 0; i < v.size(); ++i)
            if (!std::isfinite(v[i])) fail("array", "NaN or infinite value at flat index " + std::to_string(i));
}

glm::dvec3 vec3(const py::object& o, const std::string& where) {
    auto v = o.cast<std::vector<double>>();
    if (v.size() != 3) fail(where, "needs 3 numbers (x, y, z), got " + std::to_string(v.size()));
    for (double x : v)
        if (!std::isfinite(x)) fail(where, "must be finite");
    return {v[0], v[1], v[2]};
}

PyVolume volume_from_array(py::array a, py::object spacing_mm, py::object origin_mm, py::object direction, bool copy) {
    if (a.ndim() != 3) fail("array", "must have 3 dimensions indexed [z, y, x], got " + std::to_string(a.ndim()));
    // Native byte order and C order (x fastest, as slicecast keeps voxels): no copy when it already is.
    py::object np = py::module_::import("numpy");
    a = np.attr("ascontiguousarray")(a, a.dtype().attr("newbyteorder")("="));
    auto v = std::make_shared<Volume>();
    v->dims = glm::ivec3(int(a.shape(2)), int(a.shape(1)), int(a.shape(0)));
    for (int k = 0; k < 3; ++k)
        if (a.shape(k) < 1 || a.shape(k) > std::numeric_limits<int>::max()) fail("array", "every dimension must be 1 or more");
    const char kind = a.dtype().kind();
    const size_t bytes = size_t(a.itemsize());
    const std::string name = py::str(a.dtype()).cast<std::string>();
    const bool kept = (kind == 'u' || kind == 'i') ? bytes <= 2 : (kind == 'f' && bytes == 4);
    checked_voxel_count(v->dims, "array", kept ? bytes : sizeof(float));
    if (kind == 'u' && bytes == 1) v->voxels = keep_as<uint8_t>(a, copy);
    else if (kind == 'i' && bytes == 1) v->voxels = keep_as<int8_t>(a, copy);
    else if (kind == 'u' && bytes == 2) v->voxels = keep_as<uint16_t>(a, copy);
    else if (kind == 'i' && bytes == 2) v->voxels = keep_as<int16_t>(a, copy);
    else if (kind == 'f' && bytes == 4) v->voxels = keep_as<float>(a, copy);
    else if (kind == 'u' && bytes == 4) v->voxels = convert_to_float<uint32_t>(a);
    else if (kind == 'i' && bytes == 4) v->voxels = convert_to_float<int32_t>(a);
    else if (kind == 'f' && bytes == 8) v->voxels = convert_to_float<double>(a);
    else fail("array", "dtype " + name + " is not a voxel type (uint8, int8, uint16, int16, int32, uint32, float32, float64)");
    std::visit([](const auto& d) { refuse_non_finite(d); }, v->voxels);
    v->voxel_type = name;
    v->spacing = vec3(spacing_mm, "spacing_mm");
    for (int k = 0; k < 3; ++k)
        if (!(v->spacing[k] > 0)) fail("spacing_mm", "each must be positive");
    if (!origin_mm.is_none() || !direction.is_none()) {
        glm::dmat3 axes(1.0);
        if (!direction.is_none()) {
            py::array_t<double, py::array::c_style | py::array::forcecast> d(direction);
            if (d.ndim() != 2 || d.shape(0) != 3 || d.shape(1) != 3) fail("direction", "must be a 3 x 3 matrix");
            // Columns are the directions of the index axes x, y, z (ITK's direction matrix).
            for (int c = 0; c < 3; ++c)
                for (int r = 0; r < 3; ++r) axes[c][r] = d.at(r, c);
        }
        // Without an origin the box stays centred on the world origin.
        glm::dvec3 origin = origin_mm.is_none() ? -(axes * half_extent(*v)) : vec3(origin_mm, "origin_mm");
        set_patient_frame(*v, origin, axes, "direction");
    }
    v->source = "numpy array " + name + " [" + std::to_string(v->dims.z) + ", " + std::to_string(v->dims.y) + ", " +
                std::to_string(v->dims.x) + "]";
    return {v};
}

// A read-only numpy view of the stored voxels, [z, y, x]; `owner` keeps them alive.
py::array voxel_view(const PyVolume& pv, py::handle owner) {
    const Volume& v = *pv.v;
    std::vector<py::ssize_t> shape = {v.dims.z, v.dims.y, v.dims.x};
    py::array out = std::visit(
        [&](const auto& d) -> py::array {
            using T = std::decay_t<decltype(d[0])>;
            return py::array_t<T>(shape, d.data(), owner);
        },
        v.voxels);
    out.attr("setflags")(py::arg("write") = false);
    return out;
}

// The scene as JSON and the name its errors carry: a dict, or the path of a scene file (its
// relative paths then relative to it, as for the CLI).
std::pair<json, std::string> scene_json(const py::object& scene) {
    if (py::isinstance<py::dict>(scene)) {
        std::string text = py::module_::import("json").attr("dumps")(scene).cast<std::string>();
        return {parse_json(text, "scene"), "scene"};
    }
    std::string path = py::module_::import("os").attr("fspath")(scene).cast<std::string>();
    return {parse_json(read_file(path, path), path), path};
}

// A frame as a numpy array (height, width, channels), float32, the EXR's channel order.
py::array_t<float> to_numpy(const Image& img) {
    py::array_t<float> out({py::ssize_t(img.height), py::ssize_t(img.width), py::ssize_t(img.channels.size())});
    std::memcpy(out.mutable_data(), img.pixels.data(), img.pixels.size() * sizeof(float));
    return out;
}

// What a renderer's set-up depends on: everything but the camera (except its projection, which
// the slicing pipelines are built for) and the output file.
std::string setup_key(json j) {
    bool perspective = true;
    if (j.contains("camera") && j["camera"].is_object() && j["camera"].contains("projection"))
        perspective = j["camera"]["projection"] != "orthographic";
    // A detector's pixels are the image size, which the set-up is made for.
    std::string pixels;
    if (j.contains("camera") && j["camera"].is_object() && j["camera"].contains("detector") && j["camera"]["detector"].is_object())
        pixels = j["camera"]["detector"].value("pixels", json()).dump();
    j.erase("camera");
    if (j.contains("output") && j["output"].is_object()) j["output"].erase("file");
    return j.dump() + (perspective ? " perspective" : " orthographic") + pixels;
}

struct PyRenderer {
    int device = -1;
    Renderer r;
    bool ready = false;
    std::string key;   // the setup_key the set-up was made for
    VolumePtr volume;  // the volume it was made for
    // The last volume a scene named by file or phantom, loaded once while the scene names it.
    std::string loaded_key;
    VolumePtr loaded;
    // What the last call measured: its set-up (0 when it reused one) and its frame, in C++.
    double setup_ms = 0;
    FrameStats last;

    // One call at a time: the GIL is released while a frame renders, so two Python threads
    // could otherwise share the device's command pool and buffers.
    std::mutex busy;

    PyRenderer(const PyRenderer&) = delete;
    explicit PyRenderer(int d) : device(d) {}
    ~PyRenderer() { destroy_renderer(r); }
};

// The file's identity for the volume cache: a file changed on disk is loaded again.
std::string file_stamp(const std::string& path) {
    std::error_code ec;
    auto t = std::filesystem::last_write_time(path, ec);
    auto n = std::filesystem::is_regular_file(path, ec) ? std::filesystem::file_size(path, ec) : 0;
    return path + "|" + std::to_string(t.time_since_epoch().count()) + "|" + std::to_string(n);
}

// The scene parsed, and the volume it renders: `volume` when given (the scene's "volume" may then
// hold only how it is rendered, "frame" and "domain"), else the file or phantom the scene names,
// loaded once while the scene names it.
std::pair<Scene, VolumePtr> scene_and_volume(PyRenderer& pr, const py::object& scene_arg, const py::object& volume_arg, json& j,
                                             std::string& where) {
    std::tie(j, where) = scene_json(scene_arg);
    if (!j.is_object()) fail(where, "the scene must be a JSON object");
    VolumePtr vol;
    if (!volume_arg.is_none()) {
        vol = volume_arg.cast<const PyVolume&>().v;
        json spec = j.contains("volume") ? j["volume"] : json::object();
        if (!spec.is_object()) fail(where, "volume: must be an object");
        for (auto& [k, value] : spec.items())
            if (k != "frame" && k != "domain")
                fail(where, "volume." + k + ": the volume is the argument; the scene's volume may hold only frame and domain");
        spec["file"] = vol->source;  // only named in messages: the volume is not loaded from it
        j["volume"] = spec;
    }
    Scene s = parse_scene(j, where);
    if (!vol) {
        const VolumeSpec& v = s.volume;
        std::string key = v.file.empty() ? v.phantom + " " + std::to_string(v.size.x) + " " + std::to_string(v.size.y) + " " +
                                               std::to_string(v.size.z) + " " + std::to_string(v.extent_mm)
                                         : file_stamp(v.file) + "|" + v.series;
        if (key != pr.loaded_key || !pr.loaded) {
            py::gil_scoped_release unlocked;
            pr.loaded = std::make_shared<const Volume>(load_scene_volume(v));
            pr.loaded_key = key;
        }
        vol = pr.loaded;
    }
    return {s, vol};
}

// The same, and the renderer set up for them (again only where they changed).
std::pair<Scene, VolumePtr> prepare(PyRenderer& pr, const py::object& scene_arg, const py::object& volume_arg, json& j,
                                    std::string& where) {
    auto [s, vol] = scene_and_volume(pr, scene_arg, volume_arg, j, where);
    std::string key = setup_key(j);
    pr.setup_ms = 0;
    if (!pr.ready || key != pr.key || vol != pr.volume) {
        py::gil_scoped_release unlocked;
        auto start = std::chrono::steady_clock::now();
        pr.ready = false;
        init_renderer(pr.r, s, *vol, pr.device);
        pr.ready = true;
        pr.key = key;
        pr.volume = vol;
        pr.setup_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    }
    return {s, vol};
}

// Waits for the renderer without holding the GIL (the thread that has it may need the GIL to finish).
std::unique_lock<std::mutex> take(PyRenderer& pr) {
    py::gil_scoped_release unlocked;
    return std::unique_lock<std::mutex>(pr.busy);
}

py::array_t<float> render(PyRenderer& pr, const py::object& scene, const py::object& volume) {
    auto lock = take(pr);
    json j;
    std::string where;
    auto [s, vol] = prepare(pr, scene, volume, j, where);
    Image img;
    {
        py::gil_scoped_release unlocked;
        img = render_frame(pr.r, s, *vol, &pr.last);
    }
    return to_numpy(img);
}

// Poses: a list of dicts in the pose-file schema, or the path of a pose file (CSV or JSON).
py::array_t<float> render_poses(PyRenderer& pr, const py::object& scene, const py::object& poses_arg, const py::object& volume) {
    auto lock = take(pr);
    json j;
    std::string where;
    auto [base_scene, vol] = prepare(pr, scene, volume, j, where);
    std::vector<Pose> poses;
    py::object list = poses_arg;
    if (py::isinstance<py::array>(poses_arg) && poses_arg.attr("dtype").attr("names").is_none()) {
        // An (N, 3, 4) array: N projection matrices, each pose the whole camera (cpu/poses.cpp).
        py::array a = poses_arg;
        if (a.ndim() != 3 || a.shape(1) != 3 || a.shape(2) != 4)
            fail("poses", "an array of poses is a numpy structured array (fields named as pose keys) or N projection matrices, shape (N, 3, 4)");
        py::list rows;
        for (py::handle m : poses_arg) {
            py::dict d;
            d["matrix"] = m.attr("tolist")();
            rows.append(d);
        }
        list = rows;
    } else if (py::isinstance<py::array>(poses_arg)) {
        // A structured array: its field names are the pose keys (target_mm a field of 3).
        py::object names = poses_arg.attr("dtype").attr("names");
        py::list rows;
        for (py::handle row : poses_arg) {
            py::dict d;
            for (py::handle n : names) d[n] = row[n].attr("tolist")();
            rows.append(d);
        }
        list = rows;
    }
    if (py::isinstance<py::list>(list) || py::isinstance<py::tuple>(list)) {
        std::string text = py::module_::import("json").attr("dumps")(py::list(list)).cast<std::string>();
        poses = poses_from_json(parse_json(text, "poses"), "poses", j);
    } else {
        std::string path = py::module_::import("os").attr("fspath")(poses_arg).cast<std::string>();
        poses = read_poses(path, j);
    }
    std::vector<Scene> scenes;
    for (const Pose& p : poses) scenes.push_back(parse_scene(j, where + ": pose " + p.name, p.sets));
    const Output& o = base_scene.output;
    const size_t channels = output_channels(base_scene.render.mode).size();
    py::array_t<float> out({py::ssize_t(poses.size()), py::ssize_t(o.height), py::ssize_t(o.width), py::ssize_t(channels)});
    const size_t per = size_t(o.height) * o.width * channels;
    for (size_t i = 0; i < scenes.size();) {
        // A pose that changes the projection needs the slicing pipelines built again.
        if (scenes[i].camera.perspective != base_scene.camera.perspective) {
            py::gil_scoped_release unlocked;
            pr.ready = false;
            init_renderer(pr.r, scenes[i], *vol, pr.device);
            pr.ready = true;
            base_scene = scenes[i];
            pr.key = "";  // the next call sets up for its own scene
        }
        // The next batch (render.batch, raycast-gpu): poses of the same projection, one dispatch.
        size_t n = 1;
        while (i + n < scenes.size() && n < size_t(batch_size(pr.r)) && scenes[i + n].camera.perspective == scenes[i].camera.perspective) ++n;
        {
            py::gil_scoped_release unlocked;
            std::vector<FrameStats> stats;
            std::vector<Image> images = render_frames(pr.r, std::span<const Scene>(scenes).subspan(i, n), *vol, &stats);
            for (size_t k = 0; k < n; ++k) std::memcpy(out.mutable_data() + (i + k) * per, images[k].pixels.data(), per * sizeof(float));
            pr.last = stats.back();
        }
        i += n;
        // Ctrl-C (or any signal handler that raises) stops the list after the batch in flight.
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    }
    return out;
}

// The target: a path (EXR, PNG, TIFF; cpu/target.h) or a 2D array of L, valid where finite.
Target target_from(const py::object& t) {
    if (!py::isinstance<py::array>(t)) return read_target(py::module_::import("os").attr("fspath")(t).cast<std::string>());
    py::array_t<float, py::array::c_style | py::array::forcecast> a(t);
    if (a.ndim() != 2) fail("target", "an array of L must have 2 dimensions [rows, columns], got " + std::to_string(a.ndim()));
    return target_from_line_integrals(int(a.shape(1)), int(a.shape(0)), std::vector<float>(a.data(), a.data() + a.size()), "target");
}

// A 4 x 4 as numpy writes it, rows first (glm keeps columns).
py::array_t<double> to_numpy(const glm::dmat4& m) {
    py::array_t<double> out({4, 4});
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) out.mutable_at(r, c) = m[c][r];
    return out;
}

glm::dmat4 rigid_from(const py::object& m, const std::string& where) {
    py::array_t<double, py::array::c_style | py::array::forcecast> a(m);
    if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4) fail(where, "must be a 4 x 4 matrix");
    json rows = json::array();
    for (int r = 0; r < 4; ++r) rows.push_back({a.at(r, 0), a.at(r, 1), a.at(r, 2), a.at(r, 3)});
    return parse_rigid_transform(json{{"transform", rows}}, "transform", where);
}

// renderer/register.h from Python: RESULT.json's dict, its transform a 4 x 4 array.
py::dict register_pose(PyRenderer& pr, const py::object& scene, const py::object& target_arg, const py::object& init_arg,
                       const py::object& volume, const py::object& levels, const std::string& measure, int max_evaluations,
                       double restart_tilt_deg) {
    auto lock = take(pr);
    json j;
    std::string where;
    auto [s, vol] = scene_and_volume(pr, scene, volume, j, where);
    const Target target = target_from(target_arg);
    const glm::dmat4 init = rigid_from(init_arg, "init");
    RegisterOptions o;
    if (measure == "ncc") o.measure = SimilarityMeasure::Ncc;
    else if (measure == "gc" || measure == "gradient-correlation") o.measure = SimilarityMeasure::Gradient;
    else fail("measure", "'" + measure + "' is not ncc or gc (gradient correlation)");
    if (max_evaluations < 1) fail("max_evaluations", "must be 1 or more");
    o.max_evaluations = max_evaluations;
    if (!(restart_tilt_deg >= 0 && restart_tilt_deg <= 90)) fail("restart_tilt_deg", "must lie in 0..90");
    o.restart_tilt_deg = restart_tilt_deg;
    if (!levels.is_none()) {
        o.levels.clear();
        for (py::handle l : levels) {
            auto pair = l.cast<std::pair<int, double>>();
            o.levels.push_back({pair.first, pair.second});
        }
    }
    check_registration(s, target, o);
    RegistrationResult r;
    {
        py::gil_scoped_release unlocked;
        if (!pr.r.has_context) {
            create_context(pr.r.ctx, pr.device);
            pr.r.has_context = true;
        }
        r = register_volume(pr.r.ctx, s, *vol, target, init, o);
    }
    py::dict out = py::module_::import("json").attr("loads")(registration_json(r, o).dump());
    out["transform"] = to_numpy(r.transform);
    return out;
}

}  // namespace
}  // namespace sc

PYBIND11_MODULE(slicecast, m) {
    using namespace sc;
    m.doc() = "slicecast: headless volume rendering on Vulkan, checked against a CPU reference (docs/PYTHON.md)";
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const UserError& e) {
            PyErr_SetString(PyExc_ValueError, e.what());
        }
    });

    py::class_<PyVolume>(m, "Volume", "A scalar volume: voxels [z, y, x], spacing, and where it lies (LPS, mm).")
        .def(py::init(&volume_from_array), py::arg("array"), py::arg("spacing_mm") = py::make_tuple(1.0, 1.0, 1.0),
             py::arg("origin_mm") = py::none(), py::arg("direction") = py::none(), py::arg("copy") = false,
             "From a numpy array indexed [z, y, x]; origin_mm is voxel (0, 0, 0) and direction's columns the\n"
             "directions of the x, y, z index axes, both in LPS (without either, the box is axis-aligned and centred).\n"
             "uint8, int8, uint16, int16 and float32 arrays in C order are shared, not copied, unless copy=True;\n"
             "int32, uint32 and float64 become float32.")
        .def_property_readonly("shape", [](const PyVolume& p) { return py::make_tuple(p.v->dims.z, p.v->dims.y, p.v->dims.x); })
        .def_property_readonly("dtype", [](const PyVolume& p) { return std::string(kept_type_name(voxel_type(*p.v))); },
                               "the type the voxels are kept in")
        .def_property_readonly("spacing_mm", [](const PyVolume& p) { return py::make_tuple(p.v->spacing.x, p.v->spacing.y, p.v->spacing.z); })
        .def_property_readonly("origin_mm", [](const PyVolume& p) {
            glm::dvec3 o = patient_origin(*p.v);
            return py::make_tuple(o.x, o.y, o.z);
        })
        .def_property_readonly("direction", [](const PyVolume& p) {
            py::array_t<double> d({3, 3});
            for (int c = 0; c < 3; ++c)
                for (int r = 0; r < 3; ++r) d.mutable_at(r, c) = p.v->direction[c][r];
            return d;
        })
        .def_property_readonly("scale", [](const PyVolume& p) { return p.v->scale; }, "value = stored * scale + offset")
        .def_property_readonly("offset", [](const PyVolume& p) { return p.v->offset; })
        .def_property_readonly("source", [](const PyVolume& p) { return p.v->source; })
        .def_property_readonly("warnings", [](const PyVolume& p) { return p.v->warnings; })
        .def_property_readonly("array", [](py::object self) { return voxel_view(self.cast<const PyVolume&>(), self); },
                               "the stored voxels, [z, y, x], read-only and without a copy");

    m.def(
        "load",
        [](const std::string& path, const std::string& series) {
            py::gil_scoped_release unlocked;
            return PyVolume{std::make_shared<const Volume>(load_volume(path, series))};
        },
        py::arg("path"), py::arg("series") = "", "Reads a volume file (NRRD, NIfTI-1, MetaImage, DICOM, raw + sidecar).");

    py::class_<PyRenderer>(m, "Renderer", "Keeps one Vulkan device, and the set-up of the last scene and volume, between calls.")
        .def(py::init([](py::object device) { return std::make_unique<PyRenderer>(device.is_none() ? -1 : device.cast<int>()); }),
             py::arg("device") = py::none())
        .def("render", &render, py::arg("scene"), py::arg("volume") = py::none(),
             "One frame, (height, width, channels) float32: R, G, B, A premultiplied, or L, I for X-ray.")
        .def("render_poses", &render_poses, py::arg("scene"), py::arg("poses"), py::arg("volume") = py::none(),
             "One frame per pose, (N, height, width, channels), the volume set up once.")
        .def("register", &register_pose, py::arg("scene"), py::arg("target"), py::arg("init"), py::arg("volume") = py::none(),
             py::arg("levels") = py::none(), py::arg("measure") = "ncc", py::arg("max_evaluations") = 300,
             py::arg("restart_tilt_deg") = RegisterOptions{}.restart_tilt_deg,
             "The volume's rigid pose (world from volume) whose DRR best matches `target` (a path, or an array of L, NaN where "
             "invalid), from the 4 x 4 `init`; levels: [(binning, step), ...] coarse to fine (docs/REGISTRATION.md). Returns "
             "RESULT.json's fields, the transform a 4 x 4 array.")
        .def_property_readonly("device", [](const PyRenderer& p) { return p.ready ? device_name(p.r) : std::string(); },
                               "the device the last frame was rendered on")
        .def_property_readonly(
            "last_frame",
            [](const PyRenderer& p) {
                py::dict d;
                d["setup_ms"] = p.setup_ms;  // the last call's set-up; 0 when it reused the one before
                d["render_ms"] = p.last.milliseconds;
                d["samples"] = p.last.samples;
                d["skipped"] = p.last.skipped;
                d["memory_bytes"] = p.last.memory_bytes;
                return d;
            },
            "what the last call measured in C++: set-up and render times (ms), samples taken and skipped, memory held");

    m.def(
        "register",
        [](const py::object& scene, const py::object& target, const py::object& init, const py::object& volume, const py::object& levels,
           const std::string& measure, int max_evaluations, double restart_tilt_deg, const py::object& device) {
            PyRenderer pr(device.is_none() ? -1 : device.cast<int>());
            return register_pose(pr, scene, target, init, volume, levels, measure, max_evaluations, restart_tilt_deg);
        },
        py::arg("scene"), py::arg("target"), py::arg("init"), py::arg("volume") = py::none(), py::arg("levels") = py::none(),
        py::arg("measure") = "ncc", py::arg("max_evaluations") = 300, py::arg("restart_tilt_deg") = RegisterOptions{}.restart_tilt_deg,
        py::arg("device") = py::none(),
        "Renderer().register(...) on a device of its own (a Renderer keeps one between registrations).");
    m.def(
        "moved_pose",
        [](const std::vector<double>& params, const py::object& start, const std::vector<double>& centre) {
            if (params.size() != 6) fail("params", "needs 6 numbers: a rotation vector in degrees, then a translation in mm");
            if (centre.size() != 3) fail("centre", "needs 3 numbers");
            PoseParams p;
            std::copy(params.begin(), params.end(), p.begin());
            const glm::dmat4 m = moved_pose(p, rigid_from(start, "start"), {centre[0], centre[1], centre[2]});
            return to_numpy(m);
        },
        py::arg("params"), py::arg("start"), py::arg("centre"),
        "cpu/registration.h: Tr(centre + t) R(r) Tr(-centre) start, params = (r in degrees, t in mm), as register searches");
    m.def(
        "camera_matrix",
        [](const py::object& scene) {
            PyRenderer pr(-1);
            json j;
            std::string where;
            auto [s, vol] = scene_and_volume(pr, scene, py::none(), j, where);
            if (s.camera.geometry == Geometry::Orbit) fail(where, "camera.projection: a projection matrix needs a detector or matrix camera");
            glm::dmat3 M = s.camera.matrix_m;
            glm::dvec3 p = s.camera.matrix_p;
            if (s.camera.geometry == Geometry::Detector) {
                const glm::dmat4x3 P = detector_matrix(s.camera, *vol);
                M = glm::dmat3(P[0], P[1], P[2]), p = P[3];
            }
            py::array_t<double> out({3, 4});
            for (int r = 0; r < 3; ++r) {
                for (int c = 0; c < 3; ++c) out.mutable_at(r, c) = M[c][r];
                out.mutable_at(r, 3) = p[r];
            }
            return out;
        },
        py::arg("scene"),
        "The scene's 3 x 4 projection P (world mm to pixel coordinates, pixel (i, j)'s centre at (i + 1/2, j + 1/2); "
        "docs/CONVENTIONS.md, \"Projection geometry\"), before volume.transform");
    m.def(
        "error_points",
        [](const py::object& scene) {
            PyRenderer pr(-1);
            json j;
            std::string where;
            auto [s, vol] = scene_and_volume(pr, scene, py::none(), j, where);
            const std::vector<glm::dvec3> pts = error_points(*vol, s.volume);
            py::array_t<double> out({py::ssize_t(pts.size()), py::ssize_t(3)});
            for (size_t i = 0; i < pts.size(); ++i)
                for (int k = 0; k < 3; ++k) out.mutable_at(py::ssize_t(i), k) = pts[i][k];
            const glm::dvec3 c = volume_centre(*vol, s.volume);
            py::dict d;
            d["points"] = out;
            d["centre"] = py::make_tuple(c.x, c.y, c.z);
            return d;
        },
        py::arg("scene"),
        "The points mTRE averages over and the volume's centre, both in the volume's own frame (cpu/registration.h)");
    m.def("read_exr", [](const std::string& path) { return to_numpy(read_exr(path)); }, py::arg("path"),
          "An EXR frame as (height, width, channels) float32.");
    m.def("devices", [] {
        std::vector<std::string> names;
        for (const DeviceInfo& d : list_devices()) names.push_back(d.name);
        return names;
    });
    m.def("_validation_errors", &process_validation_errors, "error-severity messages of the validation layer so far");
}
