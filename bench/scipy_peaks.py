#!/usr/bin/python3
"""scipy find_peaks peer of `glint detect`: the same trace CSV, offline, vectorised.

A fair, competent desktop implementation of wheel-mode period detection, for
the benchmark (speed) and as a quality baseline (it can write EVENTS.csv and
SUMMARY.json in `glint detect`'s format, so glint-score scores it too):

  1. read the `adc` (and optional `driven`) column with np.loadtxt(usecols=...)
     (numpy >= 1.23's C parser; np.genfromtxt is ~10x slower);
  2. median of 3 (removes single-sample spikes), then a range gate: samples
     outside the local 1..99 % envelope (+15 % + 3 counts) are interpolated
     (removes the bigger multi-sample bursts);
  3. local period estimates: FFT autocorrelation of 4096-sample blocks, peak
     in the plausible lag range 50..400 samples per turn;
  4. moving average over one tooth, P/12 samples (P = median block estimate):
     nulls the tooth ripple, keeps the once-per-turn eccentricity;
  5. scipy.signal.find_peaks(-y, prominence=..., distance=...) for the Min
     peaks, and find_peaks(y, ...) for the Max peaks (prominence: 35 % of the
     typical per-turn swing; distance: 55 % of the shortest block period);
     the side with the smaller period spread is used (Min normally; Max when
     the minima are flat);
  6. periods = differences of the minima; reference = running median of 7
     periods; a period within [0.75, 1.33] x reference is accepted, others are
     "rejected" (doubles / fragments);
  7. still detection: 128-sample windows (two 64-sample blocks) whose swing is
     below max(4, 15 % of the typical swing) are still; still while driven
     (for the window and 256 samples before it) = stall (events at the
     window's end);
  8. distance = pi*D * sum over moving samples of 1/reference (per-sample
     odometer, like the paper's delta = S/n), with still samples excluded.

Usage: scipy_peaks.py TRACE.csv [--events E.csv --summary S.json] [--rate Hz] [--diameter mm]
Prints one line: samples, periods, distance, seconds.
"""
import argparse
import json
import sys
import time

import numpy as np
import scipy.fft as sfft
from scipy.ndimage import median_filter, uniform_filter1d
from scipy.signal import find_peaks


def load(path):
    with open(path, "r") as f:
        line = f.readline()
        skip = 1
        while line.startswith("#"):
            line = f.readline()
            skip += 1
    cols = [c.strip() for c in line.strip().split(",")]
    if "adc" not in cols:
        sys.exit(f"scipy_peaks: {path}: no 'adc' column in the header")
    use = [cols.index("adc")] + ([cols.index("driven")] if "driven" in cols else [])
    a = np.loadtxt(path, delimiter=",", skiprows=skip, usecols=use, dtype=np.int32, comments="#", ndmin=2)
    adc = a[:, 0].astype(np.float32)
    driven = a[:, 1].astype(bool) if a.shape[1] > 1 else np.ones(len(adc), bool)
    return adc, driven


def block_periods(x, block=4096, lo=50, hi=400):
    """Dominant period (samples) of each block, from the FFT autocorrelation."""
    n = len(x) // block
    if n == 0:
        block, n = len(x), 1
    b = x[: n * block].reshape(n, block).astype(np.float32)
    b = b - b.mean(axis=1, keepdims=True)
    nfft = 1 << int(np.ceil(np.log2(block + hi + 1)))
    f = sfft.rfft(b, nfft, axis=1)
    ac = sfft.irfft(f.real ** 2 + f.imag ** 2, nfft, axis=1)[:, : hi + 1]
    ac /= np.arange(block, block - hi - 1, -1, dtype=np.float32)  # unbiased
    # the first local maximum within 3 % of the best one: one turn, not two
    # (lags P and 2P are about equally strong), and not a tooth multiple near P
    seg = ac[:, lo:hi + 1]
    peak = np.zeros_like(seg, dtype=bool)
    peak[:, 1:-1] = (seg[:, 1:-1] > seg[:, :-2]) & (seg[:, 1:-1] >= seg[:, 2:])
    good = peak & (seg >= 0.97 * seg.max(axis=1, keepdims=True))
    first = np.where(good.any(axis=1), np.argmax(good, axis=1), np.argmax(seg, axis=1))
    return (lo + first).astype(np.float64), block


def gate(x, block=4096, q=1.0):
    """Replace samples outside the local envelope (per-block 1..99 % range,
    widened by 15 % + 3 counts) by linear interpolation: removes the bigger
    multi-sample bursts that a median of 3 cannot."""
    n = len(x)
    nb = max(1, n // block)
    xb = x[: nb * block].reshape(nb, block)
    lo = np.percentile(xb, q, axis=1)
    hi = np.percentile(xb, 100 - q, axis=1)
    m = 0.15 * (hi - lo) + 3.0
    lo = np.repeat(lo - m, block)
    hi = np.repeat(hi + m, block)
    if len(lo) < n:
        lo = np.concatenate((lo, np.full(n - len(lo), lo[-1])))
        hi = np.concatenate((hi, np.full(n - len(hi), hi[-1])))
    bad = (x < lo) | (x > hi)
    if bad.any() and not bad.all():
        good = np.flatnonzero(~bad)
        x = x.copy()
        x[bad] = np.interp(np.flatnonzero(bad), good, x[good])
    return x


def extrema(y, prom, dist, sign):
    idx, _ = find_peaks(sign * y, prominence=prom, distance=dist)
    return idx


def spread(idx):
    """Relative period spread: MAD of successive differences / median."""
    if len(idx) < 8:
        return np.inf
    d = np.diff(idx).astype(np.float64)
    med = np.median(d)
    return float(np.median(np.abs(d - med)) / med)


def detect(adc, driven, rate, diameter):
    n = len(adc)
    x = median_filter(adc, size=3, mode="nearest")
    x = gate(x)
    pb, block = block_periods(x)
    P = float(np.median(pb))
    w = max(1, int(round(P / 12.0)))
    y = uniform_filter1d(x, size=w, mode="nearest")

    # typical per-turn swing: median over (every 4th) block of the 1..99 % range
    nb = max(1, n // block)
    yb = y[: nb * block].reshape(nb, block)[::4]
    swing = float(np.median(np.percentile(yb, 99, axis=1) - np.percentile(yb, 1, axis=1)))

    # still windows: 64-sample blocks, swing over two consecutive blocks
    B = 64
    m = n // B
    yy = y[: m * B].reshape(m, B)
    bmax, bmin = yy.max(axis=1), yy.min(axis=1)
    wmax = np.maximum(bmax, np.roll(bmax, 1))
    wmin = np.minimum(bmin, np.roll(bmin, 1))
    wmax[0], wmin[0] = bmax[0], bmin[0]
    still_b = (wmax - wmin) < max(4.0, 0.15 * swing)
    still = np.zeros(n, bool)
    still[: m * B] = np.repeat(still_b, B)
    # a still window covers the block before it too
    still[: m * B - B] |= np.repeat(still_b[1:], B)

    # Min peaks are usually the sharper ones (paper §3); when they are flat
    # (elongated minima, clipped tops...) the Max peaks give steadier periods:
    # use whichever side has the smaller period spread.
    dist = max(20, int(0.55 * np.percentile(pb, 2)))
    prom = max(3.0, 0.35 * swing)
    mins = extrema(y, prom, dist, -1.0)
    maxs = extrema(y, prom, dist, +1.0)
    mins = mins if spread(mins) <= spread(maxs) else maxs

    per = np.diff(mins).astype(np.float64)
    ev_s = mins[1:]
    if len(per):
        ref = median_filter(per, size=7, mode="nearest")
    else:
        ref = per
    ok = (per >= 0.75 * ref) & (per <= 1.33 * ref)
    # the reference level the "odometer" uses: last accepted period
    level = np.where(ok, per, np.nan)
    idx = np.where(ok, np.arange(len(per)), 0)
    np.maximum.accumulate(idx, out=idx)
    level = level[idx] if len(per) else level
    level = np.where(np.isnan(level), P, level)

    # distance: per sample 1/level (level from the last event before the sample), still excluded
    moving = ~still
    per_sample = np.full(n, 1.0 / P)
    if len(per):
        seg_start = np.concatenate(([0], ev_s))
        seg_val = np.concatenate(([1.0 / level[0]], 1.0 / level))
        counts = np.diff(np.concatenate((seg_start, [n])))
        per_sample = np.repeat(seg_val, counts)
    turns = float(np.sum(per_sample[moving]))
    distance_mm = turns * np.pi * diameter

    # stalls: still while driven for the whole window and the 256 samples before it
    # (a wheel that was just switched on is still spinning up)
    cs = np.concatenate(([0], np.cumsum(~driven)))
    look = 384
    lo_i = np.maximum(np.arange(n) - look, 0)
    driven_long = (cs[np.arange(n) + 1] - cs[lo_i]) == 0
    st = still & driven_long
    d = np.diff(st.astype(np.int8), prepend=0, append=0)
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1)
    return dict(mins=mins, per=per, ok=ok, ev_s=ev_s, starts=starts, ends=ends,
                distance_mm=distance_mm, turns=turns, P=P, w=w, swing=swing)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("trace")
    ap.add_argument("--events")
    ap.add_argument("--summary")
    ap.add_argument("--rate", type=float, default=1190.476)
    ap.add_argument("--diameter", type=float, default=11.5)
    a = ap.parse_args()

    t0 = time.perf_counter()
    adc, driven = load(a.trace)
    t1 = time.perf_counter()
    r = detect(adc, driven, a.rate, a.diameter)
    t2 = time.perf_counter()

    if a.events:
        rows = []
        for s, p, good in zip(r["ev_s"], r["per"], r["ok"]):
            rows.append((int(s), 1 if good else 0, p))
        for s in r["starts"]:
            rows.append((int(s) + 128, 2, 0.0))  # known only at the window's end
        for s in r["ends"]:
            rows.append((int(s), 3, 0.0))
        rows.sort()
        names = {0: "rejected", 1: "period", 2: "stall_start", 3: "stall_end"}
        with open(a.events, "w") as f:
            f.write("sample,event,value\n")
            for s, k, v in rows:
                f.write(f"{s},{names[k]},{v:g}\n")
    if a.summary:
        good = r["per"][r["ok"]]
        with open(a.summary, "w") as f:
            json.dump({"samples": int(len(adc)), "revolutions": int(round(r["turns"])),
                       "distance_mm": r["distance_mm"],
                       "mean_period": float(good.mean()) if len(good) else None,
                       "stalls": int(len(r["starts"])), "mode": "wheel",
                       "periods": int(len(good))}, f, indent=2)
    print(f"scipy_peaks: samples={len(adc)} P~{r['P']:.0f} boxcar={r['w']} periods={int(r['ok'].sum())} "
          f"rejected={int((~r['ok']).sum())} stalls={len(r['starts'])} distance_mm={r['distance_mm']:.1f} "
          f"load={t1 - t0:.2f}s detect={t2 - t1:.2f}s")


if __name__ == "__main__":
    main()
