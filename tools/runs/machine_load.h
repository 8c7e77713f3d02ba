#pragma once
// CPU time used by other processes during a measurement (docs/BENCHMARKS.md): busy time of the
// whole machine from /proc/stat minus this process's own user+system time.
#include <cstdio>
#include <ctime>
#include <sys/resource.h>
#include <unistd.h>

namespace sc {

// Other processes busier than this, on average, make a measurement disturbed.
constexpr double kDisturbedCores = 0.25;

struct LoadSample {
    double machine_busy_s = 0, own_s = 0, wall_s = 0;
};

inline LoadSample sample_machine_load() {
    LoadSample s;
    if (FILE* f = std::fopen("/proc/stat", "r")) {
        unsigned long long user, nice, sys, idle, iowait, irq, softirq, steal;
        if (std::fscanf(f, "cpu %llu %llu %llu %llu %llu %llu %llu %llu", &user, &nice, &sys, &idle, &iowait, &irq,
                        &softirq, &steal) == 8)
            s.machine_busy_s = double(user + nice + sys + irq + softirq + steal) / double(sysconf(_SC_CLK_TCK));
        std::fclose(f);
    }
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    s.own_s = ru.ru_utime.tv_sec + ru.ru_utime.tv_usec * 1e-6 + ru.ru_stime.tv_sec + ru.ru_stime.tv_usec * 1e-6;
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    s.wall_s = ts.tv_sec + ts.tv_nsec * 1e-9;
    return s;
}

// Average number of cores other processes kept busy between two samples.
inline double other_process_cores(const LoadSample& a, const LoadSample& b) {
    double wall = b.wall_s - a.wall_s;
    if (wall <= 0) return 0;
    double others = (b.machine_busy_s - a.machine_busy_s) - (b.own_s - a.own_s);
    return others > 0 ? others / wall : 0;
}

}  // namespace sc
