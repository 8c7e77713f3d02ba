#pragma once
// The one way slicecast spreads CPU work over the cores: the reference ray caster, its error
// bounds, the exact phantom image, the database build and its renderer all call this.
#include <cstddef>
#include <functional>

namespace sc {

// Calls body(i) for every i in [0, count), the indices handed out one at a time to one thread per
// core (rows and blocks differ in cost, so a fixed split would leave cores idle). While they work,
// `poll`, if given, runs on the calling thread about every 50 ms (progress, interruption).
void parallel_for(size_t count, const std::function<void(size_t)>& body, const std::function<void()>& poll = {});

}  // namespace sc
