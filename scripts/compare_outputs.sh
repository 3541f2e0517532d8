#!/usr/bin/env bash
# Compares what the `activeinf` binary prints for the shipped configurations
# and examples between a base commit and the working tree: simulate (summary,
# trajectory.csv), stability, derive, the inspection commands, observe on a
# fixed data file, and the expansion of every file that invokes the macro.
#
#   scripts/compare_outputs.sh [BASE]        BASE defaults to HEAD
#
# The base is built in a temporary worktree (cached by commit under
# $COMPARE_CACHE, default /tmp/activeinf-compare); the working tree is built
# with `cargo build --release -p activeinf-cli` (CARGO_TARGET_DIR respected).
# Prints one line per differing output and exits 1 if any differs; the outputs
# are left in $COMPARE_OUT/{base,new} (default: a new temporary folder, so
# that two runs at once do not mix) to read with diff.
#
# A file that moved between the two trees is found by its name. Renames that a
# change makes on purpose are applied to the base's expansions before the
# comparison with RENAMES="old=new old2=new2" (whole words).
set -euo pipefail

top=$(git rev-parse --show-toplevel)
cd "$top"
base=$(git rev-parse "${1:-HEAD}")
cache=${COMPARE_CACHE:-/tmp/activeinf-compare}
mkdir -p "$cache"

build_base() {
    local bin="$cache/bin/$base/activeinf"
    if [ ! -x "$bin" ]; then
        local tree="$cache/tree-$base"
        rm -rf "$tree"
        git worktree add -q --detach "$tree" "$base"
        CARGO_TARGET_DIR="$cache/target-base" cargo build -q --release --locked -p activeinf-cli \
            --manifest-path "$tree/Cargo.toml"
        mkdir -p "$(dirname "$bin")"
        cp "$cache/target-base/release/activeinf" "$bin"
        cp -r "$tree" "$cache/src-$base" 2>/dev/null || true
        git worktree remove --force "$tree"
    fi
    echo "$bin"
}

build_new() {
    cargo build -q --release --locked -p activeinf-cli
    echo "${CARGO_TARGET_DIR:-$top/target}/release/activeinf"
}

# One base build at a time, whoever asks for it.
exec 9>"$cache/lock"
flock 9
base_bin=$(build_base)
flock -u 9
out=${COMPARE_OUT:-$(mktemp -d /tmp/activeinf-compare-out.XXXXXX)}
new_bin=$(build_new)
base_src="$cache/src-$base"

# DATA.csv for the observers: 4 outputs and 1 input of the ACC 2020 system,
# 0 ≤ t < 32 at h = 0.1, deterministic and smooth.
data="$cache/observer_data.csv"
awk 'BEGIN { print "t,u_0,y_0,y_1,y_2,y_3";
             for (k = 0; k < 320; k++) { t = k / 10; u = exp(-0.25 * (t - 12)^2);
               printf "%.1f,%.17g,%.17g,%.17g,%.17g,%.17g\n", t, u, 0.1*sin(t), 0.1*cos(t), 0.05*sin(2*t), u/8 } }' \
    > "$data"

# run NAME SRC BIN OUT: every output of one binary on one source tree.
run_all() {
    local src=$1 bin=$2 out=$3
    rm -rf "$out"
    mkdir -p "$out"
    (
        cd "$src"
        record() { # record NAME CMD...: stdout, stderr and the exit status
            local name=$1
            shift
            local status=0
            "$@" >"$out/$name.out" 2>"$out/$name.err" || status=$?
            echo "$status" >"$out/$name.status"
        }
        for config in examples/configs/*.toml; do
            local c
            c=$(basename "$config" .toml)
            if grep -q '^role = "observer"' "$config"; then
                record "observe-$c" "$bin" observe "$config" --data "$data" --json
            else
                mkdir -p "$out/simulate-$c.dir"
                record "simulate-$c" "$bin" simulate "$config" --json --no-plots --out "$out/simulate-$c.dir"
            fi
            record "stability-$c" "$bin" stability "$config" --json
            record "derive-$c" "$bin" derive "$config" --json
        done
        record derive-default "$bin" derive --json
        for stencil in backward central forward; do
            for p in 0 1 2 3 4 6; do
                for o in 1 2 3; do
                    record "coefficients-$stencil-$p-$o" "$bin" coefficients --stencil "$stencil" -p "$p" -o "$o" --json
                done
            done
        done
        record precision "$bin" precision -p 4 --smoothness 0.1 --sigma 0.05,1/3 --json
        record precision-text "$bin" precision -p 3 --smoothness 1/2 --sigma 0.05
        for kind in steady-state markov; do
            record "forward-$kind" "$bin" forward-model --a '[[-1, 1], [0, -2]]' --b '[[1], [1/2]]' \
                --c '[[1, 0]]' -p 4 --forward-model "$kind" --json
        done
        record finite-differences "$bin" finite-differences --json
    )
}

run_all "$base_src" "$base_bin" "$out/base"
run_all "$top" "$new_bin" "$out/new"

# Expansions: every .rs file of the base tree that invokes the macro, found in
# the new tree at the same path or, if it moved, by its name.
expand_one() { # expand_one BIN SRC FILE OUT
    local status=0
    (cd "$2" && "$1" expand "$3") >"$4.out" 2>"$4.err" || status=$?
    echo "$status" >"$4.status"
}
mkdir -p "$out/base/expand" "$out/new/expand"
missing=0
while IFS= read -r file; do
    name=$(echo "$file" | tr '/' '_')
    expand_one "$base_bin" "$base_src" "$file" "$out/base/expand/$name"
    new_file=$file
    if [ ! -f "$top/$file" ]; then
        new_file=$(cd "$top" && git ls-files | grep -E "(^|/)$(basename "$file")\$" | head -n 1 || true)
    fi
    if [ -z "$new_file" ]; then
        echo "moved or removed, not compared: $file"
        missing=1
        continue
    fi
    expand_one "$new_bin" "$top" "$new_file" "$out/new/expand/$name"
done < <(cd "$base_src" && grep -rl --include='*.rs' 'activeinf!' examples tests src benches 2>/dev/null | sort)

if [ -n "${RENAMES:-}" ]; then
    for pair in $RENAMES; do
        old=${pair%%=*}
        new=${pair#*=}
        find "$out/base/expand" -name '*.out' -exec sed -i "s/\\b$old\\b/$new/g" {} +
    done
fi

differ=0
while IFS= read -r f; do
    rel=${f#"$out/base/"}
    if [ ! -f "$out/new/$rel" ]; then
        echo "only in base: $rel"
        differ=1
    elif ! cmp -s "$f" "$out/new/$rel"; then
        echo "differs: $rel"
        differ=1
    fi
done < <(find "$out/base" -type f | sort)

count=$(find "$out/base" -type f | wc -l)
if [ "$differ" -eq 0 ] && [ "$missing" -eq 0 ]; then
    echo "identical: $count outputs of $(git rev-parse --short "$base") and the working tree"
else
    echo "outputs differ (or could not be compared); read: diff -r $out/base $out/new"
    exit 1
fi
