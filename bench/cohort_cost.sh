#!/usr/bin/env bash
# What a cohort costs: raw GT3X (a week at 30 Hz) -> 60 s counts -> Troiano wear and
# intensity minutes -> days and participant rows, as `vestib batch` tasks. Measures one
# participant-week on one thread (CPU time, peak resident memory), the whole cohort on
# every core of this machine (throughput), the merge, and projects 14 000 and 100 000
# participant-weeks on 10 and 100 nodes of 32 cores. See BENCHMARKS.md, "What a cohort
# costs".
#
#   bench/cohort_cost.sh              # from the repository root (or anywhere)
#
# Environment: N (participants, default 32), DAYS (7), RATE_HZ (30), CARGO_TARGET_DIR.
# The week is written once by host/examples/week_files.rs (vestib::testdata's
# activity signal) and hard-linked N times (P001.gt3x ...): each is counted in full.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
N="${N:-32}"
DAYS="${DAYS:-7}"
RATE_HZ="${RATE_HZ:-30}"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
[ -x /usr/bin/time ] || { echo "needs /usr/bin/time (apt-get install -y time)" >&2; exit 1; }

WORK="$(mktemp -d "${TMPDIR:-/tmp}/cohort-cost.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT

echo "building the release binary and the file writer ..." >&2
(cd "$ROOT" && cargo build --quiet --release -p vestib --bin vestib \
    && cargo build --quiet --release -p vestib --features testdata --example week_files)
V="$TARGET/release/vestib"
KINDS=gt3x "$TARGET/release/examples/week_files" "$WORK" "$DAYS" "$RATE_HZ" >/dev/null
mkdir "$WORK/cohort"
for i in $(seq -f %03g 1 "$N"); do ln "$WORK/week.gt3x" "$WORK/cohort/P$i.gt3x"; done
BYTES=$(stat -c %s "$WORK/week.gt3x")
CORES=$(nproc)
cd "$WORK"

# `/usr/bin/time -v` of a command: "user+sys wall peak_kb".
measure() {
    /usr/bin/time -v "$@" >/dev/null 2>"$WORK/time.txt" || { cat "$WORK/time.txt" >&2; exit 1; }
    awk -F': ' '/User time/ {u=$2} /System time/ {s=$2} /Elapsed \(wall/ {w=$2}
        /Maximum resident/ {m=$2} END {
        n=split(w, p, ":"); secs=0; for (i=1;i<=n;i++) secs=secs*60+p[i];
        printf "%.3f %.3f %d\n", u+s, secs, m}' "$WORK/time.txt"
}

read -r PLAN_CPU PLAN_WALL _ < <(measure "$V" batch plan epochs cohort/*.gt3x --out-dir merged --out b --concurrency "$CORES")
# One participant-week, one thread (task 0), three times: the median.
ONE=()
for r in 1 2 3; do
    rm -rf b/parts/00000
    ONE+=("$(measure "$V" batch run b --task 0 --threads 1)")
done
read -r ONE_CPU ONE_WALL ONE_KB < <(printf '%s\n' "${ONE[@]}" | sort -n | sed -n 2p)
rm -rf b/parts
read -r ALL_CPU ALL_WALL ALL_KB < <(measure "$V" batch run b --all --threads "$CORES")
read -r MERGE_CPU MERGE_WALL _ < <(measure "$V" batch merge b)
# The same cohort as one `vestib epochs` (the single-machine command), for the check.
read -r _ SINGLE_WALL _ < <(measure "$V" epochs cohort/*.gt3x --out-dir single)
for f in days.csv participants.csv settings.json; do
    cmp -s "single/$f" "merged/$f" || { echo "merged $f differs from the single-machine run" >&2; exit 1; }
done

python3 - "$N" "$BYTES" "$CORES" "$ONE_CPU" "$ONE_WALL" "$ONE_KB" "$ALL_CPU" "$ALL_WALL" "$ALL_KB" \
    "$MERGE_WALL" "$SINGLE_WALL" "$PLAN_WALL" "$DAYS" "$RATE_HZ" <<'EOF'
import sys
(n, size, cores, one_cpu, one_wall, one_kb, all_cpu, all_wall, all_kb,
 merge_wall, single_wall, plan_wall, days, rate) = sys.argv[1:]
n, size, cores = int(n), int(size), int(cores)
one_cpu, one_wall, all_cpu, all_wall = map(float, (one_cpu, one_wall, all_cpu, all_wall))
print(f"cohort: {n} participant-weeks ({days} days at {rate} Hz, {size/1e6:.1f} MB .gt3x each) on {cores} cores")
print()
print("| measure | value |")
print("|---|---:|")
print(f"| one participant-week, one thread: CPU | {one_cpu:.2f} s |")
print(f"| one participant-week: peak memory | {int(one_kb)/1024:.0f} MB |")
print(f"| cohort on {cores} cores: wall (`batch run --all`) | {all_wall:.2f} s |")
print(f"| cohort: CPU per participant-week | {all_cpu/n:.2f} s |")
print(f"| throughput on this machine | {n/all_wall*3600:.0f} participant-weeks/hour |")
print(f"| plan (hashing, measured sample) | {float(plan_wall):.2f} s |")
print(f"| merge | {float(merge_wall):.2f} s |")
print(f"| the same cohort as one `vestib epochs` | {float(single_wall):.2f} s |")
print()
per = all_cpu / n
# Tasks of 10 files; each task also pays a start-up (Slurm's prolog, the binary, the
# manifest) taken as 2 s, and its share of the merge is negligible (above).
files_per_task, startup_s = 10, 2.0
fmt = lambda h: f"{h*60:.1f} min" if h < 2 else f"{h:.1f} h"
print(f"| participant-weeks | nodes x 32 cores | CPU-hours | wall, perfect packing | wall, tasks of {files_per_task} files + {startup_s:.0f} s start-up each |")
print("|---:|---:|---:|---:|---:|")
import math
for weeks in (14000, 100000):
    for nodes in (10, 100):
        cpu_h = weeks * per / 3600
        slots = nodes * 32
        tasks = math.ceil(weeks / files_per_task)
        task_s = files_per_task * per + startup_s
        wall_tasks_h = math.ceil(tasks / slots) * task_s / 3600
        print(f"| {weeks} | {nodes} x 32 | {cpu_h:.1f} | {fmt(cpu_h / slots)} | {fmt(wall_tasks_h)} |")
EOF
