#!/bin/sh
# bench/run-bench.sh BUILD_DIR
#
#  1. Google Benchmark of WheelChannel<>::update (BUILD_DIR/bench/pipeline_bench),
#     target >= 100 M samples/s per core (checked on the wheel-mode "mixed" run);
#  1b. the simulator (BUILD_DIR/bench/sim_bench): robot-seconds per wall-second,
#     one robot at full fidelity on one core (target >= 5,000x real time) and
#     1,000 robots on 2 threads (target >= 10x real time);
#  2. a 10 M-sample "mixed" trace from BUILD_DIR/tools/glint-synth in a temp dir;
#  3. wall-clock time, best of 3, of `BUILD_DIR/app/glint detect` and of
#     bench/scipy_peaks.py (numpy/scipy find_peaks peer) on that same file,
#     both scored with glint-score against the truth, then
#     "glint detect vs scipy find_peaks on 10M samples: glint X.XX s, scipy Y.YY s, ratio Z.Zx".
#
# Exit status: 0 if everything ran and the benchmark target was met; 1 if a part
# was missing or failed (it is said which, the rest still runs); 2 on usage error.
# Environment: GLINT_BENCH_SAMPLES (default 10000000), GLINT_BENCH_PRESET (mixed),
# GLINT_BENCH_SEED (1), PYTHON (default /usr/bin/python3 if it has numpy+scipy),
# GLINT_BENCH_KEEP=1 keeps the temp dir.
set -u

if [ $# -ne 1 ]; then
  echo "usage: $0 BUILD_DIR   (e.g. build/host)" >&2
  exit 2
fi
BUILD=$(cd "$1" 2>/dev/null && pwd) || { echo "run-bench: no such build dir: $1" >&2; exit 2; }
HERE=$(cd "$(dirname "$0")" && pwd)
SAMPLES=${GLINT_BENCH_SAMPLES:-10000000}
PRESET=${GLINT_BENCH_PRESET:-mixed}
SEED=${GLINT_BENCH_SEED:-1}
RC=0
fail() { echo "run-bench: $*"; RC=1; }

# ---- python with numpy + scipy (pyenv shims may hide the Debian packages) ----
if [ -z "${PYTHON:-}" ]; then
  for p in /usr/bin/python3 python3; do
    if "$p" -c 'import numpy, scipy' >/dev/null 2>&1; then PYTHON=$p; break; fi
  done
fi
PYTHON=${PYTHON:-}

# ---- 1. Google Benchmark --------------------------------------------------
BENCH="$BUILD/bench/pipeline_bench"
TMP=$(mktemp -d "${TMPDIR:-/tmp}/glint-bench.XXXXXX") || exit 1
if [ "${GLINT_BENCH_KEEP:-0}" = 1 ]; then
  echo "run-bench: keeping $TMP"
else
  trap 'rm -rf "$TMP"' EXIT
fi
trap 'exit 1' INT TERM

echo "== Google Benchmark: glint::WheelChannel<>::update (1 M synthetic samples) =="
if [ -x "$BENCH" ]; then
  if "$BENCH" --benchmark_out="$TMP/gbench.json" --benchmark_out_format=json; then
    if [ -n "$PYTHON" ]; then
      "$PYTHON" - "$TMP/gbench.json" <<'PY' || RC=1
import json, sys
j = json.load(open(sys.argv[1]))
ok = True
for b in j["benchmarks"]:
    if b["name"].startswith("BM_WheelChannelUpdate_Mixed"):
        r = b["items_per_second"]
        met = r >= 100e6
        ok = ok and met
        print(f"WheelChannel<>::update, wheel mode, 'mixed': {r / 1e6:.1f} M samples/s per core "
              f"({1e9 / r:.2f} ns/sample) - target >= 100 M/s: {'met' if met else 'NOT MET'}")
sys.exit(0 if ok else 1)
PY
    fi
  else
    fail "pipeline_bench failed"
  fi
else
  fail "missing $BENCH (libbenchmark-dev installed? build the host preset first) - skipping the Google Benchmark"
fi

# ---- 1b. the simulator ------------------------------------------------------
SIMBENCH="$BUILD/bench/sim_bench"
echo
echo "== Google Benchmark: the simulator (robot-seconds per wall-second) =="
if [ -x "$SIMBENCH" ]; then
  GLINT_SIM_BENCH_ENFORCE=1 "$SIMBENCH" || fail "simulator benchmark: a target was not met (or it failed)"
else
  fail "missing $SIMBENCH (sim/ not built?) - skipping the simulator benchmark"
fi

# ---- 2. the 10 M-sample trace -------------------------------------------------
SYNTH="$BUILD/tools/glint-synth"
SCORE="$BUILD/tools/glint-score"
GLINT="$BUILD/app/glint"
TRACE="$TMP/trace.csv"
echo
echo "== glint detect vs scipy find_peaks: $SAMPLES samples, preset '$PRESET', seed $SEED =="
if [ ! -x "$SYNTH" ]; then
  fail "missing $SYNTH - cannot generate the trace; skipping the comparison"
  exit 1
fi
"$SYNTH" --preset "$PRESET" --seed "$SEED" --samples "$SAMPLES" --out "$TRACE" --truth "$TMP/truth.json" || {
  fail "glint-synth failed"; exit 1; }
echo "trace: $(wc -c <"$TRACE" | tr -d ' ') bytes"

now() { date +%s.%N; }
# best_of3 LABEL CMD... : runs CMD 3 times, prints the best wall-clock time, returns CMD's status
best_of3() {
  label=$1; shift
  best=""
  for i in 1 2 3; do
    t0=$(now)
    if ! "$@" >"$TMP/$label.out" 2>"$TMP/$label.err"; then
      cat "$TMP/$label.err" >&2
      return 1
    fi
    t1=$(now)
    best=$(awk -v a="$t0" -v b="$t1" -v m="$best" 'BEGIN { d = b - a; if (m == "" || d < m) m = d; printf "%.3f", m }')
  done
  echo "$best" >"$TMP/$label.time"
  echo "$label: best of 3 = $best s   ($(head -c 300 "$TMP/$label.out" | tr '\n' ' '))"
}

GT=""
if [ -x "$GLINT" ]; then
  if best_of3 glint "$GLINT" detect "$TRACE" --events "$TMP/glint_events.csv" --summary "$TMP/glint_summary.json"; then
    GT=$(cat "$TMP/glint.time")
    [ -x "$SCORE" ] && echo "glint score: $("$SCORE" --truth "$TMP/truth.json" --events "$TMP/glint_events.csv" --summary "$TMP/glint_summary.json")"
  else
    fail "glint detect failed"
  fi
else
  fail "MISSING: $GLINT (the glint app, built by the host preset) - skipping the glint detect timing"
fi

ST=""
if [ -z "$PYTHON" ]; then
  fail "no python3 with numpy and scipy (Debian: python3-numpy python3-scipy) - skipping the scipy peer"
elif best_of3 scipy "$PYTHON" "$HERE/scipy_peaks.py" "$TRACE" --events "$TMP/scipy_events.csv" --summary "$TMP/scipy_summary.json"; then
  ST=$(cat "$TMP/scipy.time")
  [ -x "$SCORE" ] && echo "scipy score: $("$SCORE" --truth "$TMP/truth.json" --events "$TMP/scipy_events.csv" --summary "$TMP/scipy_summary.json")"
else
  fail "scipy_peaks.py failed"
fi

M=$(awk -v s="$SAMPLES" 'BEGIN { if (s % 1000000 == 0) printf "%dM", s / 1000000; else printf "%d", s }')
if [ -n "$GT" ] && [ -n "$ST" ]; then
  awk -v g="$GT" -v s="$ST" -v m="$M" 'BEGIN {
    printf "glint detect vs scipy find_peaks on %s samples: glint %.2f s, scipy %.2f s, ratio %.1fx\n", m, g, s, s / g }'
else
  echo "glint detect vs scipy find_peaks on $M samples: glint ${GT:-n/a} s, scipy ${ST:-n/a} s, ratio n/a"
fi
exit $RC
