// The camera rays and the samples they take, one definition for every shader that must agree
// with the compute ray caster sample for sample (raycast.comp, slice_range.comp). Reads `frame`
// (glsl/shared.h, FrameParams). Mirrors cpu/camera.cpp (pixel_ray) and cpu/geometry.cpp
// (ray_box, ray_samples).

struct Ray { vec3 origin; vec3 dir; };

bool perspective() { return frame.perspective > 0.5; }

// The ray through the centre of `pixel` (docs/CONVENTIONS.md, Camera) of the camera at `eye`
// with the lens vectors of cpu/camera.h (orthographic: the view's axes and half height).
Ray camera_ray(ivec2 pixel, vec3 eye, vec3 forward, vec3 right, vec3 up, float lens) {
    float aspect = float(frame.image.x) / float(frame.image.y);
    float x = (2.0 * (float(pixel.x) + 0.5) / float(frame.image.x) - 1.0) * aspect;
    float y = 1.0 - 2.0 * (float(pixel.y) + 0.5) / float(frame.image.y);
    Ray r;
    if (perspective()) {
        r.origin = eye;
        r.dir = normalize(forward + lens * (x * right + y * up));
    } else {
        vec3 q = eye + lens * (x * right + y * up);
        r.origin = q - dot(q, forward) * forward;  // on the plane through the world origin
        r.dir = forward;
    }
    return r;
}
Ray camera_ray(ivec2 pixel) { return camera_ray(pixel, frame.eye, frame.forward, frame.right, frame.up, frame.lens); }

// Slab method (as cpu/geometry.cpp's ray_box): a ray parallel to a slab lies inside it for every t
// or misses the box. Dividing by a stand-in for zero instead gives spans of 1e30 that a sample loop
// cannot step through in float. A miss returns an empty span (y < x) near zero.
vec2 ray_box(Ray r, vec3 half_extent) {
    vec2 span = vec2(-3.0e38, 3.0e38);
    for (int a = 0; a < 3; ++a) {
        if (r.dir[a] == 0.0) {
            if (abs(r.origin[a]) > half_extent[a]) return vec2(1.0, 0.0);
            continue;
        }
        float ta = (-half_extent[a] - r.origin[a]) / r.dir[a], tb = (half_extent[a] - r.origin[a]) / r.dir[a];
        span = vec2(max(span.x, min(ta, tb)), min(span.y, max(ta, tb)));
    }
    return span;
}

// The indices k of the samples t_k = (k + offset) * delta that lie in the closed box: x first,
// y last (y < x: none). Perspective takes only samples strictly in front of the eye
// (cpu/geometry.h, ray_path and ray_samples).
// The part of the ray inside the box, in front of the eye under perspective (cpu/geometry.h, ray_path).
vec2 ray_span(Ray r) {
    vec2 span = ray_box(r, frame.box_half);
    if (perspective()) span.x = max(span.x, 0.0);
    return span;
}

vec2 sample_range(Ray r, float offset) {
    vec2 span = ray_span(r);
    float first = ceil(span.x / frame.delta - offset), last = floor(span.y / frame.delta - offset);
    if (perspective()) first = max(first, offset > 0.0 ? 0.0 : 1.0);
    // A miss takes no sample; "last = first - 1" would not do it where first is past 2^24.
    if (!(span.y >= span.x)) return vec2(0.0, -1.0);
    return vec2(first, last);
}
