#!/usr/bin/env bash
# Bad input through the command line: each case must exit non-zero with one line on stderr
# naming the file or field, leave no output file, and not crash (exit code 1, not a signal).
# Runs with SLICECAST_VALIDATION=1 (ctest sets it): a validation message would be a second line on
# stderr and fail the case, and a good run must leave stderr empty and exit 0.
set -u
bin="$1"; root="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
cd "$work"
failures=0
expect_error() {  # name, expected substring, command...
    local name="$1" want="$2"; shift 2
    rm -rf out.exr out.png
    "$@" >stdout.txt 2>stderr.txt; local rc=$?
    local lines; lines=$(wc -l < stderr.txt)
    if [ "$rc" -ne 1 ] || [ "$lines" -ne 1 ] || ! grep -q -- "$want" stderr.txt || [ -e out.exr ] || [ -e out.png ]; then
        echo "FAIL $name: rc=$rc, stderr lines=$lines, want '$want'"; sed 's/^/  /' stderr.txt; failures=$((failures+1))
    else
        echo "ok   $name: $(cat stderr.txt)"
    fi
}
scene='{"volume":{"phantom":"shepp-logan","size":[16,16,16]},"output":{"width":16,"height":16}}'
echo "$scene" > good.json
expect_error "missing scene" "nope.json" "$bin" render nope.json -o out.exr
echo '{"volume": ' > bad.json
expect_error "invalid JSON" "invalid JSON" "$bin" render bad.json -o out.exr
expect_error "unknown key" "render.stepp: unknown key" "$bin" render good.json -o out.exr --set render.stepp=1
expect_error "wrong type" "render.step: must be a number" "$bin" render good.json -o out.exr --set 'render.step="x"'
expect_error "set value not JSON" "set camera: invalid JSON" "$bin" render good.json -o out.exr --set 'camera={"azimuth_deg": 1e400}'
expect_error "zero width" "output.width" "$bin" render good.json -o out.exr --set output.width=0
expect_error "absurd size" "output.width" "$bin" render good.json -o out.exr --set output.width=100000
expect_error "elevation 90" "camera.elevation_deg" "$bin" render good.json -o out.exr --set camera.elevation_deg=90
expect_error "unknown mode" "render.mode" "$bin" render good.json -o out.exr --set render.mode=foo
expect_error "workgroup not WxH" "render.workgroup" "$bin" render good.json -o out.exr --set render.workgroup=8
expect_error "workgroup too large" "render.workgroup" "$bin" render good.json -o out.exr --set render.workgroup=64x64
expect_error "table lookup off raycast-gpu" "render.table_lookup" "$bin" render good.json -o out.exr --set render.method=raycast-cpu --set render.table_lookup=buffer
expect_error "shading in X-ray" "render.shading: mode xray is not shaded" "$bin" render good.json -o out.exr --set render.mode=xray --set 'render.shading={}'
expect_error "shading coefficient" "render.shading.specular: must lie in" "$bin" render good.json -o out.exr --set 'render.shading={"specular":2}'
expect_error "volume fetch off raycast-gpu" "render.volume_fetch" "$bin" render good.json -o out.exr --set render.method=slices-va3d --set render.volume_fetch=buffer
expect_error "table size off pre-integration" "render.preintegration_table: sizes the composite" "$bin" render good.json -o out.exr --set render.preintegration_table=1024
expect_error "table size for an exact xray segment" "render.preintegration_table: sizes the composite" "$bin" render good.json -o out.exr --set render.mode=xray --set render.classification=pre-integrated --set render.preintegration_table=1024
expect_error "table size too large" "render.preintegration_table" "$bin" render good.json -o out.exr --set render.classification=pre-integrated --set render.preintegration_table=8192
expect_error "volume fetch unknown" "render.volume_fetch" "$bin" render good.json -o out.exr --set render.volume_fetch=texture
expect_error "skip lookups unknown" "render.skip_lookups" "$bin" render good.json -o out.exr --set render.skip_lookups=lane
expect_error "skip lookups off raycast-gpu" "render.skip_lookups: subgroup is a raycast-gpu variant" "$bin" render good.json -o out.exr --set render.method=raycast-cpu --set render.skip_lookups=subgroup
expect_error "buffer fetch for an exact integral" "render.volume_fetch: buffer is a variant of the sampled sum, not of siddon" "$bin" render good.json -o out.exr --set render.mode=xray --set render.integration=siddon --set render.volume_fetch=buffer
expect_error "volume transform not rigid" "volume.transform: must be rigid" "$bin" render good.json -o out.exr --set 'volume.transform=[[1,0,0,0],[0,1,0,0],[0,0,2,0],[0,0,0,1]]'
expect_error "brick size zero" "render.brick_voxels: must be between 1 and 4095" "$bin" render good.json -o out.exr --set render.brick_voxels=0
expect_error "bricks on the CPU" "render.brick_voxels: bricks are a device texture layout" "$bin" render good.json -o out.exr --set render.method=raycast-cpu --set render.brick_voxels=8
expect_error "bricks with buffer fetch" "render.brick_voxels: volume_fetch buffer" "$bin" render good.json -o out.exr --set render.volume_fetch=buffer --set render.brick_voxels=8
expect_error "device memory not positive" "render.device_memory_mb" "$bin" render good.json -o out.exr --set render.device_memory_mb=0
expect_error "volume over the device memory" "good.json: the volume's 1 bricks that may contribute, of 16 x 16 x 16 texels, need 0.02 MiB of device memory (one image 0.02 MiB); render.device_memory_mb allows 0.01 MiB" "$bin" render good.json -o out.exr --set render.device_memory_mb=0.01
expect_error "missing volume file" "missing.nrrd" "$bin" render good.json -o out.exr --set 'volume={"file":"missing.nrrd"}' --set 'transfer_function={"preset":"ct-bone"}'
expect_error "file volume without a transfer function" "transfer_function: required" "$bin" render good.json -o out.exr --set 'volume={"file":"v.nrrd"}'
mkdir -p ro && chmod 555 ro
if [ "$(id -u)" -ne 0 ]; then  # root writes anywhere; the folder check is then tested through /proc
    expect_error "output folder not writable" "not writable" "$bin" render good.json -o ro/out.exr
fi
expect_error "output folder cannot be made" "cannot create folder" "$bin" render good.json -o /proc/none/out.exr
mkdir -p folder.nrrd
# A folder is read as a DICOM series.
expect_error "volume path is a folder without DICOM" "folder.nrrd: no DICOM series in this folder" "$bin" info folder.nrrd
{ head -c 128 /dev/zero; printf 'DICM\002\000\000\000UL\004\000'; } > broken.dcm
expect_error "broken DICOM file" "broken.dcm: not a DICOM image" "$bin" info broken.dcm
printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n' > tiny.nrrd
head -c 8 /dev/zero >> tiny.nrrd
expect_error "series for a non-DICOM file" "tiny.nrrd: volume.series" "$bin" render good.json -o out.exr --set 'volume={"file":"tiny.nrrd","series":"1.2.3"}' --set 'transfer_function={"preset":"ct-bone"}'
expect_error "series for a phantom" "volume.series" "$bin" render good.json -o out.exr --set 'volume={"phantom":"shepp-logan","series":"1.2.3"}'
printf 'xxxx' > bad.nii
expect_error "malformed nifti" "bad.nii" "$bin" info bad.nii
expect_error "gpu tricubic" "render.filter" "$bin" render good.json -o out.exr --set render.filter=tricubic

# Malformed volumes.
printf 'NRRD0004\ntype: float\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\n' > trunc.nrrd; head -c 100 /dev/zero >> trunc.nrrd
expect_error "truncated nrrd data" "truncated" "$bin" info trunc.nrrd
printf 'NRRD0004\ntype: complex\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\n' > type.nrrd
expect_error "unsupported type" "type" "$bin" info type.nrrd
expect_error "unknown frame" "volume.frame" "$bin" render good.json -o out.exr --set volume.frame=world
# A sheared grid (axes not orthogonal, as a gantry tilt leaves them) in the patient frame.
printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nspace: LPS\nspace directions: (1,0,0) (0,1,0) (0,0.3,1)\nencoding: raw\n\n' > sheared.nrrd
head -c 64 /dev/zero >> sheared.nrrd
expect_error "sheared grid in the patient frame" "sheared.nrrd: orientation" "$bin" render good.json -o out.exr --set 'volume={"file":"sheared.nrrd","frame":"patient"}' --set 'transfer_function={"preset":"ct-bone"}'
printf 'NDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n' > short.mha; head -c 10 /dev/zero >> short.mha
expect_error "truncated metaimage" "short.mha: data truncated" "$bin" info short.mha
printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 100000 100000 100000\nencoding: raw\n\n' > huge.nrrd
expect_error "over memory budget" "memory budget" "$bin" info huge.nrrd
printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4294967296 4294967296 4294967296\nencoding: raw\n\n' > overflow.nrrd
expect_error "overflowing sizes" "sizes" "$bin" info overflow.nrrd
printf 'NRRD0004\ntype: uint8\ndimension: 3\n' > header.nrrd
expect_error "truncated header" "header.nrrd" "$bin" info header.nrrd
printf 'NRRD0004\ntype: float\ndimension: 3\nsizes: 1 1 2\nencoding: raw\n\n' > nan.nrrd; printf '\x00\x00\xc0\x7f\x00\x00\x80\x3f' >> nan.nrrd
expect_error "NaN voxel" "NaN" "$bin" info nan.nrrd
printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: gzip\n\n' > gz.nrrd; printf 'garbage' >> gz.nrrd
expect_error "corrupt gzip" "gz.nrrd" "$bin" info gz.nrrd
head -c 200 /dev/zero > short.nii
expect_error "truncated nifti header" "short.nii" "$bin" info short.nii
expect_error "diff of missing files" "a.exr" "$bin" diff a.exr b.exr
expect_error "info: unknown key in a scene" "render.stepp: unknown key" "$bin" info good.json --set render.stepp=1
expect_error "info: --set on a volume file" "--set: only for a scene" "$bin" info trunc.nrrd --set render.step=1

# Numbers on the command line, and sweep files without their fields: one line, exit 1.
expect_error "conformance size not a number" "--size: 'x' is not an integer" "$bin" conformance --size x
expect_error "conformance size out of range" "--size: 4 must lie in 8..2048" "$bin" conformance --size 4
expect_error "bench device not a number" "--device: 'x' is not an integer" "$bin" bench --sweep s.json -o r.json --device x
expect_error "orbit not an integer" "--orbit: '1e3' is not an integer" "$bin" render good.json --orbit 1e3
echo '{"scenes": [{"scene": "good.json"}], "methods": []}' > noname.json
expect_error "sweep scene without a name" "noname.json: scenes: name: needs a string" "$bin" bench --sweep noname.json -o r.json
echo '{"scenes": [{"name": "a", "scene": "good.json"}], "methods": [{"vary": {}}]}' > nomethod.json
expect_error "sweep method without a method" "nomethod.json: methods: method: needs a string" "$bin" bench --sweep nomethod.json -o r.json

# A camera inside the volume under perspective renders (it is allowed), with validation on and
# nothing on stderr.
if "$bin" render good.json -o inside.exr --no-preview --set camera.distance_mm=10 >/dev/null 2>stderr.txt && [ -s inside.exr ] && [ ! -s stderr.txt ]; then
    echo "ok   camera inside the volume renders, stderr empty"
else
    echo "FAIL camera inside the volume"; sed 's/^/  /' stderr.txt; failures=$((failures+1))
fi
for m in raycast-gpu slices-va3d shells slices-oa2d-trilinear; do
    if "$bin" render good.json -o ok.exr --no-preview --set render.method=$m >/dev/null 2>stderr.txt && [ ! -s stderr.txt ]; then
        echo "ok   $m renders with validation on, stderr empty"
    else
        echo "FAIL $m with validation on"; sed 's/^/  /' stderr.txt; failures=$((failures+1))
    fi
done
echo "$failures failed"
[ "$failures" -eq 0 ]
