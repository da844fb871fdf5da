#!/usr/bin/env python3
"""summary_check.py -- recompute a campaign's Tables I and II from the
exported CSVs alone and compare them with GET /campaigns/{id}/summary.

For every completed trial: the force series (/trials/{id}/force, CSV), the
segment states (/trials/{id}/segments, CSV: probe_mm is the mean segment
position) and the displacement fields (/trials/{id}/displacement, CSV).
  peak force  max F over insertion and hold (t_insert_ns .. t_retract_ns)
  work        sum of (F_i + F_i-1)/2 * (x_i - x_i-1) over the insertion
              (t_insert_ns .. t_hold_ns), x the probe advance, linear
              between segment states and held beyond them; N mm = mJ
  X53 peak    max x_5_3 over insertion and hold
  X53 relax   mean x_5_3 over the last 0.5 s of the hold
Then per method: n, mean, sample SD, and the change against direct in %.

usage: summary_check.py URL CAMPAIGN_ID     exit 0 when everything agrees
"""
import csv
import io
import json
import math
import sys
import urllib.request

URL, CID = sys.argv[1], int(sys.argv[2])
REL = 1e-6
failures = 0


def get(path):
    with urllib.request.urlopen(URL + path, timeout=120) as r:
        return r.read().decode()


def rows(path):
    return list(csv.DictReader(io.StringIO(get(path + "?format=csv"))))


def close(a, b, what):
    global failures
    if a is None or b is None:
        ok = a is None and b is None
    else:
        ok = math.isclose(a, b, rel_tol=REL, abs_tol=1e-12)
    if not ok:
        failures += 1
        print(f"FAIL {what}: recomputed {a!r}, daemon {b!r}")


def mean_sd(v):
    v = [x for x in v if x is not None]
    if not v:
        return None, None
    m = sum(v) / len(v)
    if len(v) < 2:
        return m, None
    return m, math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1))


def probe_at(ts, xs, t, hint):
    if t <= ts[0]:
        return xs[0], hint
    if t >= ts[-1]:
        return xs[-1], hint
    i = hint
    if i >= len(ts) - 1 or ts[i] > t:
        i = 0
    while i + 1 < len(ts) and ts[i + 1] < t:
        i += 1
    if ts[i + 1] == ts[i]:
        return xs[i + 1], i
    f = (t - ts[i]) / (ts[i + 1] - ts[i])
    return xs[i] + f * (xs[i + 1] - xs[i]), i


def figures(tr):
    t0, t1, t2 = tr["t_insert_ns"], tr["t_hold_ns"], tr["t_retract_ns"]
    force = [(int(r["t_ns"]), float(r["force_n"])) for r in rows(f"/trials/{tr['id']}/force")]
    seg = [(int(r["t_ns"]), float(r["probe_mm"])) for r in rows(f"/trials/{tr['id']}/segments")]
    disp = [(int(r["t_ns"]), float(r["x_5_3"])) for r in rows(f"/trials/{tr['id']}/displacement")
            if r["x_5_3"] != ""]
    pts, pxs = [t for t, _ in seg], [x for _, x in seg]
    peak, work, have, hint = -math.inf, 0.0, False, 0
    xprev = fprev = 0.0
    for t, f in force:
        if t < t0 or t > t2:
            continue
        peak = max(peak, f)
        if not pts or t > t1:
            continue
        x, hint = probe_at(pts, pxs, t, hint)
        if have:
            work += 0.5 * (f + fprev) * (x - xprev)
        xprev, fprev, have = x, f, True
    xin = [x for t, x in disp if t0 <= t <= t2]
    tail = [x for t, x in disp if t2 - 500000000 <= t <= t2]
    return {"peak_force_n": peak, "work_mj": work,
            "x53_peak_mm": max(xin) if xin else None,
            "x53_relax_mm": sum(tail) / len(tail) if tail else None}


summary = json.loads(get(f"/campaigns/{CID}/summary"))
trials = json.loads(get(f"/trials?campaign={CID}&status=completed&limit=1000"))["trials"]
by_method = {}
for tr in trials:
    fig = figures(tr)
    for k, v in fig.items():
        close(v, tr[k], f"trial {tr['id']} {k}")
    by_method.setdefault(tr["method_idx"], []).append((fig, tr))

direct = None
for m in summary["methods"]:
    got = by_method.get(m["method_idx"], [])
    if m["n"] != len(got):
        failures += 1
        print(f"FAIL method {m['label']}: n {m['n']}, recomputed {len(got)}")
    for k in ("peak_force_n", "work_mj", "x53_peak_mm", "x53_relax_mm"):
        mean, sd = mean_sd([f[k] for f, _ in got])
        close(mean, m["figures"][k]["mean"], f"{m['label']} {k} mean")
        close(sd, m["figures"][k]["sd"], f"{m['label']} {k} sd")
    # the plateau is the daemon's analysis; its mean must still be the trials' mean
    mean, sd = mean_sd([t["x53_plateau_mm"] for _, t in got])
    close(mean, m["figures"]["x53_plateau_mm"]["mean"], f"{m['label']} plateau mean")
    if m["method"] == "direct" and direct is None:
        direct = m
for m in summary["methods"]:
    if direct is None or m is direct:
        continue
    for k in ("peak_force_n", "work_mj"):
        d = direct["figures"][k]["mean"]
        close((m["figures"][k]["mean"] - d) / abs(d) * 100, m["change_vs_direct_pct"][k],
              f"{m['label']} {k} change vs direct")
    print(f"{m['label']}: peak {m['figures']['peak_force_n']['mean']:.3f} N "
          f"({m['change_vs_direct_pct']['peak_force_n']:+.1f} %), "
          f"work {m['figures']['work_mj']['mean']:.2f} mJ "
          f"({m['change_vs_direct_pct']['work_mj']:+.1f} %)")
print(f"{len(trials)} trials recomputed from CSV, {failures} disagreement(s)")
sys.exit(1 if failures else 0)
