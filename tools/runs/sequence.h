#pragma once
// Frame sequences (docs/SEQUENCES.md): an orbit or a pose list rendered in one process, the volume,
// transfer function and pipelines set up once; numbered EXRs and a manifest.json that makes an
// interrupted run resumable.
#include <string>
#include <vector>

namespace sc {

struct SequenceRequest {
    std::string scene;                   // SCENE.json
    std::vector<std::string> overrides;  // --set key.path=value, applied to every frame
    int device = -1;                     // -1: the default device
    int orbit = 0;                       // frames of an orbit about z; 0: the poses file instead
    std::string orbit_axis = "z";
    double from_deg = 0, to_deg = 360;
    std::string poses, out_dir;          // out_dir empty: the scene's output file without its extension
    bool png = false;                    // a PNG preview beside each EXR
    // EXR compression of the frames written; empty: zip for one frame, rle for a sequence, whose
    // writing must stay out of the frame time on a device that renders on the CPU (docs/SEQUENCES.md).
    std::string compression;
    int shard = 0, shards = 1;           // render frames i with i % shards == shard
    bool dry_run = false;                // render every frame, write nothing: the rendering alone, timed
    size_t* rendered = nullptr;          // where given: gets the count of frames rendered (not kept)
};

// The folder a sequence writes into: out_dir, or the scene's output file without its extension.
std::string sequence_folder(const SequenceRequest& request);

// Renders the sequence, keeping frames an earlier run wrote; returns 0, or 130 when interrupted
// (SIGINT, SIGTERM) after the manifest was written. Bad input throws UserError before any frame.
int run_sequence(const SequenceRequest& request);

// run_sequence on each rank of an MPI job (tools/runs/ranks.h; one rank without mpirun): rank r of
// K renders shard r/K, and rank 0 merges the ranks' manifests into the one manifest.json (partial,
// with the missing poses listed, where a rank was interrupted or failed). The error of the lowest
// failing rank is thrown there; the others return 1.
int run_sequence_on_ranks(SequenceRequest request);

}  // namespace sc
