#!/usr/bin/env bash
# firmware/bench-avr.sh [--budgets enforce|report] AVR_BUILD_DIR HOST_BUILD_DIR
#
# --budgets enforce (default, `make bench-avr`): exit 1 when a budget is
# exceeded. --budgets report (`make test`, while the core is still over its
# budgets): print the same FAIL lines marked "over budget (reported)" and do
# not fail on them; a result that disagrees with the host build still fails.
#
# The AVR measurement of the core pipeline (`make bench-avr`): flash, static
# RAM, stack and cycles per update() of two glint::WheelChannel<> on the
# motor-board part (GLINT_MCU of the avr build, atmega88 by default) at 8 MHz,
# measured in simavr, checked against the project's budgets (DESIGN.md,
# "Numbers we hold ourselves to") and against the host build of the core.
#
# Needs: the avr build done (cmake --preset avr && cmake --build build/avr, so
# AVR_BUILD_DIR/firmware/bench/bench_{pipeline,baseline}.elf exist), and the
# Debian packages gcc-avr avr-libc binutils-avr simavr libsimavr-dev
# libelf-dev pkg-config g++. Host programs are compiled here, with plain
# compiler command lines, into HOST_BUILD_DIR/firmware-bench-avr/ (no host
# CMake involvement):
#   gen_signal       regenerates firmware/bench/bench_signal.hpp; must be
#                    identical to the committed one (deterministic data)
#   host_reference   the same loop/signal/params through core/ built by g++:
#                    the expected result
#   glint-bench-avr  the simavr harness (firmware/bench-avr/harness.c)
#
# How each number is measured:
#   flash      = (.text + .data)[bench_pipeline.elf] - (.text + .data)[bench_baseline.elf]
#   ram        = (.data + .bss)[pipeline] - (.data + .bss)[baseline]
#                (avr-size -A; the baseline is the same image without the two
#                channels and their calls, so the rest cancels)
#                The result read-out collect() is in both images: the
#                pipeline's reads the channels' accessors into the record, the
#                baseline's is the same loop with the same stores but its
#                values come from an empty asm (bench_main.cpp, NullOdometry).
#                So the record writing cancels and what the accessors compute
#                (distance(): multiply, 32/16 division; the loads) counts.
#   cycles     per update() call = (PB0 fall - PB0 rise)[pipeline call]
#                                  - (PB0 fall - PB0 rise)[baseline call]
#                (avr->cycle at the edges, in simavr; the baseline window is
#                the cost of the empty SBI/CBI pair and is constant)
#   cycles_max = the largest over all 2 x kSamples calls (both wheels);
#   cycles_mean= their mean, rounded up
#   (self-test) bench_selftest.elf checks compiler.hpp's inline assembly
#                (div_u32_q16, div_q8, mul16_shr8) against libgcc's arithmetic
#                on edge and pseudo-random operands, in simavr: any mismatch fails.
#   stack      = high-water mark of the painted stack (RAMEND down to the
#                lowest byte that lost the .init1 paint), whole image; the
#                pipeline's share is pipeline - baseline
# Budgets (exit 1 when exceeded): flash <= 1024 B, ram <= 160 B,
# cycles_max <= 480, cycles_mean <= 150. Exit 1 also when the image's result
# disagrees with the host reference, 2 on a set-up/build/run error.
# The last line of output is always (when the image ran):
#   avr <mcu> pipeline: flash=N B ram=N B cycles_max=N cycles_mean=N
# No pipefail on purpose: the report pipes into head/awk that stop reading
# early (SIGPIPE upstream is fine); every status that matters is checked
# explicitly.
set -eu

readonly FLASH_BUDGET=1024 RAM_BUDGET=160 CYCLES_MAX_BUDGET=480 CYCLES_MEAN_BUDGET=150

die() { echo "bench-avr: $*" >&2; exit 2; }
budgets=enforce
if [ "${1:-}" = "--budgets" ]; then
  case "${2:-}" in enforce | report) budgets=$2 ;; *) die "--budgets takes enforce or report" ;; esac
  shift 2
fi
[ $# -eq 2 ] || { echo "usage: $0 [--budgets enforce|report] AVR_BUILD_DIR HOST_BUILD_DIR" >&2; exit 2; }

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
abspath() { case "$1" in /*) echo "$1" ;; *) echo "$PWD/$1" ;; esac; }
avr_dir=$(abspath "$1")
host_dir=$(abspath "$2")
out="$host_dir/firmware-bench-avr"
CC=${CC:-cc}
CXX=${CXX:-g++}

# --- prerequisites --------------------------------------------------------
missing=()
for t in avr-size:binutils-avr avr-nm:binutils-avr pkg-config:pkg-config "$CC":gcc "$CXX":g++; do
  command -v "${t%%:*}" >/dev/null 2>&1 || missing+=("${t##*:}")
done
if command -v pkg-config >/dev/null 2>&1; then
  pkg-config --exists simavr || missing+=(libsimavr-dev)
  pkg-config --exists libelf || missing+=(libelf-dev)
fi
[ ${#missing[@]} -eq 0 ] || die "missing tools: apt-get install ${missing[*]}"

pipe_elf="$avr_dir/firmware/bench/bench_pipeline.elf"
base_elf="$avr_dir/firmware/bench/bench_baseline.elf"
self_elf="$avr_dir/firmware/bench/bench_selftest.elf"
for f in "$pipe_elf" "$base_elf" "$self_elf"; do
  [ -f "$f" ] || die "$f not found: build the avr preset first (cmake --preset avr && cmake --build build/avr)"
done
mcu=$(sed -n 's/^GLINT_MCU:[A-Z]*=//p' "$avr_dir/CMakeCache.txt" 2>/dev/null || true)
mcu=${mcu:-atmega88}
mkdir -p "$out"

# rebuild TARGET from sources when missing or older than any of them
stale() {
  local target=$1; shift
  [ -x "$target" ] || return 0
  [ -n "$(find "$@" -newer "$target" -print -quit 2>/dev/null)" ]
}

# --- 1. the stored signal is what its generator makes --------------------
if stale "$out/gen_signal" "$root/firmware/bench/gen_signal.cpp"; then
  "$CXX" -std=c++17 -O2 -Wall -Wextra -o "$out/gen_signal" "$root/firmware/bench/gen_signal.cpp" ||
    die "cannot build gen_signal"
fi
"$out/gen_signal" >"$out/bench_signal.hpp"
cmp -s "$out/bench_signal.hpp" "$root/firmware/bench/bench_signal.hpp" ||
  die "firmware/bench/bench_signal.hpp differs from gen_signal's output ($out/bench_signal.hpp): regenerate and commit it"

# --- 2. expected result: the host build of the same pipeline -------------
if stale "$out/host_reference" "$root/firmware/bench" "$root/core/include"; then
  "$CXX" -std=c++17 -O2 -Wall -Wextra -I"$root/core/include" -I"$root/firmware/bench" \
    -o "$out/host_reference" "$root/firmware/bench/host_reference.cpp" ||
    die "cannot build the host reference against core/include"
fi
expected=$("$out/host_reference" 2>"$out/host_reference.log") || die "host reference failed"

# --- 3. the simavr harness -------------------------------------------------
if stale "$out/glint-bench-avr" "$root/firmware/bench-avr" "$root/firmware/bench/bench_result.h"; then
  # shellcheck disable=SC2046
  "$CC" -std=gnu11 -O2 -Wall -Wextra $(pkg-config --cflags simavr libelf) -I"$root/firmware/bench" \
    -o "$out/glint-bench-avr" "$root/firmware/bench-avr/harness.c" $(pkg-config --libs simavr libelf) ||
    die "cannot build the simavr harness"
fi

# --- 4. run both images ------------------------------------------------------
demangle() { if command -v avr-c++filt >/dev/null 2>&1; then avr-c++filt; else cat; fi; }
"$out/glint-bench-avr" --mcu "$mcu" --freq 8000000 "$base_elf" >"$out/baseline.raw" ||
  die "baseline image failed in simavr (see $out/baseline.raw)"
"$out/glint-bench-avr" --mcu "$mcu" --freq 8000000 --profile 8 --pcs "$out/pipeline.pcs" "$pipe_elf" \
  >"$out/pipeline.raw" || die "pipeline image failed in simavr (see $out/pipeline.raw)"
"$out/glint-bench-avr" --mcu "$mcu" --freq 8000000 "$self_elf" >"$out/selftest.txt" ||
  die "self-test image failed in simavr (see $out/selftest.txt)"
demangle <"$out/baseline.raw" >"$out/baseline.txt"
demangle <"$out/pipeline.raw" >"$out/pipeline.txt"

kv() { # kv FILE KEY -> value of the first KEY=value (empty if none)
  awk -v k="$2" '{ for (i = 1; i <= NF; i++) if (index($i, k "=") == 1) { print substr($i, length(k) + 2); exit } }' "$1"
}
p_stack=$(kv "$out/pipeline.txt" stack_paint); b_stack=$(kv "$out/baseline.txt" stack_paint)
p_sp=$(kv "$out/pipeline.txt" stack_sp)
b_min=$(kv "$out/baseline.txt" window_min); b_max=$(kv "$out/baseline.txt" window_max)
n=$(kv "$out/pipeline.txt" windows); w_max=$(kv "$out/pipeline.txt" window_max)
w_sum=$(kv "$out/pipeline.txt" window_sum); w_min=$(kv "$out/pipeline.txt" window_min)
worst=$(kv "$out/pipeline.txt" worst_call); samples=$(kv "$out/pipeline.txt" samples)
for v in "$p_stack" "$b_stack" "$p_sp" "$b_min" "$b_max" "$n" "$w_max" "$w_sum" "$w_min" "$worst" "$samples"; do
  case "$v" in '' | *[!0-9]*) die "unexpected harness report (see $out/pipeline.txt, $out/baseline.txt)" ;; esac
done

# --- 5. sizes per section ---------------------------------------------------
section() { # section ELF NAME -> size (0 if absent)
  avr-size -A "$1" | awk -v s="$2" '$1 == s { print $2; found = 1 } END { if (!found) print 0 }'
}
echo "== avr-size -A, $mcu (bytes)"
printf '%-10s %10s %10s %10s\n' section pipeline baseline difference
for s in .text .data .bss .noinit .eeprom; do
  p=$(section "$pipe_elf" "$s"); b=$(section "$base_elf" "$s")
  printf '%-10s %10d %10d %10d\n' "$s" "$p" "$b" $((p - b))
done
p_text=$(section "$pipe_elf" .text); p_data=$(section "$pipe_elf" .data); p_bss=$(section "$pipe_elf" .bss)
b_text=$(section "$base_elf" .text); b_data=$(section "$base_elf" .data); b_bss=$(section "$base_elf" .bss)
flash=$(( (p_text + p_data) - (b_text + b_data) ))
ram=$(( (p_data + p_bss) - (b_data + b_bss) ))
echo "flash (.text+.data): pipeline $((p_text + p_data)) - baseline $((b_text + b_data)) = $flash B"
echo "static RAM (.data+.bss): pipeline $((p_data + p_bss)) - baseline $((b_data + b_bss)) = $ram B"
chan=$(avr-nm -S -C "$pipe_elf" | awk '/::left_$/ { print $2; exit }')
if [ -n "$chan" ]; then
  echo "per wheel: sizeof(WheelChannel<>) = $((16#$chan)) B on AVR ($(sed 's/^host: //' "$out/host_reference.log"))"
fi

echo "== symbols of the pipeline image not in the baseline (avr-nm -S --size-sort; bytes)"
avr-nm -S -C "$base_elf" | awk 'NF >= 4 { $1 = ""; $2 = ""; print }' | sort -u >"$out/baseline.syms"
avr-nm -S -C "$pipe_elf" | while read -r _ size type name; do
  [ -n "${name:-}" ] || continue
  case "$name" in
    "void glint::bench::run<"*) continue ;;  # the bench loop: compared below
  esac
  grep -qxF "  $type $name" "$out/baseline.syms" || printf '%6d %s %s\n' "$((16#$size))" "$type" "$name"
done | sort -rn | head -n 12
ro=$(avr-nm -S -C "$pipe_elf" | awk '/::collect\(glint_bench_result&\)$/ { print $2; exit }')
ro0=$(avr-nm -S -C "$base_elf" | awk '/::collect\(glint_bench_result&\)$/ { print $2; exit }')
if [ -n "$ro" ] && [ -n "$ro0" ]; then
  echo "result read-out collect(): pipeline $((16#$ro)) B, baseline $((16#$ro0)) B (same loop and stores," \
    "values from an empty asm): the accessors' share counted in flash is $((16#$ro - 16#$ro0)) B"
fi
loop_size() { avr-nm -S -C "$1" | awk '/ glint::bench::run</ { print $2; exit }'; }
p_loop=$(loop_size "$pipe_elf"); b_loop=$(loop_size "$base_elf")
if [ -n "$p_loop" ] && [ -n "$b_loop" ]; then
  echo "bench loop run<>(): pipeline $((16#$p_loop)) B, baseline $((16#$b_loop)) B" \
    "(+$((16#$p_loop - 16#$b_loop)) B: the two call sites and whatever of the core got inlined there)"
fi

# --- 6. stack ---------------------------------------------------------------
echo "== stack high-water mark (painted, RAMEND down): pipeline image $p_stack B" \
  "(SP cross-check $p_sp B), baseline image $b_stack B -> the two channels' calls add $((p_stack - b_stack)) B"

# --- 7. cycles --------------------------------------------------------------
[ "$b_min" = "$b_max" ] || die "baseline probe window not constant ($b_min..$b_max cycles)"
toggle=$b_min
[ "$n" -gt 0 ] || die "no update() windows seen"
cycles_max=$((w_max - toggle))
net=$((w_sum - n * toggle))
cycles_mean=$(( (net + n - 1) / n ))
echo "== cycles per update() ($n calls, both wheels; empty SBI/CBI window = $toggle cycles subtracted)"
echo "min $((w_min - toggle))  max $cycles_max  mean $(awk -v s="$net" -v n="$n" 'BEGIN { printf "%.2f", s / n }')" \
  "(= $(awk -v c="$cycles_max" 'BEGIN { printf "%.1f", c / 8 }') us worst at 8 MHz)"
grep -E '^(wheel=|histogram)' "$out/pipeline.txt"
if [ $((worst % 2)) -eq 0 ]; then
  echo "worst call: left wheel, sample $((worst / 2)) of the recording"
else
  echo "worst call: right wheel, step $((worst / 2)) = sample $((samples - 1 - worst / 2)) of the recording (played backwards)"
fi
echo "-- cycles inside the windows by function symbol (inlined code counts to its caller):"
grep '^profile' "$out/pipeline.txt" | sed 's/^profile//'
# Finer: every instruction's cycles mapped to the innermost (inlined) source
# function and line with avr-addr2line (the bench images carry -g).
if command -v avr-addr2line >/dev/null 2>&1 && [ -s "$out/pipeline.pcs" ]; then
  cut -d' ' -f1 "$out/pipeline.pcs" | avr-addr2line -a -f -C -i -e "$pipe_elf" >"$out/pipeline.a2l" || true
  demangle <"$out/pipeline.pcs" >"$out/pipeline.pcs.txt"
  awk -v total="$((w_sum - n * toggle))" '
    FNR == NR { all[$1] = $2; worst[$1] = $3; s = $0; sub(/^[^ ]+ [^ ]+ [^ ]+ /, "", s); sym[$1] = s; next }
    /^0x[0-9a-f]+$/ { a = sprintf("0x%06x", strtonum_hex(substr($0, 3))); st = 1; next }
    st == 1 { fn[a] = ($0 == "??") ? sym[a] : $0; st = 2; next }
    st == 2 {
      ln[a] = $0; sub(/.*\//, "", ln[a]); sub(/ \(discriminator.*/, "", ln[a])
      if (ln[a] ~ /^\?\?/) ln[a] = "(no line info)"
      st = 0; next
    }
    function strtonum_hex(h,   i, v, c) {
      v = 0; h = tolower(h)
      for (i = 1; i <= length(h); i++) { c = index("0123456789abcdef", substr(h, i, 1)) - 1; v = v * 16 + c }
      return v
    }
    END {
      for (a in all) { F[fn[a]] += all[a]; FW[fn[a]] += worst[a]; L[ln[a] "  " fn[a]] += all[a]; LW[ln[a] "  " fn[a]] += worst[a] }
      for (f in F) printf "F %10d %6.1f%% %6d  %s\n", F[f], total ? 100 * F[f] / total : 0, FW[f], f
      for (l in L) printf "L %10d %6.1f%% %6d  %s\n", L[l], total ? 100 * L[l] / total : 0, LW[l], l
    }' "$out/pipeline.pcs.txt" "$out/pipeline.a2l" >"$out/pipeline.prof"
  echo "-- by innermost source function (all windows: cycles, share; worst window: cycles):"
  grep '^F' "$out/pipeline.prof" | sort -k2,2nr | head -n 10 | cut -c3-
  echo "-- hottest source lines (same columns; full list in $out/pipeline.prof):"
  grep '^L' "$out/pipeline.prof" | sort -k2,2nr | head -n 10 | cut -c3-
  echo "-- source lines of the worst window:"
  grep '^L' "$out/pipeline.prof" | sort -k4,4nr | awk '$4 > 0' | head -n 10 | cut -c3-
fi

# --- 8. the image computed the real thing ------------------------------------
actual=$(grep '^result:' "$out/pipeline.txt" || true)
echo "== result"
echo "avr : ${actual#result: }"
echo "host: ${expected#result: }"
truth=$(sed -n 's/.*True wheel travel over the signal: \([0-9.]*\) turns.*/\1/p' "$root/firmware/bench/bench_signal.hpp")
if [ -n "$truth" ]; then # information only: accuracy is the core tests' business
  awk -v t="$truth" -v a="${actual#result: }" 'BEGIN {
    du = t * 3.14159265 * 11500 / 20; split(a, f, " "); split(f[1], d, "[=,]")
    printf "truth: %s turns of the D = 11.5 mm wheel = %.0f du per wheel; distance error L %+.2f%% R %+.2f%%\n",
           t, du, 100 * (d[2] - du) / du, 100 * (d[3] - du) / du }'
fi
fail=0
if [ "$actual" != "$expected" ]; then
  echo "bench-avr: FAIL: the AVR image's result differs from the host build of the core"
  fail=1
fi
# bench_selftest.elf (selftest_main.cpp): compiler.hpp's inline assembly
# against libgcc's arithmetic on the target; failures,cases per helper.
self=$(grep '^result:' "$out/selftest.txt" || true)
pair() { echo "$self" | tr ' ' '\n' | sed -n "s/^$1=//p"; }
s_div16=$(pair distance); s_div8=$(pair turns); s_mul=$(pair rejected_q4)
echo "== AVR inline assembly vs libgcc on the target (wrong/cases): div_u32_q16 ${s_div16/,//}," \
  "div_q8 ${s_div8/,//}, mul16_shr8 ${s_mul/,//}"
case "$s_div16,$s_div8,$s_mul" in
  0,[1-9]*,0,[1-9]*,0,[1-9]*) ;;
  *) echo "bench-avr: FAIL: the AVR inline assembly disagrees with libgcc (see $out/selftest.txt)"; fail=1 ;;
esac

# --- 9. budgets -----------------------------------------------------------------
# (FAIL lines go to stdout, just before the summary, so the report is whole.)
check() { # check NAME VALUE BUDGET UNIT
  if [ "$2" -gt "$3" ]; then
    if [ "$budgets" = enforce ]; then
      echo "bench-avr: FAIL: $1 = $2$4 exceeds the budget of $3$4"
      fail=1
    else
      echo "bench-avr: over budget (reported, not enforced): $1 = $2$4 > $3$4"
    fi
  fi
}
check flash "$flash" "$FLASH_BUDGET" " B"
check "static RAM" "$ram" "$RAM_BUDGET" " B"
check cycles_max "$cycles_max" "$CYCLES_MAX_BUDGET" ""
check cycles_mean "$cycles_mean" "$CYCLES_MEAN_BUDGET" ""
echo "(details: $out/pipeline.txt, $out/baseline.txt)"
echo "avr $mcu pipeline: flash=$flash B ram=$ram B cycles_max=$cycles_max cycles_mean=$cycles_mean"
exit $fail
