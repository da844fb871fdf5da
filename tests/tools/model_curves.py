#!/usr/bin/env python3
"""model_curves.py -- the paper's curve observations (issue 14), measured from
a recorded database (the trials, force_samples and displacement_fields that
`make run` writes), never from the model's internals.

    model_curves.py DB [--expect-fail NAME ...]

Prints one line per check: its name, the measured figure, the paper's
criterion and ok/FAIL.  Exits 1 if a check fails that is not listed with
--expect-fail (and 1 if a listed one passes: the list must be kept honest).

Definitions (ours where the paper gives none).  Per method, curves are the
mean over its trials aligned at insertion start (the paper's "average
profile", Fig. 11(b)); the phase structure of X is read from the curve
smoothed over 1 s (direct) or one reciprocation cycle (5 s at 4 mm/s, 20 s
at 1 mm/s), the waves from the rest.  At a point: the peak is the maximum of
the smoothed X during insertion; deformation runs from 10% to 95% of it,
the plateau (cutting phase) from 95% to the end of insertion.  The tip has
passed a point when the tip (the mean of the four segments) is a tip length
(3 mm) past the tissue the point follows: the point's start plus its X at
that moment (X is the material's displacement, and the probe pushes the
material ahead of it before the tip arrives); the rise after the passing
and the cutting phase's length and waves are measured from there.
"""
import math
import sqlite3
import sys

PAPER = {  # Table I / II: (value, SD; 0 = none -> 10%)
    ('direct', 1): dict(peak_force_n=(0.69, 0.04), work_mj=(25.23, 0.73),
                        x53_peak_mm=(3.68, 0.28), x53_relax_mm=(1.78, 0.13),
                        x53_plateau_mm=(3.63, 0.25)),
    ('reciprocal', 4): dict(peak_force_n=(0.56, 0.08), work_mj=(19.69, 0.97),
                            x53_peak_mm=(3.53, 0.19), x53_relax_mm=(1.65, 0.09),
                            x53_plateau_mm=(2.92, 0.14)),
    ('reciprocal', 1): dict(peak_force_n=(0.37, 0), work_mj=(12.92, 0),
                            x53_peak_mm=(2.96, 0.21), x53_relax_mm=(2.29, 0.18),
                            x53_plateau_mm=(2.24, 0.17)),
}
LABEL = {('direct', 1): 'd', ('reciprocal', 4): 'r4', ('reciprocal', 1): 'r1'}
results = []


def check(name, ok, figure, crit):
    results.append((name, bool(ok), figure, crit))


def mean(v):
    v = [x for x in v if x is not None and not math.isnan(x)]
    return sum(v) / len(v) if v else float('nan')


def sd(v):
    m = mean(v)
    return math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else 0


def corr(a, b):
    ma, mb = mean(a), mean(b)
    sa = math.sqrt(sum((x - ma) ** 2 for x in a))
    sb = math.sqrt(sum((x - mb) ** 2 for x in b))
    if sa == 0 or sb == 0:
        return 1.0
    return sum((x - ma) * (y - mb) for x, y in zip(a, b)) / (sa * sb)


def smooth(v, w):
    """Centred moving mean over w samples (shrinking at the ends)."""
    n, h, out, c = len(v), w // 2, [], [0.0]
    for x in v:
        c.append(c[-1] + x)
    for i in range(n):
        lo, hi = max(0, i - h), min(n, i + h + 1)
        out.append((c[hi] - c[lo]) / (hi - lo))
    return out


def main():
    db = sys.argv[1]
    expect = set()
    args = sys.argv[2:]
    while args:
        if args[0] == '--expect-fail' and len(args) > 1:
            expect.add(args[1])
            args = args[2:]
        else:
            sys.exit('usage: model_curves.py DB [--expect-fail NAME ...]')
    con = sqlite3.connect(db)
    q = con.execute
    cid = q("SELECT max(campaign_id) FROM trials WHERE status='completed'").fetchone()[0]
    trials = q("""SELECT id, method, speed_mm_s, t_start_ns, t_insert_ns, t_hold_ns,
        t_retract_ns, tare_n, peak_force_n, work_mj, x53_peak_mm, x53_relax_mm,
        x53_plateau_mm, t_cut_ns FROM trials WHERE status='completed'
        AND campaign_id=? ORDER BY id""", (cid,)).fetchall()
    by = {}
    for t in trials:
        by.setdefault((t[1], int(round(t[2]))), []).append(t)
    cols = ['x_%d_3' % a for a in range(1, 6)] + ['y_1_3', 'y_5_3']
    curves, forces, tipc = {}, {}, {}
    for key, ts in by.items():
        acc = None
        fac = None
        for t in ts:
            tid, t0, t1, t2 = t[0], t[4], t[5], t[6]
            rows = q("SELECT t_ns, %s FROM displacement_fields WHERE trial_id=? "
                     "AND t_ns>=? AND t_ns<=? ORDER BY t_ns" % ','.join(cols),
                     (tid, t0, t2)).fetchall()
            # 100 ms grid relative to insertion start
            grid = {}
            for r in rows:
                k = int(round((r[0] - t0) / 1e8))
                grid[k] = r[1:]
            n = int(round((t2 - t0) / 1e8)) + 1
            ser = [grid.get(k) for k in range(n)]
            for k in range(n):  # fill rare gaps by the previous sample
                if ser[k] is None:
                    ser[k] = ser[k - 1] if k > 0 else (0.0,) * len(cols)
            if acc is None:
                acc = [[0.0] * n for _ in cols]
            for k in range(min(n, len(acc[0]))):
                for j in range(len(cols)):
                    acc[j][k] += ser[k][j] / len(ts)
            # force, 50 ms means, from insertion start to hold end
            fr = q("SELECT t_ns / 50000000, avg(force_n) FROM force_net WHERE trial_id=? "
                   "AND t_ns>=? AND t_ns<=? GROUP BY 1 ORDER BY 1", (tid, t0, t2)).fetchall()
            fs = [f for _, f in fr]
            if fac is None:
                fac = [0.0] * len(fs)
            for k in range(min(len(fs), len(fac))):
                fac[k] += fs[k] / len(ts)
        curves[key] = dict(zip(cols, acc))
        t = ts[0]
        sr = q("SELECT t_ns, (pos_0_mm + pos_1_mm + pos_2_mm + pos_3_mm) / 4 FROM "
               "segment_states WHERE trial_id=? AND t_ns>=? AND t_ns<=? ORDER BY t_ns",
               (t[0], t[4], t[5])).fetchall()
        n = int(round((t[5] - t[4]) / 1e8)) + 1
        tc, j = [], 0
        for k in range(n):
            while j + 1 < len(sr) and sr[j + 1][0] <= t[4] + k * 100000000:
                j += 1
            tc.append(sr[j][1] if sr else 0)
        tipc[key] = tc
        forces[key] = fac
        curves[key]['_ins_n'] = int(round((ts[0][5] - ts[0][4]) / 1e8))

    # --- Table I/II cells from the trials table -----------------------------
    for key, cells in PAPER.items():
        ts = by.get(key, [])
        for col, (v, s) in cells.items():
            idx = {'peak_force_n': 8, 'work_mj': 9, 'x53_peak_mm': 10,
                   'x53_relax_mm': 11, 'x53_plateau_mm': 12}[col]
            m = mean([t[idx] for t in ts])
            tol = s if s > 0 else 0.1 * v
            check('table_%s_%s' % (LABEL[key], col), abs(m - v) <= tol,
                  '%.3f (%+.2f %s)' % (m, (m - v) / tol, 'SD' if s > 0 else 'x10%'),
                  '%.3f +- %.3f' % (v, tol))

    # --- 2: X phases at [5,3] and [1,3] -------------------------------------
    win = {('direct', 1): 10, ('reciprocal', 4): 50, ('reciprocal', 1): 200}
    phase = {}
    for key, c in curves.items():
        nins = c['_ins_n']
        for pt in ('x_5_3', 'x_1_3'):
            x = c[pt]
            xs = smooth(x[:nins + 1], win[key])
            pk = max(xs)
            kpk = xs.index(pk)
            k10 = next(k for k, v in enumerate(xs) if v >= 0.10 * pk)
            k95 = next(k for k, v in enumerate(xs) if v >= 0.95 * pk)
            plat = xs[k95:nins + 1]
            # the tip (mean of the four) a tip length past the point: past
            # the material the PIV point follows, which the probe has pushed
            # x[k] mm forward by then (the deformation phase; [5,3] about
            # 1.2 mm before the tip arrives), not past where it started
            xa = 25.0 + 6.6 * (int(pt[2]) - 1) + 3.0
            kp = next((k for k, v in enumerate(tipc[key]) if v >= xa + x[k]), nins)
            drift = (xs[nins] - xs[kp]) / max(1e-9, xs[kp])
            low = min(plat) / pk
            end = x[nins]
            relax = x[-1]
            drop2 = x[nins] - x[min(len(x) - 1, nins + 20)]
            phase[(key, pt)] = dict(D=(k95 - k10) / 10, C=(nins - kp) / 10, pk=pk,
                                    drift=drift, low=low, relax=relax,
                                    imm=drop2 / max(1e-9, end - relax), kpk=kpk,
                                    nins=nins)
        L = LABEL[key]
        for pt in ('x_5_3', 'x_1_3'):
            p = phase[(key, pt)]
            nm = '[5,3]' if pt == 'x_5_3' else '[1,3]'
            check('plateau_%s_%s' % (L, pt[2] + pt[4]),
                  abs(p['drift']) <= 0.10 and p['nins'] - p['kpk'] >= 20,
                  '%s rise after the tip passed %+.0f%%, peak %.1f s before the end' % (
                      nm, 100 * p['drift'], (p['nins'] - p['kpk']) / 10),
                  'within 10%, peak >= 2 s before the end')
            check('drop_%s_%s' % (L, pt[2] + pt[4]), p['imm'] >= 0.5,
                  '%s %.0f%% of the hold drop in the first 2 s' % (nm, 100 * p['imm']),
                  'immediate drop (>= 50% in 2 s)')
        a, b = phase[(key, 'x_5_3')], phase[(key, 'x_1_3')]
        check('phases_%s' % L, a['D'] > b['D'] and a['C'] < b['C'],
              'deform/after-pass [5,3] %.1f/%.1f s, [1,3] %.1f/%.1f s' % (a['D'], a['C'], b['D'], b['C']),
              '[5,3] longer deformation, shorter cutting than [1,3]')
        ra, rb = a['relax'] / a['pk'], b['relax'] / b['pk']
        check('offset_%s' % L, 0.7 <= ra / rb <= 1.43,
              'relax/peak [5,3] %.2f, [1,3] %.2f' % (ra, rb),
              'offsets proportional to peaks (ratios within 0.7-1.43)')

    # --- 3: axial gradient along row 3 --------------------------------------
    for key, c in curves.items():
        nins = c['_ins_n']
        pks = [max(smooth(c['x_%d_3' % a][:nins + 1], win[key])) for a in range(1, 6)]
        check('gradient_%s' % LABEL[key], pks[4] == max(pks),
              'row 3 peaks ' + ' '.join('%.2f' % v for v in pks),
              '[5,3] largest of row 3')

    # --- 4: Y at [5,3] ------------------------------------------------------
    for key, c in curves.items():
        nins = c['_ins_n']
        y = c['y_5_3']
        ym = max(y[:nins + 1])
        k10 = next(k for k, v in enumerate(y) if v >= 0.10 * ym)
        k90 = next(k for k, v in enumerate(y) if v >= 0.90 * ym)
        comp = mean(y[k90:nins + 1])
        rel = y[-1] / y[nins] if y[nins] > 0 else float('nan')
        L = LABEL[key]
        side = comp > 1.5 if key[0] == 'direct' else comp < 1.5
        check('y_level_%s' % L, side, 'Y[5,3] compression mean %.3f mm' % comp,
              '%s 1.5 mm' % ('above' if key[0] == 'direct' else 'below'))
        check('y_phases_%s' % L, (k90 - k10) >= 10 and nins - k90 >= 30 and rel <= 0.95,
              'rise %.1f s, compression %.1f s, hold end/insertion end %.2f' % (
                  (k90 - k10) / 10, (nins - k90) / 10, rel),
              'rise >= 1 s, compression >= 3 s, relaxes >= 5% in the hold')
    ys = []
    for key, ts in by.items():
        for t in ts:
            r = q("SELECT y_5_3 FROM displacement_fields WHERE trial_id=? AND t_ns<=? "
                  "ORDER BY t_ns DESC LIMIT 1", (t[0], t[5])).fetchone()
            ys.append(r[0])
    check('y_spread', sd(ys) > 1e-3, 'SD of Y[5,3] at insertion end %.4f mm' % sd(ys),
          'varies between trials')

    # --- 5: reciprocal waves -------------------------------------------------
    for key, paper in ((('reciprocal', 4), 1.21), (('reciprocal', 1), 1.32)):
        ts = by.get(key, [])
        ratio = mean([t[10] for t in ts]) / mean([t[12] for t in ts])
        check('wave_ratio_%s' % LABEL[key], abs(ratio / paper - 1) <= 0.15,
              'X[5,3] peak/plateau %.3f' % ratio, '%.2f +- 15%%' % paper)
        c = curves[key]
        amp = {}
        for pt in ('x_5_3', 'x_1_3'):
            p = phase[(key, pt)]
            x = c[pt][:p['nins'] + 1]
            xs = smooth(x, win[key])
            seg = range(max(p['nins'] - int(p['C'] * 10), 0), p['nins'] + 1)
            amp[pt] = math.sqrt(mean([(x[k] - xs[k]) ** 2 for k in seg])) if len(seg) > 1 else 0
        check('wave_entry_%s' % LABEL[key], amp['x_1_3'] > amp['x_5_3'],
              'wave RMS [1,3] %.3f mm, [5,3] %.3f mm' % (amp['x_1_3'], amp['x_5_3']),
              'more prominent near the entry')

    # --- 6: force onset without a step; hold relaxation ----------------------
    holds = {}
    for key, ts in by.items():
        steps = []
        for t in ts:
            tid, t0, t1, t2, tcut = t[0], t[4], t[5], t[6], t[13]
            lo = (tcut if tcut and tcut > 0 else t0) - 2000000000
            fr = q("SELECT t_ns / 50000000, avg(force_n) FROM force_net WHERE trial_id=? "
                   "AND t_ns>=? AND t_ns<=? GROUP BY 1 ORDER BY 1",
                   (tid, max(lo, t0), max(lo, t0) + 12000000000)).fetchall()
            f = [v for _, v in fr]
            steps.append(max([f[k + 2] - f[k] for k in range(len(f) - 2)] + [0]) / t[8])
        f = forces[key]
        nins = int(round((ts[0][5] - ts[0][4]) / 5e7))
        fend = mean(f[nins - 2:nins + 1])
        fh = mean(f[-10:])
        holds[key] = fh / fend
        check('onset_step_%s' % LABEL[key], max(steps) <= 0.01,
              'largest 100 ms rise near onset %.2f%% of peak' % (100 * max(steps)),
              '<= 1% of the peak (a steady rise)')
        # The rise after the onset at the scale of the whole curve (what a
        # person sees in Fig. 7(b)): the mean force's largest rise over
        # 3 mm of the probe's advance (at its overall speed, 70 mm over the
        # insertion), against the mean rise per 3 mm from the onset to the
        # insertion's end.
        on = mean([(t[13] - t[4]) / 1e9 for t in ts if t[13] and t[13] > 0])
        w3 = int(round(3.0 * nins / 70.0))  # 50 ms bins per 3 mm
        k0 = int(on / 0.05)
        if 0 <= k0 < nins - w3:
            top = max(f[k + w3] - f[k] for k in range(k0, nins - w3 + 1))
            per = (f[nins] - f[k0]) * w3 / (nins - k0)
            knee = top / per if per > 0 else float('inf')
        else:
            knee = float('nan')
        check('onset_knee_%s' % LABEL[key], knee <= 2.0,
              'largest rise over 3 mm after the onset %.2fx the mean' % knee,
              '<= 2x (a steady rise, no knee)')
    hv = list(holds.values())
    check('hold_similar', max(hv) - min(hv) <= 0.15,
          'hold end / insertion end ' + ' / '.join('%s %.0f%%' % (LABEL[k], 100 * v)
                                                   for k, v in holds.items()),
          'within 15 percentage points')

    # --- 7: variation ---------------------------------------------------------
    for key, ts in by.items():
        r = corr([t[8] for t in ts], [t[9] for t in ts])
        check('corr_%s' % LABEL[key], r < 0.99, 'r(peak, work) %.3f' % r, '< 0.99')
        on = [(t[13] - t[4]) / 1e9 for t in ts if t[13] and t[13] > 0]
        check('onset_sd_%s' % LABEL[key], sd(on) >= 0.2,
              'onset %.2f +- %.2f s' % (mean(on), sd(on)), 'SD >= 0.2 s')
    ts = by[('reciprocal', 4)]
    cv = sd([t[8] for t in ts]) / mean([t[8] for t in ts])
    check('cv_r4_peak', cv >= 0.07, 'reciprocal 4 mm/s peak CV %.1f%%' % (100 * cv),
          '>= half the paper\'s 14%')
    tares = [t[7] for t in trials]
    check('tare_noise', any(abs(v) > 0 for v in tares),
          'tares %.4f..%.4f N' % (min(tares), max(tares)), 'an additive noise floor')

    bad = 0
    for name, ok, fig, crit in results:
        tag = 'ok' if ok else 'FAIL'
        if name in expect:
            tag = 'FAIL (known)' if not ok else 'ok (listed as known failure!)'
            bad += ok
        else:
            bad += not ok
        print('%-22s %-62s [%s] %s' % (name, fig, crit, tag))
    print('model_curves: %d checks, %d failed, %d known failures listed' % (
        len(results), sum(not r[1] for r in results), len(expect)))
    return 1 if bad else 0


if __name__ == '__main__':
    sys.exit(main())
