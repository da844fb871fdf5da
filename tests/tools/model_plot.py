#!/usr/bin/env python3
"""model_plot.py -- an SVG of the recorded curves to hold against the paper's
Figs. 7(b), 9-11: per method (rows), the force (left), X at [5,3] and [1,3]
(middle) and Y at [5,3] and [1,3] (right) against time from insertion start,
each the mean over the method's trials of the latest campaign in DB.

    model_plot.py DB OUT.svg

Reads the database only (trials, force_net, displacement_fields).
"""
import sqlite3
import sys

W, H = 330, 200          # one panel
ML, MR, MT, MB = 52, 12, 26, 34
COLORS = ('#c0392b', '#2471a3', '#7d3c98')


def curves(con, method, speed):
    ts = con.execute("""SELECT id, t_insert_ns, t_hold_ns, t_retract_ns FROM trials
        WHERE status='completed' AND method=? AND round(speed_mm_s)=? AND campaign_id=
        (SELECT max(campaign_id) FROM trials WHERE status='completed') ORDER BY id""",
                     (method, speed)).fetchall()
    n = len(ts)
    f_acc, d_acc = {}, {}
    for tid, t0, t1, t2 in ts:
        for k, f in con.execute("""SELECT (t_ns - ?) / 100000000, avg(force_n) FROM force_net
                WHERE trial_id=? AND t_ns>=? AND t_ns<=? GROUP BY 1""", (t0, tid, t0, t2)):
            f_acc[k] = f_acc.get(k, 0) + f / n
        for r in con.execute("""SELECT (t_ns - ?) / 100000000, x_5_3, x_1_3, y_5_3, y_1_3
                FROM displacement_fields WHERE trial_id=? AND t_ns>=? AND t_ns<=?""",
                             (t0, tid, t0, t2)):
            a = d_acc.setdefault(r[0], [0, 0, 0, 0])
            for j in range(4):
                a[j] += r[1 + j] / n
    t_ins = (ts[0][2] - ts[0][1]) / 1e9
    ks = sorted(f_acc)
    force = [(k / 10, f_acc[k]) for k in ks]
    kd = sorted(d_acc)
    disp = [[(k / 10, d_acc[k][j]) for k in kd] for j in range(4)]
    return force, disp, t_ins, n


def panel(out, x0, y0, title, series, ymax, ylab, t_end, t_ins, labels):
    pw, ph = W - ML - MR, H - MT - MB
    X = lambda t: x0 + ML + pw * t / t_end
    Y = lambda v: y0 + MT + ph * (1 - v / ymax)
    out.append('<text x="%d" y="%d" font-size="12" font-weight="bold">%s</text>' % (
        x0 + ML, y0 + 16, title))
    out.append('<rect x="%d" y="%d" width="%d" height="%d" fill="none" stroke="#444"/>' % (
        x0 + ML, y0 + MT, pw, ph))
    for i in range(5):
        v = ymax * i / 4
        out.append('<text x="%d" y="%.1f" font-size="9" text-anchor="end">%g</text>' % (
            x0 + ML - 4, Y(v) + 3, round(v, 3)))
        out.append('<line x1="%d" x2="%d" y1="%.1f" y2="%.1f" stroke="#ddd"/>' % (
            x0 + ML, x0 + ML + pw, Y(v), Y(v)))
    step = 20 if t_end <= 120 else 50
    t = 0
    while t <= t_end:
        out.append('<text x="%.1f" y="%d" font-size="9" text-anchor="middle">%d</text>' % (
            X(t), y0 + MT + ph + 12, t))
        t += step
    out.append('<text x="%d" y="%d" font-size="9" text-anchor="middle">time from insertion '
               'start (s); insertion ends at the dashed line</text>' % (
                   x0 + ML + pw / 2, y0 + H - 6))
    out.append('<text x="%d" y="%d" font-size="9" transform="rotate(-90 %d %d)" '
               'text-anchor="middle">%s</text>' % (x0 + 12, y0 + MT + ph / 2, x0 + 12,
                                                   y0 + MT + ph / 2, ylab))
    out.append('<line x1="%.1f" x2="%.1f" y1="%d" y2="%d" stroke="#888" '
               'stroke-dasharray="4 3"/>' % (X(t_ins), X(t_ins), y0 + MT, y0 + MT + ph))
    for j, s in enumerate(series):
        pts = ' '.join('%.1f,%.1f' % (X(t), Y(max(0, min(ymax, v)))) for t, v in s)
        out.append('<polyline fill="none" stroke="%s" stroke-width="1.2" points="%s"/>' % (
            COLORS[j], pts))
        out.append('<text x="%d" y="%d" font-size="10" fill="%s">%s</text>' % (
            x0 + ML + 6, y0 + MT + 12 + 12 * j, COLORS[j], labels[j]))


def main():
    con = sqlite3.connect(sys.argv[1])
    out = []
    methods = (('direct', 1, 'direct 1 mm/s'), ('reciprocal', 4, 'reciprocal Vs 4 mm/s'),
               ('reciprocal', 1, 'reciprocal Vs 1 mm/s'))
    for i, (m, v, name) in enumerate(methods):
        force, disp, t_ins, n = curves(con, m, v)
        t_end = force[-1][0] if force else 1
        y0 = i * H
        panel(out, 0, y0, '%s: force (mean of %d)' % (name, n), [force], 0.8, 'force (N)',
              t_end, t_ins, ['net force'])
        panel(out, W, y0, '%s: X' % name, [disp[0], disp[1]], 5, 'X (mm)', t_end, t_ins,
              ['X [5,3]', 'X [1,3]'])
        panel(out, 2 * W, y0, '%s: Y' % name, [disp[2], disp[3]], 2.5, 'Y (mm)', t_end,
              t_ins, ['Y [5,3]', 'Y [1,3]'])
        out.append('<line x1="%d" x2="%d" y1="%.1f" y2="%.1f" stroke="#999" '
                   'stroke-dasharray="2 2"/>' % (2 * W + ML, 3 * W - MR,
                                                 y0 + MT + (H - MT - MB) * (1 - 1.5 / 2.5),
                                                 y0 + MT + (H - MT - MB) * (1 - 1.5 / 2.5)))
    with open(sys.argv[2], 'w') as f:
        f.write('<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" '
                'font-family="sans-serif"><rect width="100%%" height="100%%" fill="white"/>\n'
                % (3 * W, 3 * H))
        f.write('\n'.join(out))
        f.write('\n</svg>\n')


if __name__ == '__main__':
    main()
