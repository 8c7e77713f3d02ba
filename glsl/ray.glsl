// The camera rays and the samples they take, one definition for every shader that must agree
// with the compute ray caster sample for sample (raycast.comp, the slicing fragments).
// Mirrors cpu/camera.cpp (pixel_ray) and cpu/geometry.cpp (ray_box, ray_samples).

struct Ray { vec3 origin; vec3 dir; };

// The ray through the centre of `pixel` (docs/CONVENTIONS.md, Camera). right.w is tan(fov/2)
// (perspective) or half the image height in mm (orthographic).
Ray camera_ray(ivec2 pixel, ivec2 size, bool perspective, vec3 eye, vec3 forward, vec4 right, vec3 up) {
    float aspect = float(size.x) / float(size.y);
    float x = (2.0 * (float(pixel.x) + 0.5) / float(size.x) - 1.0) * aspect;
    float y = 1.0 - 2.0 * (float(pixel.y) + 0.5) / float(size.y);
    Ray r;
    if (perspective) {
        r.origin = eye;
        r.dir = normalize(forward + right.w * (x * right.xyz + y * up));
    } else {
        vec3 q = eye + right.w * (x * right.xyz + y * up);
        r.origin = q - dot(q, forward) * forward;  // on the plane through the world origin
        r.dir = forward;
    }
    return r;
}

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
// (cpu/geometry.h, ray_samples).
vec2 sample_range(Ray r, vec3 half_extent, float delta, float offset, bool perspective) {
    vec2 span = ray_box(r, half_extent);
    if (perspective) span.x = max(span.x, 0.0);
    float first = ceil(span.x / delta - offset), last = floor(span.y / delta - offset);
    if (perspective) first = max(first, offset > 0.0 ? 0.0 : 1.0);
    // A miss takes no sample; "last = first - 1" would not do it where first is past 2^24.
    if (!(span.y >= span.x)) return vec2(0.0, -1.0);
    return vec2(first, last);
}
