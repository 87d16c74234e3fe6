#!/usr/bin/env bash
# `vestib counts` on a week at 100 Hz (60 480 000 samples, 60 s epochs) as a .gt3x, a
# .cwa and an ActiLife RAW CSV: peak resident memory and wall time of this tree's
# release binary against a baseline binary that reads the whole file first, in the
# same run, and the two counts CSVs compared byte for byte.
# See BENCHMARKS.md, "Counts in bounded memory: a week at 100 Hz".
#
#   bench/counts_memory.sh            # from the repository root (or anywhere)
#
# Environment:
#   BASELINE_VESTIB   the baseline binary (default /work/target-base/release/vestib if it
#                     exists, else commit 36fbd1e built from a `git worktree` into
#                     $BASE_TARGET_DIR, default ${TMPDIR:-/tmp}/vestib-base-target)
#   DAYS, RATE_HZ     recording length and rate (default 7 and 100)
#   KINDS             which files (default "gt3x cwa csv")
#   CARGO_TARGET_DIR  honoured, as everywhere
#
# The files are written by `host/examples/week_files.rs` (the test-data builders of
# `vestib::testdata::raw_files`) into a temporary directory that is removed at the end
# (the CSV is about 1.6 GB). Peak RSS is `/usr/bin/time -v`'s "Maximum resident set
# size"; the script fails unless both binaries write identical counts.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
DAYS="${DAYS:-7}"
RATE_HZ="${RATE_HZ:-100}"
KINDS="${KINDS:-gt3x cwa csv}"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
[ -x /usr/bin/time ] || { echo "needs /usr/bin/time (apt-get install -y time)" >&2; exit 1; }

WORK="$(mktemp -d "${TMPDIR:-/tmp}/counts-memory.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT

echo "building the release binary and the file writer ..." >&2
(cd "$ROOT" && cargo build --quiet --release -p vestib --bin vestib \
    && cargo build --quiet --release -p vestib --features testdata --example week_files)
NEW="$TARGET/release/vestib"

BASE="${BASELINE_VESTIB:-}"
if [ -z "$BASE" ] && [ -x /work/target-base/release/vestib ]; then
    BASE=/work/target-base/release/vestib
fi
if [ -z "$BASE" ]; then
    BASE_TARGET="${BASE_TARGET_DIR:-${TMPDIR:-/tmp}/vestib-base-target}"
    echo "building the baseline (36fbd1e) into $BASE_TARGET ..." >&2
    git -C "$ROOT" worktree add --detach "$WORK/base-src" 36fbd1e >/dev/null
    (cd "$WORK/base-src" && CARGO_TARGET_DIR="$BASE_TARGET" cargo build --quiet --release -p vestib --bin vestib)
    git -C "$ROOT" worktree remove --force "$WORK/base-src"
    BASE="$BASE_TARGET/release/vestib"
fi

echo "writing $DAYS days at $RATE_HZ Hz ..." >&2
"$TARGET/release/examples/week_files" "$WORK" "$DAYS" "$RATE_HZ" >&2
SAMPLES=$((DAYS * 86400 * RATE_HZ))

# measure BIN FILE OUT -> "rss_mb wall_s"
measure() {
    /usr/bin/time -v "$1" counts "$2" --out "$3" >"$WORK/stdout" 2>"$WORK/time" \
        || { cat "$WORK/time" >&2; exit 1; }
    local kb wall
    kb=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$WORK/time")
    wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$WORK/time" \
        | awk -F: '{ if (NF == 3) print $1*3600 + $2*60 + $3; else print $1*60 + $2 }')
    echo "$(awk -v k="$kb" 'BEGIN { printf "%.1f", k / 1024 }') $wall"
}

echo
echo "| file | size (MB) | samples | peak RSS (MB) | wall (s) | baseline peak RSS (MB) | baseline wall (s) | RSS ratio | counts |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---|"
for kind in $KINDS; do
    case "$kind" in
        gt3x) f="$WORK/week.gt3x" ;;
        cwa) f="$WORK/week.cwa" ;;
        csv) f="$WORK/week_raw.csv" ;;
        *) echo "unknown kind $kind" >&2; exit 1 ;;
    esac
    size=$(awk -v b="$(stat -c %s "$f")" 'BEGIN { printf "%.0f", b / 1e6 }')
    read -r rss wall < <(measure "$NEW" "$f" "$WORK/new.csv")
    read -r brss bwall < <(measure "$BASE" "$f" "$WORK/base.csv")
    if cmp -s "$WORK/new.csv" "$WORK/base.csv"; then same=identical; else same=DIFFERENT; fi
    ratio=$(awk -v a="$rss" -v b="$brss" 'BEGIN { printf "%.3f", a / b }')
    echo "| .$kind | $size | $SAMPLES | $rss | $wall | $brss | $bwall | $ratio | $same |"
    [ "$same" = identical ] || { diff "$WORK/new.csv" "$WORK/base.csv" | head >&2; exit 1; }
done
