#pragma once
// Sweeps (docs/RESULTS.md, "How the sweep measures"): scenes x methods x parameters, each point
// measured by the protocol of tools/runs/measure.h and compared with a converged reference; the
// references and fragmented-line databases are cached under out/cache.
#include <string>

namespace sc {

// Runs every point of SWEEP.json and writes results.json (through a temporary renamed into
// place); a point that cannot run is listed under "skipped" with its reason. Returns 0.
int run_sweep(const std::string& sweep_path, const std::string& out_path, int device);

}  // namespace sc
