#pragma once
// The measurement protocol of docs/BENCHMARKS.md, shared by bench and bench --sweep: a first
// frame timed with its set-up, two warm-up frames, then rounds of frames interleaved across the
// variants; a run with more than kDisturbedCores of other load is logged and measured again,
// three times at most.
#include "cpu/image.h"
#include "renderer/render.h"
#include <string>
#include <vector>

namespace sc {

struct Variant {
    std::string label;
    Scene scene;
    Volume vol;
    Renderer r;
    double first_ms = 0;
    std::vector<double> ms;
    FrameStats stats;
    Image last;  // the last frame rendered
    // bench --views: the scenes of the views each measured unit renders, in batches of
    // render.batch (render_frames); empty: a unit is one frame of `scene`.
    std::vector<Scene> views;
};

// N views of `s` turned 360/N degrees apart about z: the orbit's azimuth or the detector's primary
// angle (a matrix camera is left as it is: every view the same).
std::vector<Scene> turned_views(const Scene& s, int n);

struct MeasureResult {
    double other_cores = 0;              // of the run kept
    std::vector<std::string> rejected;   // one line per disturbed run measured again
};

// Loads each variant's volume, initialises its renderer (device -1: the default), and measures.
MeasureResult measure(std::vector<Variant*>& variants, int frames, int device);
void release(std::vector<Variant*>& variants);
double median_of(std::vector<double> v);

}  // namespace sc
