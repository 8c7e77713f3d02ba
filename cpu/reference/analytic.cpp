#include "cpu/reference/analytic.h"
#include "cpu/camera.h"
#include "cpu/error.h"
#include "cpu/geometry.h"
#include "cpu/parallel.h"
#include "cpu/phantom.h"
#include <cmath>

namespace sc {

Image shepp_logan_xray_image(const Scene& s) {
    if (s.volume.phantom != "shepp-logan" || !s.volume.file.empty())
        fail(s.path, "render.method: analytic images exist for the shepp-logan phantom only");
    if (s.render.mode != Mode::Xray) fail(s.path, "render.mode: analytic images are X-ray images (mode xray)");
    if (s.xray.mu_offset < 0) fail(s.path, "xray.mu_offset: must be >= 0 for the analytic image (mu would clip at 0)");
    if (std::isfinite(s.xray.knee)) fail(s.path, "xray.model: the analytic image takes a linear mapping (a knee bends the phantom's sums)");
    Volume shape;  // only the geometry: voxel centres span the extent
    shape.dims = s.volume.size;
    shape.spacing = glm::dvec3(s.volume.extent_mm) / glm::dvec3(s.volume.size - 1);
    const CameraFrame f = make_frame(s.camera, shape, s.output.width, s.output.height);
    Image img = make_image(s.output.width, s.output.height, output_channels(Mode::Xray));
    parallel_for(size_t(s.output.height), [&](size_t row) {
        const int v = int(row);
        for (int u = 0; u < s.output.width; ++u) {
            Ray r = pixel_ray(f, u, v);
            Interval iv = ray_path(r, half_extent(shape), s.camera.perspective);
            double L = 0;
            if (!iv.empty())
                L = s.xray.mu_scale * shepp_logan_line_integral(r.origin, r.dir, iv.t0, iv.t1, s.volume.extent_mm) +
                    s.xray.mu_offset * (iv.t1 - iv.t0);
            img.at(u, v, 0) = float(L);
            img.at(u, v, 1) = float(std::exp(-L));
        }
    });
    return img;
}

}  // namespace sc
