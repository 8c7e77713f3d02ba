#!/usr/bin/env bash
# slicecast register (issue 17, docs/REGISTRATION.md): a target rendered at a known pose is
# registered from a start 8.7 mm off (mTRE); RESULT.json holds what the docs say and serves as an
# init; bad input is one line, exit 1, and no RESULT.json.
bin="$1"
source "$(dirname "$0")/common.sh"
cat > s.json <<'JSON'
{"volume": {"phantom": "shepp-logan", "size": [48, 48, 48]}, "xray": {"mu_scale": 0.02},
 "camera": {"projection": "detector", "source_to_isocenter_mm": 800, "source_to_detector_mm": 1000,
            "detector": {"pixels": [64, 48], "spacing_mm": [8, 8]}, "primary_deg": 20},
 "render": {"method": "raycast-gpu", "mode": "xray", "step": 1}}
JSON
truth='[[0.99756405,-0.06975647,0,6],[0.06975647,0.99756405,0,-4],[0,0,1,3],[0,0,0,1]]'  # 4 degrees about z
echo '[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]' > init.json
"$bin" render s.json --set "volume.transform=$truth" -o target.exr --no-preview >/dev/null 2>&1
"$bin" register s.json --target target.exr --init init.json -o result.json --levels 4,2,1 --steps 1,1,1 >out.txt 2>err.txt; rc=$?
check "registers, quietly" '[ $rc -eq 0 ] && [ ! -s err.txt ] && grep -q "registered in" out.txt'
# The result's transform against the truth: every entry of R within 1e-3, t within 0.2 mm.
check "RESULT.json: transform near the truth, the documented fields" "/usr/bin/python3 - <<PY
import json
r = json.load(open('result.json')); t = $truth
assert all(k in r for k in ('transform', 'similarity', 'iterations', 'drrs', 'seconds', 'levels')), r.keys()
assert r['similarity']['measure'] == 'ncc' and r['similarity']['value'] > 0.999, r['similarity']
assert len(r['levels']) == 3 and sum(l['evaluations'] for l in r['levels']) == r['drrs']
for i in range(3):
    for j in range(3): assert abs(r['transform'][i][j] - t[i][j]) < 1e-3, (i, j, r['transform'])
    assert abs(r['transform'][i][3] - t[i][3]) < 0.2, (i, r['transform'])
PY"
"$bin" register s.json --target target.exr --init result.json -o again.json --levels 1 --steps 1 --measure gc >/dev/null 2>err.txt; rc=$?
check "a RESULT.json serves as the init" '[ $rc -eq 0 ] && [ -s again.json ] && [ ! -s err.txt ]'

expect_error() {  # name, expected substring, command...
    local name="$1" want="$2"; shift 2
    rm -f bad.json
    "$@" >/dev/null 2>err.txt; local rc=$?
    check "$name: one line, exit 1, no result" '[ $rc -eq 1 ] && [ "$(wc -l < err.txt)" -eq 1 ] && grep -q -- "$want" err.txt && [ ! -e bad.json ]' || sed 's/^/  /' err.txt
}
"$bin" render s.json --set camera.detector.pixels=[60,48] -o small.exr --no-preview >/dev/null 2>&1
expect_error "target of another size" "target: 60 x 48 pixels, the detector of s.json has 64 x 48" "$bin" register s.json --target small.exr --init init.json -o bad.json
echo '[[1,0,0,0],[0,1,0,0],[0,0,1.5,0],[0,0,0,1]]' > scaled.json
expect_error "init not rigid" "scaled.json: transform: must be rigid" "$bin" register s.json --target target.exr --init scaled.json -o bad.json
oiiotool --create 64x48 1 --chnames I -d half -o dark.exr >/dev/null 2>&1
expect_error "target with no valid pixel" "dark.exr" "$bin" register s.json --target dark.exr --init init.json -o bad.json
expect_error "missing target" "nope.exr" "$bin" register s.json --target nope.exr --init init.json -o bad.json
expect_error "raycast-cpu" "render.method: registration renders its DRRs with raycast-gpu" "$bin" register s.json --set render.method=raycast-cpu --target target.exr --init init.json -o bad.json
expect_error "composite" "render.mode" "$bin" register s.json --set render.mode=composite --target target.exr --init init.json -o bad.json
expect_error "a level that does not divide" "binning 5 x 5 does not divide the 64 x 48 image" "$bin" register s.json --levels 5,1 --target target.exr --init init.json -o bad.json
expect_error "steps for other levels" "--steps: 1 steps for 2 levels" "$bin" register s.json --levels 2,1 --steps 1 --target target.exr --init init.json -o bad.json
expect_error "restart tilt out of range" "--restart-tilt-deg: must lie in 0..90" "$bin" register s.json --restart-tilt-deg 120 --target target.exr --init init.json -o bad.json
expect_error "unknown measure" "--measure: 'mi'" "$bin" register s.json --measure mi --target target.exr --init init.json -o bad.json
cp init.json keep.json
"$bin" register s.json --target target.exr --init keep.json -o keep.json >/dev/null 2>err.txt; rc=$?
check "the init as the output: refused, kept" '[ $rc -eq 1 ] && grep -q "is also an input" err.txt && cmp -s keep.json init.json'
expect_error "missing options" "usage: slicecast register" "$bin" register s.json --target target.exr
echo "$failures failed"
[ "$failures" -eq 0 ]
