#!/usr/bin/env python3
"""sweep.py - the scenario tests over many seeds (make sweep).

make test runs tests/fusion/test_scenarios on one fixed seed, with bars set
below what every seed of this sweep measured. The sweep runs the same
program on SWEEP_SEEDS (default: twelve), keeps each log under
BUILD/sweep/, and prints per scenario and profile the spread of every
figure the test asserts, against the claims (ξ_t >= 1.07 ξ_r recording,
unified bones below every camera's, ...) without a margin: a seed below a
claim is information for docs/fusion.md, not a CI failure.

Usage: BUILD=build python3 tools/sweep.py [SEED...]
Writes BUILD/sweep/summary.md (the table docs/fusion.md quotes).
SWEEP_REUSE=1 summarises the logs already in BUILD/sweep without running.
Exit 0 when every run finished with a summary line, 1 otherwise.
"""
import os
import re
import subprocess
import sys

DEFAULT_SEEDS = [20261212 + i for i in range(10)] + [1234, 7]

# The claims, without a margin (what the sweep reports against).
CLAIM_XI = {"live": 1.03, "recording": 1.07}
CLAIM_BACK = 98.0
CLAIM_CALIB_MM, CLAIM_CALIB_DEG = 30.0, 2.0
HIGHER_WORSE = ("calib_mm", "calib_deg", "swaps", "bone_worse", "mpjpe_cm")

RX = {
    "xi": re.compile(r"^(?:ok|FAIL) - (\w+) \((\w+)\): mean xi_t \S+ >= \S+ x "
                     r"mean xi_r \S+ \(ratio ([\d.]+)"),
    "bone": re.compile(r"^(?:ok|FAIL) - (\w+) \((\w+)\): unified bone-length.*?"
                       r"\((\d+) of (\d+) bone x camera pairs not; smallest "
                       r"margin (-?[\d.]+) m\)"),
    "mpjpe": re.compile(r"^(?:ok|FAIL) - (\w+) \((\w+)\): unified MPJPE ([\d.]+) m "
                        r"below the best camera's \(cam\d+ ([\d.]+) m\)"),
    "swaps": re.compile(r"^(?:ok|FAIL) - (\w+) \((\w+)\): no unified frame with "
                        r"left/right swapped \((\d+)\)"),
    "back": re.compile(r"^(?:ok|FAIL) - (\w+) \((\w+)\): cam\d+ back-facing "
                       r"judged back in ([\d.]+)%"),
    "calib": re.compile(r"^(?:ok|FAIL) - (\w+): camera \d+ self-calibrated .*?"
                        r"\(([\d.]+) m, ([\d.]+) deg"),
}


def run(build, seed, outdir):
    log = os.path.join(outdir, "scenarios-%d.log" % seed)
    if os.environ.get("SWEEP_REUSE") == "1":
        return 0, log
    env = dict(os.environ, TEST_SEED=str(seed))
    prog = os.path.join(build, "tests/fusion/test_scenarios")
    with open(log, "w") as f:
        rc = subprocess.call([prog], stdout=f, stderr=subprocess.STDOUT,
                             env=env)
    return rc, log


def parse(log):
    fig = {}
    fails = 0
    summary = False
    for line in open(log, errors="replace"):
        if line.startswith("FAIL"):
            fails += 1
        if re.match(r"^\d+ passed, \d+ failed", line):
            summary = True
        for key, rx in RX.items():
            m = rx.match(line)
            if not m:
                continue
            g = m.groups()
            if key == "calib":
                fig.setdefault(("walk", "calibration", "calib_mm"), []).append(
                    1000 * float(g[1]))
                fig.setdefault(("walk", "calibration", "calib_deg"), []).append(
                    float(g[2]))
                continue
            sc, prof = g[0], g[1]
            if key == "xi":
                fig[(sc, prof, "xi")] = [float(g[2])]
            elif key == "bone":
                fig[(sc, prof, "bone_worse")] = [int(g[2])]
                fig[(sc, prof, "bone_margin_mm")] = [1000 * float(g[4])]
            elif key == "mpjpe":
                fig[(sc, prof, "mpjpe_cm")] = [100 * float(g[2])]
            elif key == "swaps":
                fig[(sc, prof, "swaps")] = [int(g[2])]
            elif key == "back":
                fig.setdefault((sc, prof, "back_pct"), []).append(float(g[2]))
    return fig, fails, summary


def main():
    build = os.environ.get("BUILD", "build")
    seeds = [int(s, 0) for s in sys.argv[1:]] or [
        int(s, 0) for s in os.environ.get("SWEEP_SEEDS", "").split()] or \
        DEFAULT_SEEDS
    outdir = os.path.join(build, "sweep")
    os.makedirs(outdir, exist_ok=True)
    per_seed = {}
    broken = 0
    for s in seeds:
        rc, log = run(build, s, outdir)
        fig, fails, summary = parse(log)
        per_seed[s] = fig
        if not summary:
            broken += 1
        print("seed %d: %s, %d check(s) failed%s" % (
            s, "ran" if summary else "BROKEN (no summary)", fails,
            "" if rc == 0 else " (rc %d)" % rc), flush=True)
    keys = sorted({k for f in per_seed.values() for k in f})
    lines = ["# make sweep: test_scenarios over %d seeds" % len(seeds), "",
             "Seeds: %s (each scenario runs on seed + 0/1/2, the "
             "calibration on seed + 3)." % ", ".join(map(str, seeds)), "",
             "| scenario | profile | figure | min | max | worst seed | "
             "claim | seeds failing the claim |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for k in keys:
        vals = []
        for s in seeds:
            v = per_seed[s].get(k)
            if v:
                worst = max(v) if k[2] in HIGHER_WORSE else min(v)
                vals.append((worst, s))
        if not vals:
            continue
        lo = min(v for v, _ in vals)
        hi = max(v for v, _ in vals)
        # the first seed with the worst value
        worst_val = (max if k[2] in HIGHER_WORSE else min)(v for v, _ in vals)
        worst_seed = next(s for v, s in vals if v == worst_val)
        claim, bad = "", []
        if k[2] == "xi":
            claim = ">= %.2f" % CLAIM_XI[k[1]]
            bad = [s for v, s in vals if v < CLAIM_XI[k[1]]]
        elif k[2] == "bone_worse":
            claim = "0 pairs"
            bad = [s for v, s in vals if v > 0]
        elif k[2] == "bone_margin_mm":
            claim = "> 0"
            bad = [s for v, s in vals if v <= 0]
        elif k[2] == "swaps":
            claim = "0"
            bad = [s for v, s in vals if v > 0]
        elif k[2] == "back_pct":
            claim = ">= %.0f %%" % CLAIM_BACK
            bad = [s for v, s in vals if v < CLAIM_BACK]
        elif k[2] == "calib_mm":
            claim = "< %.0f mm" % CLAIM_CALIB_MM
            bad = [s for v, s in vals if v >= CLAIM_CALIB_MM]
        elif k[2] == "calib_deg":
            claim = "< %.1f deg" % CLAIM_CALIB_DEG
            bad = [s for v, s in vals if v >= CLAIM_CALIB_DEG]
        fmt = "%.3f" if k[2] == "xi" else "%.1f" if k[2] in (
            "calib_mm", "bone_margin_mm", "back_pct") else "%.2f" if k[2] in (
            "calib_deg", "mpjpe_cm") else "%d"
        lines.append("| %s | %s | %s | %s | %s | %d | %s | %s |" % (
            k[0], k[1], k[2], fmt % lo, fmt % hi, worst_seed, claim or "-",
            ", ".join(map(str, bad)) if bad else "none"))
    text = "\n".join(lines) + "\n"
    with open(os.path.join(outdir, "summary.md"), "w") as f:
        f.write(text)
    print(text)
    print("logs and summary.md in %s" % outdir)
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
