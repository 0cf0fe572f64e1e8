#!/usr/bin/python3
"""mocap_plot.py DIR - the figures of mocap-eval --plot DIR, from the CSV
files mocap-eval wrote there (fusion/eval.h, tools/mocap_eval.cpp), with
Debian's python3-matplotlib. Each PNG is 1200 x 800 px:

  plot_bones.png    bone length over time, each camera (its front-facing
                    frames) against the unified skeleton and the ideal:
                    the paper's Table 1 as a figure
  plot_xi.png       xi (bounding-box overlap) per frame, each camera and
                    unified
  plot_sources.png  which camera each unified joint came from, over time
  plot_mpjpe.png    MPJPE over time per source, where truth exists (a
                    figure that says so when the recording has none)
  plot_rig.png      the rig from above: cameras with their fields of view,
                    the actor's track (unified, and truth when known)

Exit 0, 1 when a CSV is missing or unreadable (named on stderr).
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402

# the page's camera colours (web/page/app.js)
CAM = ["#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#42d4f4",
       "#f032e6", "#bfef45"]
W, H, DPI = 12, 8, 100
FOV_H = 58.5  # Kinect v1 depth, degrees


def read(d, name):
    path = os.path.join(d, name)
    try:
        with open(path, newline="") as f:
            rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    except OSError as e:
        sys.exit("mocap_plot: %s: %s" % (path, e.strerror))
    if not rows:
        sys.exit("mocap_plot: %s: empty" % path)
    head, body = rows[0], rows[1:]
    cols = {h: [] for h in head}
    for r in body:
        for h, v in zip(head, r):
            try:
                cols[h].append(float(v) if v != "" else math.nan)
            except ValueError:
                cols[h].append(v)
    return head, cols


def sources(head):
    """Source names in column order: cam0.. then unified."""
    out = []
    for h in head:
        s = h.split(":")[0].split("_")[0]
        if s not in out and s != "frame":
            out.append(s)
    return out


def colour(src):
    return "black" if src == "unified" else CAM[int(src[3:]) % len(CAM)]


def save(fig, d, name):
    fig.savefig(os.path.join(d, name), dpi=DPI)
    plt.close(fig)


def bones(d):
    head, c = read(d, "bone_series.csv")
    _, ideal = read(d, "bones.csv")
    names = ideal["bone"]
    srcs = sources(head)
    n = len(names)
    cols = 5
    rows = (n + cols - 1) // cols
    fig, axs = plt.subplots(rows, cols, figsize=(W, H), sharex=True)
    axs = axs.flatten()
    for b, name in enumerate(names):
        ax = axs[b]
        for s in srcs:
            y = [v * 100 for v in c["%s:%s" % (s, name)]]
            uni = s == "unified"
            ax.plot(c["frame"], y, color=colour(s), lw=1.6 if uni else 0.7,
                    label=s, zorder=3 if uni else 2)
        ax.axhline(ideal["ideal_m"][b] * 100, color="grey", ls="--", lw=0.8)
        ax.set_title(name, fontsize=8)
        ax.tick_params(labelsize=6)
    for ax in axs[n:]:
        ax.axis("off")
    h, lab = axs[0].get_legend_handles_labels()
    fig.legend(h, lab, loc="upper center", ncol=len(srcs), fontsize=8)
    fig.suptitle("Bone length (cm) over frames: each camera where it faces "
                 "the actor, the unified skeleton (black), the ideal (dashed)",
                 fontsize=10, y=0.94)
    fig.tight_layout(rect=(0, 0, 1, 0.92))
    save(fig, d, "plot_bones.png")


def xi(d):
    head, c = read(d, "xi.csv")
    fig, ax = plt.subplots(figsize=(W, H))
    for h in head[1:]:
        if h == "xi_r":
            continue
        s = "unified" if h == "xi_unified" else "cam" + h[len("xi_cam"):]
        y = c[h]
        ok = [v for v in y if not math.isnan(v)]
        mean = " mean %.3f" % (sum(ok) / len(ok)) if ok else " (none)"
        ax.plot(c["frame"], y, color=colour(s), lw=2 if s == "unified" else 0.9,
                label=s + mean)
    ok = [v for v in c["xi_r"] if not math.isnan(v)]
    if ok:
        ax.plot(c["frame"], c["xi_r"], color="grey", ls=":", lw=1.2,
                label="xi_r (front cameras' mean) %.3f" % (sum(ok) / len(ok)))
    ax.set_xlabel("frame")
    ax.set_ylabel("xi: share of the actor's depth points inside the bone boxes")
    ax.set_title("Bounding-box overlap xi per frame, each camera (front-facing) "
                 "and the unified skeleton")
    ax.legend(loc="lower right")
    ax.grid(alpha=0.3)
    if not any(not math.isnan(v) for h in head[1:] for v in c[h]):
        ax.text(0.5, 0.5, "no depth in this recording: xi needs the cloud",
                transform=ax.transAxes, ha="center")
    save(fig, d, "plot_xi.png")


def source_map(d):
    head, c = read(d, "source_series.csv")
    joints = head[1:]
    frames = c["frame"]
    ncam = max([int(v) for j in joints for v in c[j] if not math.isnan(v)] + [0]) + 1
    grid = [[int(v) + 1 for v in c[j]] for j in joints]  # 0 = not tracked
    cmap = ListedColormap(["#dddddd"] + CAM[:max(ncam, 1)])
    fig, ax = plt.subplots(figsize=(W, H))
    ax.imshow(grid, aspect="auto", interpolation="nearest", cmap=cmap,
              vmin=0, vmax=max(ncam, 1),
              extent=(frames[0] - 0.5 if frames else 0,
                      frames[-1] + 0.5 if frames else 1, len(joints) - 0.5, -0.5))
    ax.set_yticks(range(len(joints)))
    ax.set_yticklabels(joints, fontsize=8)
    ax.set_xlabel("frame")
    ax.set_title("Source camera of each unified joint over time")
    handles = [plt.Rectangle((0, 0), 1, 1, color=CAM[k]) for k in range(ncam)]
    handles.append(plt.Rectangle((0, 0), 1, 1, color="#dddddd"))
    ax.legend(handles, ["cam%d (%.0f %%)" % (k, 100 * share(grid, k + 1))
                        for k in range(ncam)] +
              ["not tracked (%.0f %%)" % (100 * share(grid, 0))],
              loc="upper center", bbox_to_anchor=(0.5, -0.07), ncol=ncam + 1)
    fig.tight_layout()
    save(fig, d, "plot_sources.png")


def share(grid, v):
    n = sum(len(r) for r in grid)
    return sum(r.count(v) for r in grid) / n if n else 0


MIN_TRUTH = 10  # frames with truth before a curve over time means anything


def mpjpe(d):
    head, c = read(d, "mpjpe_series.csv")
    fig, ax = plt.subplots(figsize=(W, H))
    any_truth = False
    uni = [v for v in c.get("unified_m", []) if not math.isnan(v)]
    for h in head[1:] if len(uni) >= MIN_TRUTH else []:
        s = h[:-2]
        y = [v * 100 for v in c[h]]
        ok = [v for v in y if not math.isnan(v)]
        if not ok:
            continue
        any_truth = True
        ax.plot(c["frame"], y, color=colour(s), lw=2 if s == "unified" else 0.8,
                label="%s mean %.1f cm" % (s, sum(ok) / len(ok)))
    ax.set_xlabel("frame")
    ax.set_ylabel("mean per-joint position error (cm)")
    ax.grid(alpha=0.3)
    if any_truth:
        ax.set_title("MPJPE over time against the ground truth (cameras over "
                     "their front-facing frames)")
        ax.legend(loc="upper right")
    else:
        ax.set_title("MPJPE over time")
        ax.text(0.5, 0.5, "ground truth (MOCAP_TRUTH) in %d of %d frames:\n"
                "MPJPE over time is drawn only where truth exists" %
                (len(uni), len(c["frame"])),
                transform=ax.transAxes, ha="center", va="center", fontsize=16)
    save(fig, d, "plot_mpjpe.png")


def rig(d):
    _, cams = read(d, "cameras.csv")
    _, t = read(d, "track.csv")
    fig, ax = plt.subplots(figsize=(W, H))
    half = math.radians(FOV_H / 2)
    for i, cid in enumerate(cams.get("camera", [])):
        k = int(cid)
        x, z = cams["x"][i], cams["z"][i]
        ax_, az = cams["axis_x"][i], cams["axis_z"][i]
        a = math.atan2(az, ax_)
        r = 4.0
        wedge = [(x, z), (x + r * math.cos(a - half), z + r * math.sin(a - half)),
                 (x + r * math.cos(a + half), z + r * math.sin(a + half))]
        ax.fill([p[0] for p in wedge], [p[1] for p in wedge], color=CAM[k % 8],
                alpha=0.12)
        ax.plot(x, z, marker="s", ms=12, color=CAM[k % 8])
        ax.annotate("", xy=(x + 0.5 * math.cos(a), z + 0.5 * math.sin(a)),
                    xytext=(x, z), arrowprops=dict(arrowstyle="->", color=CAM[k % 8], lw=2))
        ax.text(x, z + 0.25, "cam%d" % k, ha="center", color=CAM[k % 8], fontsize=11)
    if sum(1 for v in t["truth_x"] if not math.isnan(v)) >= MIN_TRUTH:
        ax.plot(t["truth_x"], t["truth_z"], color="#00a0a0", ls="--", lw=1.4,
                label="truth root", zorder=4)
    ax.plot(t["unified_x"], t["unified_z"], color="black", lw=1.4,
            label="unified root (the actor's track)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_title("The rig from above: cameras placed by the calibration, fields "
                 "of view (%.1f deg), the actor's track" % FOV_H)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right")
    save(fig, d, "plot_rig.png")


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: mocap_plot.py DIR")
    d = sys.argv[1]
    for f in (bones, xi, source_map, mpjpe, rig):
        f(d)
    print("mocap_plot: wrote %s/{plot_bones,plot_xi,plot_sources,plot_mpjpe,"
          "plot_rig}.png" % d, file=sys.stderr)


if __name__ == "__main__":
    main()
