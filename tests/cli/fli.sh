#!/usr/bin/env bash
# slicecast fli build through the command line: parameters that make no sense, a memory budget,
# and an interruption, each refused with one line naming the option, and no database left behind.
set -u
bin="$1"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
cd "$work"
failures=0
scene='{"volume":{"phantom":"shepp-logan","size":[24,24,24]},"xray":{"mu_scale":0.01},"render":{"mode":"xray"},"output":{"width":16,"height":16}}'
echo "$scene" > s.json
expect_error() {  # name, expected substring, command...
    local name="$1" want="$2"; shift 2
    rm -f db.fli
    "$@" >stdout.txt 2>stderr.txt; local rc=$?
    if [ "$rc" -ne 1 ] || [ "$(wc -l < stderr.txt)" -ne 1 ] || ! grep -q -- "$want" stderr.txt || [ -e db.fli ] || ls .db* >/dev/null 2>&1; then
        echo "FAIL $name: rc=$rc, want '$want'"; sed 's/^/  /' stderr.txt; failures=$((failures+1))
    else
        echo "ok   $name: $(cat stderr.txt)"
    fi
}
expect_error "overlap >= block" "--overlap" "$bin" fli build s.json -o db.fli --block 4 --overlap 4
expect_error "theta 0" "--theta" "$bin" fli build s.json -o db.fli --theta 0
expect_error "phi 0" "--phi" "$bin" fli build s.json -o db.fli --phi 0
expect_error "block larger than the volume" "--block" "$bin" fli build s.json -o db.fli --block 30 --overlap 2
expect_error "unknown layout" "--layout" "$bin" fli build s.json -o db.fli --layout diagonal
expect_error "no output" "-o" "$bin" fli build s.json
expect_error "memory budget" "memory budget" "$bin" fli build s.json -o db.fli --theta 181 --phi 180 --memory-budget 10
expect_error "missing input" "missing.nrrd" "$bin" fli build missing.nrrd -o db.fli

# A build interrupted by SIGINT leaves neither the database nor its temporary file.
"$bin" fli build s.json -o db.fli --theta 64 --phi 64 >stdout.txt 2>stderr.txt &
pid=$!
# Wait until the build is under way (its time estimate is printed after the handlers are set),
# however slow the machine, then a little more.
for _ in $(seq 600); do grep -q "^time" stdout.txt 2>/dev/null && break; sleep 0.1; done
sleep 0.5
kill -INT $pid
wait $pid; rc=$?
if [ "$rc" -eq 1 ] && grep -q "interrupted" stderr.txt && [ ! -e db.fli ] && ! ls .db* >/dev/null 2>&1; then
    echo "ok   interrupted build: $(tail -1 stderr.txt | tr '\r' '\n' | tail -1)"
else
    echo "FAIL interrupted build: rc=$rc"; ls -la; sed 's/^/  /' stderr.txt; failures=$((failures+1))
fi

# A database built for one volume is refused for another, naming the database.
"$bin" fli build s.json -o db.fli --theta 5 --phi 4 >/dev/null 2>&1
sed 's/\[24,24,24\]/[20,24,24]/' s.json > other.json
expect_other() {
    "$bin" render other.json -o out.exr --set 'render={"method":"fli","mode":"xray","fli":{"database":"db.fli"}}' >/dev/null 2>stderr.txt; local rc=$?
    if [ "$rc" -eq 1 ] && grep -q "another volume" stderr.txt && [ ! -e out.exr ]; then echo "ok   database of another volume: $(cat stderr.txt)";
    else echo "FAIL database of another volume: rc=$rc"; cat stderr.txt; failures=$((failures+1)); fi
}
expect_other
echo "$failures failed"
[ "$failures" -eq 0 ]
