#!/usr/bin/env python3
"""Time the print-grade planner's own joint path with TOPP-RA (the `toppra` package) under the
same joint speed and acceleration limits, with the TCP speed capped at the requested print
speed on the print segments, and compare the job times (issue 19, item 4).

    bash scripts/bench_timing.sh            # sets up .deps/bench-venv, runs `uv_print parts`, then this
    python3 scripts/bench_timing.py PARTS_OUT [--grid N] [--print-speed MM_S]

PARTS_OUT is the output of `uv_print parts` (PARTS_OUT/<part>/<placement>/ref.json and
optimal.json). For each part and placement it prints: the plan's duration, TOPP-RA's duration
for the same joint path (cubic spline through the samples, parameterised by the TCP arc
length s (in m for the solver), N grid points), their ratio, the largest constant print speed the joint
path's geometry allows on its swaths (q̇ = q′(s)·v and q̈ ≈ q″(s)·v² within the limits at
every interior print point; the swath ends, where the path bends into the links, are left
out), the plan's print speed (its slowest swath) and its share of that bound capped at the
requested speed (issue 19's target: ≥ 95 %).

The TCP speed cap is a joint velocity limit that varies along the path: on print segments
|q̇_j| ≤ min(v_max,j, v_print·|q′_j(s)|), which bounds ṡ ≤ v_print by the joint that moves
most per mm. Limits: the URDF's velocity limits and params/robot.yaml's accelerations, as the
planner uses them (read from the repository files, not duplicated here). TOPP-RA times the
path twice: at 100 % of the limits ("toppra s", the ratio the issue's target is stated in)
and at the shares the planner times against (`optimal.velocity_factor` /
`acceleration_factor` of params/planner.yaml, or of --params FILE; "at plan's" columns), the
like-for-like comparison.
"""
import json
import math
import re
import sys
import time
from pathlib import Path

import numpy as np
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint

REPO = Path(__file__).resolve().parent.parent


def limits():
    """(vmax, amax) per joint from the URDF and params/robot.yaml."""
    robot = (REPO / "params/robot.yaml").read_text()
    urdf_rel = re.search(r"^urdf:\s*(\S+)", robot, re.M).group(1)
    urdf = (REPO / "params" / urdf_rel).resolve().read_text()
    vmax = {}
    for m in re.finditer(r'<joint name="(joint_\d)"[^>]*>(.*?)</joint>', urdf, re.S):
        v = re.search(r'velocity="([0-9.eE+-]+)"', m.group(2))
        if v:
            vmax[m.group(1)] = float(v.group(1))
    amax = {m.group(1): float(m.group(2))
            for m in re.finditer(r"^\s+(joint_\d):\s*([0-9.eE+-]+)", robot, re.M)}
    names = [f"joint_{k}" for k in range(1, 7)]
    return np.array([vmax[n] for n in names]), np.array([amax[n] for n in names])


def load(dir_: Path):
    ref = json.loads((dir_ / "ref.json").read_text())["points"]
    traj = json.loads((dir_ / "optimal.json").read_text())["points"]
    s = np.array([p["s_m"] * 1e3 for p in ref])
    q = np.array([p["positions_rad"] for p in traj])
    prt = np.array([p["print"] for p in ref])
    t = np.array([p["t_s"] for p in traj])
    return s, q, prt, t


def print_runs(prt, first=0, stop=None):
    """(a, b): the first and last index of each maximal run of print points, scanning from
    `first` while the index is below `stop` (default: the end)."""
    n = len(prt)
    stop = n if stop is None else stop
    k = first
    while k < stop:
        if not prt[k]:
            k += 1
            continue
        a = k
        while k + 1 < n and prt[k + 1]:
            k += 1
        yield a, k
        k += 1


def slowest_swath_mm_s(s, t, prt):
    """The plan's print speed: the least, over its swaths, of the median TCP speed of the
    segments inside the swath (both ends printing, the swath's first and last segment left
    out, as the uniform bound leaves the ends out)."""
    speeds = []
    for a, b in print_runs(prt):
        seg = [(s[i + 1] - s[i]) / (t[i + 1] - t[i]) for i in range(a + 1, b - 1)
               if t[i + 1] > t[i] and s[i + 1] > s[i]]
        if seg:
            speeds.append(float(np.median(seg)))
    return min(speeds) if speeds else float("nan")


def strictly_increasing(s, q, prt):
    """Drop samples that do not advance along s (turns in place): the spline needs a
    strictly increasing parameter. Returns the kept samples and how many were dropped."""
    keep = [0]
    for k in range(1, len(s)):
        if s[k] > s[keep[-1]] + 1e-6:
            keep.append(k)
    return s[keep], q[keep], prt[keep], len(s) - len(keep)


def uniform_speed_bound(s, q, prt, vmax, amax):
    """Largest constant TCP speed the swaths' interiors allow, mm/s."""
    best = math.inf
    for a, b in print_runs(prt, first=1, stop=len(s) - 1):
        for i in range(a + 2, b - 1):
            h1, h2 = s[i] - s[i - 1], s[i + 1] - s[i]
            if h1 <= 1e-9 or h2 <= 1e-9:
                continue
            d1 = (q[i + 1] - q[i - 1]) / (h1 + h2)
            d2 = 2 * ((q[i + 1] - q[i]) / h2 - (q[i] - q[i - 1]) / h1) / (h1 + h2)
            for j in range(6):
                if abs(d1[j]) > 1e-12:
                    best = min(best, vmax[j] / abs(d1[j]))
                if abs(d2[j]) > 1e-12:
                    best = min(best, math.sqrt(amax[j] / abs(d2[j])))
    return best


def toppra_duration(s_mm, q, prt, vmax, amax, v_print_mm_s, grid):
    # in metres: with s in mm, ṡ² reaches 1e5 and TOPP-RA's solver finds no profile at all
    s = s_mm / 1000.0
    v_print = v_print_mm_s / 1000.0
    path = ta.SplineInterpolator(s, q)
    print_at = lambda x: prt[min(np.searchsorted(s, x, side="right"), len(s) - 1)] and \
        prt[max(np.searchsorted(s, x, side="right") - 1, 0)]

    def vlim(x):
        lim = vmax.copy()
        if print_at(x):
            d = np.abs(path(x, 1))
            lim = np.minimum(lim, v_print * d + 1e-9)
        return np.vstack((-lim, lim)).T

    pc_vel = constraint.JointVelocityConstraintVarying(vlim)
    pc_acc = constraint.JointAccelerationConstraint(amax)
    gridpoints = np.linspace(s[0], s[-1], grid)
    instance = algo.TOPPRA([pc_vel, pc_acc], path, gridpoints=gridpoints,
                           parametrizer="ParametrizeConstAccel")
    traj = instance.compute_trajectory(0, 0)
    if traj is None:
        return None
    return traj.duration


def planner_factors(path):
    """(velocity_factor, acceleration_factor) of the planner parameter file's `optimal`."""
    text = path.read_text()
    block = re.search(r"^optimal:\s*\n((?:[ \t]+.*\n?)*)", text, re.M)
    body = block.group(1) if block else ""
    get = lambda key: float(re.search(rf"^\s+{key}:\s*([0-9.eE+-]+)", body, re.M).group(1))
    return get("velocity_factor"), get("acceleration_factor")


def main():
    args = sys.argv[1:]
    if not args:
        sys.exit(__doc__)
    grid = 20000
    v_print = 200.0
    if "--grid" in args:
        k = args.index("--grid"); grid = int(args[k + 1]); del args[k:k + 2]
    if "--print-speed" in args:
        k = args.index("--print-speed"); v_print = float(args[k + 1]); del args[k:k + 2]
    params = REPO / "params/planner.yaml"
    if "--params" in args:
        k = args.index("--params"); params = Path(args[k + 1]); del args[k:k + 2]
    vf, af = planner_factors(params)
    out = Path(args[0])
    vmax, amax = limits()
    rows = []
    print(f"TOPP-RA {getattr(ta, '__version__', '0.6.10')}, {grid} grid points, print speed cap {v_print} mm/s; "
          f"vmax {np.round(vmax, 3).tolist()} rad/s, amax {np.round(amax, 3).tolist()} rad/s²; "
          f"the plan's shares {vf} / {af} ({params.name})")
    print(f"{'part':<16}{'placement':<10}{'points':>8}{'plan s':>10}{'toppra s':>10}"
          f"{'ratio':>7}{'at plan s':>11}{'ratio':>7}{'uniform bound mm/s':>20}{'print mm/s':>12}"
          f"{'of bound':>10}{'toppra time':>13}")
    for part in sorted(p for p in out.iterdir() if p.is_dir()):
        for placement in ("default", "other"):
            d = part / placement
            if not (d / "optimal.json").is_file():
                continue
            s, q, prt, t_plan = load(d)
            plan_s = t_plan[-1]
            held = slowest_swath_mm_s(s, t_plan, prt)
            s2, q2, prt2, dropped = strictly_increasing(s, q, prt)
            bound = uniform_speed_bound(s2, q2, prt2, vmax, amax)
            t0 = time.time()
            try:
                dur = toppra_duration(s2, q2, prt2, vmax, amax, v_print, grid)
                dur_plan = toppra_duration(s2, q2, prt2, vmax * vf, amax * af, v_print, grid)
            except Exception as e:  # a failing case is reported, not fatal
                dur = dur_plan = None
                print(f"  {part.name} {placement}: toppra failed: {e}", file=sys.stderr)
            took = time.time() - t0
            ratio = plan_s / dur if dur else float("nan")
            ratio_plan = plan_s / dur_plan if dur_plan else float("nan")
            rows.append({"part": part.name, "placement": placement, "points": len(s),
                         "dropped_in_place": dropped, "plan_s": plan_s, "toppra_s": dur,
                         "ratio": ratio, "toppra_at_plan_limits_s": dur_plan,
                         "ratio_at_plan_limits": ratio_plan,
                         "uniform_bound_mm_s": min(bound, 1e9),
                         "print_mm_s": held, "print_share_of_bound": held / min(bound, v_print),
                         "toppra_wall_s": took})
            print(f"{part.name:<16}{placement:<10}{len(s):>8}{plan_s:>10.1f}"
                  f"{(dur or float('nan')):>10.1f}{ratio:>7.2f}{(dur_plan or float('nan')):>11.1f}"
                  f"{ratio_plan:>7.2f}{min(bound, 1e9):>20.1f}{held:>12.1f}"
                  f"{100 * held / min(bound, v_print):>9.1f}%{took:>12.1f}s")
    (out / "timing.json").write_text(json.dumps(rows, indent=2) + "\n")
    print(f"wrote {out / 'timing.json'}")


if __name__ == "__main__":
    main()
