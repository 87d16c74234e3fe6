#!/usr/bin/env bash
# Runs every fuzz target (or the ones named) for SECONDS each and prints a table of
# executions and results. Needs a nightly toolchain and cargo-fuzz
# (`cargo install cargo-fuzz`); prints that it skipped and exits 0 without them.
#
#   fuzz/run.sh [SECONDS] [TARGET...]        (default 60 s, every target)
#
# Seeds come from the repository's own files (recordings, scenes, fixtures), from
# host/examples/fuzz_seeds.rs (a .gt3x, a .cwa, a WAV + sidecar built to the devices'
# layouts) and from ../shared/data when it is there; corpora grow in fuzz/corpus/
# (ignored by git). Each input may take at most 10 s and 2 GB (libFuzzer's -timeout
# and -rss_limit_mb; a single allocation over 2 GB is reported as out-of-memory), so a
# hang or a bomb fails the run like a crash. Crashes land in fuzz/artifacts/TARGET/;
# each one found becomes a regression test in the normal suite.
set -euo pipefail
cd "$(dirname "$0")"
secs=${1:-60}
shift || true
all=(frame_decoder csv_line vestib_csv delimited wav gt3x agd epoch_csv cwa dhi stats_table scene)
targets=("${@:-${all[@]}}")

if ! cargo +nightly --version >/dev/null 2>&1; then
  echo "fuzz: skipped (no nightly toolchain; rustup toolchain install nightly)"
  exit 0
fi
if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
  echo "fuzz: skipped (no cargo-fuzz; cargo install cargo-fuzz)"
  exit 0
fi

# Seeds: at most 16 KiB of each text file, so inputs stay small and fast.
seed() { # seed TARGET FILE...
  local dir="corpus/$1"; shift
  mkdir -p "$dir"
  for f in "$@"; do
    [ -f "$f" ] || continue
    local name; name=$(basename "$f")
    case "$f" in
      *.gz) gzip -dc "$f" | head -c 16384 > "$dir/seed-$name.csv" || true ;;
      *.gt3x|*.agd|*.cwa|*.bin) cp "$f" "$dir/seed-$name" ;;
      *) head -c 16384 "$f" > "$dir/seed-$name" ;;
    esac
  done
}
shared=../../shared/data
(cd .. && cargo run -q -p vestib --example fuzz_seeds --features testdata -- fuzz/corpus/.built)
seed csv_line ../recordings/postures.csv ../tests/fixtures/agcounts/raw_30hz.csv
seed vestib_csv ../recordings/*.csv
seed delimited ../recordings/postures-imu.csv ../tests/fixtures/agcounts/raw_30hz.csv \
  $shared/imu/xio3/Inertial.csv $shared/imu/ngimu/sensors.csv
seed wav corpus/.built/wav/*
seed gt3x corpus/.built/gt3x/* $shared/actigraph/example.gt3x
seed agd $shared/actigraph/example5sec.agd
seed epoch_csv ../recordings/study/epochs/P01.csv.gz ../tests/fixtures/agcounts/raw_30hz.csv
seed cwa corpus/.built/cwa/*
seed dhi ../recordings/study/dhi.csv
seed stats_table ../recordings/study/info.csv ../recordings/study/truth.csv
seed scene ../sim/scenes/*.toml
seed frame_decoder

# Build once (debug assertions on, so arithmetic overflow panics), then run the
# binaries, so edits made while a campaign runs do not rebuild it mid-way.
# VESTIB_FUZZ_PROFILE=dev builds unoptimised (minutes less to build, fewer executions
# per second), as .ci/run does for its short smoke run.
mkdir -p logs
if [ "${VESTIB_FUZZ_PROFILE:-release}" = dev ]; then
  build=(--dev); bin=target/x86_64-unknown-linux-gnu/debug
else
  build=(); bin=target/x86_64-unknown-linux-gnu/release
fi
cargo +nightly fuzz build "${build[@]}" -a > logs/build.log 2>&1 \
  || { tail -30 logs/build.log; echo "fuzz: the targets did not build"; exit 1; }
printf '%-14s %8s %12s %10s  %s\n' target seconds executions exec/s result
status=0
for t in "${targets[@]}"; do
  log="logs/$t.log"
  max_len=4096
  case "$t" in gt3x|agd|cwa|wav) max_len=131072 ;; esac
  set +e
  mkdir -p "artifacts/$t"
  "$bin/$t" -artifact_prefix="artifacts/$t/" -max_total_time="$secs" -timeout=10 \
    -rss_limit_mb=2048 -max_len=$max_len -print_final_stats=1 "corpus/$t" > "$log" 2>&1
  rc=$?
  set -e
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  if [ "$rc" = 0 ]; then
    result="no crash, no timeout, no out-of-memory"
  else
    status=1
    result="FAILED ($(grep -m1 -o 'ERROR: libFuzzer: [a-z-]*\|panicked at [^ ]*' "$log" || echo "exit $rc")); see fuzz/$log and fuzz/artifacts/$t/"
  fi
  printf '%-14s %8s %12s %10s  %s\n' "$t" "$secs" "${execs:-0}" "${rate:-0}" "$result"
done
exit $status
