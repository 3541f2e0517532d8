#!/usr/bin/env bash
# Times the table 5.1 run (thesis §5.4, figure 5.4, on-line scenario) as a
# whole process, both ways in one run: `activeinf simulate --no-plots --json`
# and the thesis's listings in GNU Octave (table_5_1.m). Prints the median
# wall time of each over RUNS runs (default 21), interleaved so that both
# see the same load, and their ratio.
#
#   bash benches/octave/compare.sh [RUNS]
#
# Needs octave-cli (Debian: apt-get install octave) and builds the release
# binary first. CI does not run this.
set -euo pipefail

runs=${1:-21}
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
target=${CARGO_TARGET_DIR:-$root/target}

command -v octave-cli >/dev/null || { echo "compare.sh: octave-cli not found (apt-get install octave)" >&2; exit 1; }
cargo build --quiet --release --locked -p activeinf-cli --manifest-path "$root/Cargo.toml"
rust=("$target/release/activeinf" simulate --no-plots --json)
octave=(octave-cli --no-gui --norc --no-history --quiet "$here/table_5_1.m")

# Microseconds of one run of "$@", output discarded (EPOCHREALTIME: no fork
# of a clock program inside the timed interval).
micros() {
    local start=$EPOCHREALTIME
    "$@" >/dev/null 2>&1
    local end=$EPOCHREALTIME
    echo $(( ${end/./} - ${start/./} ))
}

median() { sort -n | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }

"${rust[@]}" >/dev/null # warm the page cache
(cd "$here" && "${octave[@]}" >/dev/null 2>&1) || true
rust_times=() octave_times=()
for _ in $(seq "$runs"); do
    rust_times+=("$(micros "${rust[@]}")")
    octave_times+=("$(cd "$here" && micros "${octave[@]}")")
done
r=$(printf '%s\n' "${rust_times[@]}" | median)
o=$(printf '%s\n' "${octave_times[@]}" | median)
inside=$(cd "$here" && octave-cli --no-gui --norc --no-history --quiet \
    --eval "t = tic; evalc('table_5_1'); printf('%.1f', 1e3 * toc(t))" 2>/dev/null)

printf 'runs: %d each, interleaved; machine: %s, %s cores\n' "$runs" \
    "$(lscpu | sed -n 's/^Model name: *//p' | head -1)" "$(nproc)"
awk -v r="$r" -v o="$o" -v inside="$inside" 'BEGIN {
    printf "activeinf simulate --no-plots --json  median %8.2f ms (whole process)\n", r / 1000
    printf "octave-cli table_5_1.m                median %8.2f ms (whole process; the listing alone: %s ms)\n", o / 1000, inside
    printf "ratio (Octave / activeinf, whole process): %.0f\n", o / r
}'
