#!/usr/bin/env python3
"""model_search.py -- a derivative-free fit of the Stribeck structure
(issue 14): a pattern search in the logarithms of the parameters over
`calibrate -e`, whose cost has steps where contacts switch between stick
and slip (the Levenberg-Marquardt fit of `calibrate -s` stalls on them).

    model_search.py CALIBRATE START_ARGS_FILE [-S seed ...] [-F w] [-T sd] [-r rounds] [-H sd] [-g] [-R] [-A] [-C]
                    [-O w] [-P w] [-D w] [-G w] [-K w] [-N w] [-W w] [-B] [-x name ...] [-j workers]

START_ARGS_FILE holds `-p name=value` words (the starting set).  Each round
tries every free parameter up and down by its step, two trials at a time
(two processes), keeps the best move, and halves a parameter's step when
neither direction helps.  The cost (search_cost()): every Table I/II cell's
(model - paper) / SD squared, and heavily once it passes 0.75 SD (-H; the
goal is every cell inside one SD with a margin); what
tests/default_campaign.sh checks (the reductions against direct within
10 percentage points of the paper's, Table II's order between methods);
the direct onset (7 +- 1 s) like a cell; the curve shapes' residuals of
`calibrate` at a third of their weight.
-P w weighs the X-rise-after-the-tip-passed residuals (the plateau
shapes, [5,3] and [1,3]) w times (eighth pass); -D w the X drops in the
hold's first 2 s (fifteenth pass: [5,3]; eighteenth: [1,3] too).
-G w weighs the axial gradient's ([5,3] the largest of row 3), -K w every
shape residual w times (eighteenth pass), -N w the onset knee's (the
largest force rise over 3 mm after the onset against the mean; twentieth
pass), -W w the hold ratios' (each method's hold end / insertion end
against their mean; twentieth pass); -B frees the re-stick speed
(`stick_band_m_s`).
-A frees static friction ageing (fresh_hold, age_s; ninth pass), -C the
torn surface closing onto the dimple's shaft (close0, close_s; fifteenth
pass).
-F w counts the first -S seed's cost w times in the mean over the seeds
(eleventh pass: several seeds fit the model's expectation, and the first,
1, is the samples `make run` records, which issue 14's table is read from);
-T sd starts the first seed's heavy penalty at sd instead of -H's (nineteenth
pass: hold the recorded campaign's cells inside one SD while the other
seeds' cells weigh as plain squares, with -H 3, say).
-x holds a parameter at its starting value (sixth pass: g_inf pinned
above the creep the plateaus fail on); -j 1 runs one trial at a time (one
heavy process on a shared machine; the default 2).
Prints the best set as `-p` words after each round.  Every parameter
stays inside its range (model/README.md) and 3% off either end; an
angle (the light sheet's azimuth) moves in degrees, modulo 360.
"""
import concurrent.futures as cf
import math
import re
import subprocess
import sys

# name: (lo, hi) -- the Stribeck structure's sourced ranges (model/README.md)
FREE = {
    'shear_mod_pa': (300, 4000), 'coulomb_pa': (50, 2000),
    'static_ratio': (1.05, 3.0), 'viscous_pa_s_m': (1e3, 1e6),
    'rate_exp': (0.2, 1.0), 'stribeck_m_s': (5e-5, 2e-2),
    'g_inf': (0.2, 0.97), 'relax_time_s': (1, 300),
    'cut_force_n': (1e-3, 0.03), 'wall_radius_m': (14.25e-3, 30.9e-3),
    'puncture_n': (5e-3, 0.2), 'indent_k_n_m2': (100, 5000),
    'y_drain': (0.02, 0.5), 'y_drain_s': (10, 600), 'y_split': (0.02, 0.6),
    'weak_inf': (0.1, 0.9), 'weak_m': (2e-3, 0.1),
    'bulk_area_m2': (1.2e-4, 6e-4), 'circ_coupling': (0.1, 3.0),
    'near_radius_m': (4.5e-3, 8.5e-3), 'piv_azimuth_deg': (0, 360),
    # a stuck contact's threshold over the sliding law's F(0+) (README)
    'static_hold': (1.0, 3.0),
}
# -g: the grip's decay at rest freed too (the defaults' mechanism)
GRIP = {'grip_inf': (0.5, 1.0), 'grip_time_s': (5, 300)}
# -R: a resting segment's interface relaxing (rest_inf, rest_s) freed too
REST = {'rest_inf': (0.3, 1.0), 'rest_s': (1, 60)}
# -B: the re-stick speed (a contact sticks when its slip falls below it)
BAND = {'stick_band_m_s': (2e-6, 2e-3)}
# -A: static friction ageing (a just-stuck contact's threshold, its time)
AGE = {'fresh_hold': (0.02, 1.0), 'age_s': (0.5, 60)}
# -C: the torn surface closing onto the dimple's shaft (close0, close_s;
# fifteenth pass)
CLOSE = {'close0': (0.05, 1.0), 'close_s': (2, 120)}
MARGIN = 1.03
ONSET_W = [1.0]	# -O: the weight of the onset-step shape residuals (x the shapes')
RISE_W = [1.0]	# -P: the weight of the X-rise (plateau) shape residuals
DROP_W = [1.0]	# -D: the weight of the X-drop (immediate relaxation) residuals
GRAD_W = [1.0]	# -G: the weight of the [5,3]-largest (axial gradient) residuals
SHAPE_W = [1.0]	# -K: every shape residual's weight (x a third of a cell's)
KNEE_W = [1.0]	# -N: the weight of the onset-knee (steady rise) residuals
HOLD_W = [1.0]	# -W: the weight of the hold-ratio (similar relaxation) residuals
HINGE = [0.75]	# -H: where a cell's heavy penalty starts, in SD
# calibrate's shape residuals by name, and the weight each takes
SHAPE_WEIGHT = {'rise [5,3]': RISE_W, 'rise [1,3]': RISE_W,
                'gradient': GRAD_W, 'onset step': ONSET_W,
                'X drop 2 s': DROP_W, 'X drop 2 s [1,3]': DROP_W,
                'onset knee': KNEE_W, 'hold vs mean': HOLD_W}
CELLS = ['peak', 'work', 'X53 peak', 'X53 relax', 'X53 plateau']
# The paper's values and SDs (Table I / II; r1 peak, work: 5% steps).
PAPER = [[(0.69, 0.04), (25.23, 0.73), (3.68, 0.28), (1.78, 0.13), (3.63, 0.25)],
         [(0.56, 0.08), (19.69, 0.97), (3.53, 0.19), (1.65, 0.09), (2.92, 0.14)],
         [(0.37, 0.0185), (12.92, 0.646), (2.96, 0.21), (2.29, 0.18), (2.24, 0.17)]]


def args_of(p):
    out = []
    for k, v in p.items():
        if k == 'static_ratio':
            out += ['-p', 'breakaway_pa=%.6g' % (v * p['coulomb_pa'])]
        else:
            out += ['-p', '%s=%.6g' % (k, v)]
    return out


def run(cal, fixed, p, seed):
    out = subprocess.run(['nice', '-n', '10', cal, '-e', '-S', str(seed)] +
                         fixed + args_of(p), capture_output=True, text=True,
                         check=False).stdout
    z, shapes, onset = [], [], None
    for line in out.splitlines():
        if line.startswith('  onset '):
            onset = float(line.split()[1])
        elif re.search(r' peak [-+]\d.*X53 plateau', line):
            z.append([float(x) for x in re.findall(r'[-+]\d+\.\d+', line)])
        elif 'rise [5,3]' in line and ';' in line:
            # "rise [5,3] -0.01; rise [1,3] -0.03; ...": (name, residual)
            for part in line[line.index('rise [5,3]'):].split(';'):
                if part.strip():
                    name, v = part.strip().rsplit(' ', 1)
                    shapes.append((name, float(v)))
    if len(z) != 3 or onset is None:
        return None
    return z, shapes, onset


def search_cost(res, hinge=None):
    if res is None:
        return 1e9
    z, shapes, onset = res
    hinge = HINGE[0] if hinge is None else hinge
    # The direct onset, 7 +- 1 s (the paper, III.B), like a cell.
    c = onset * onset + 40 * max(0, abs(onset) - hinge) ** 2
    val = [[PAPER[k][j][0] + z[k][j] * PAPER[k][j][1] for j in range(5)]
           for k in range(3)]
    for k in range(3):
        for j in range(5):
            a = abs(z[k][j]) * (0.5 if k == 2 and j < 2 else 1)
            w = 2 if j < 2 else 1
            c += w * a * a + 40 * max(0, a - hinge) ** 2
    # tests/default_campaign.sh: reductions within 10 points (margin 2).
    for k, j, paper in ((1, 0, -19), (1, 1, -22), (2, 0, -46), (2, 1, -49)):
        red = 100 * (val[k][j] / val[0][j] - 1)
        c += 2 * max(0, abs(red - paper) - 8) ** 2
    # Table II's order: peak and plateau r1 < r4 < d, relax r4 < d < r1.
    def less(a, b, m=0.03):
        return 4000 * max(0, a - b + m) ** 2
    c += less(val[2][2], val[1][2]) + less(val[1][2], val[0][2])
    c += less(val[2][4], val[1][4]) + less(val[1][4], val[0][4])
    c += less(val[1][3], val[0][3]) + less(val[0][3], val[2][3])
    # calibrate's shapes, by the names it prints them with.
    c += sum(s * s * SHAPE_WEIGHT.get(name, [1.0])[0]
             for name, s in shapes) * SHAPE_W[0] / 3
    return c


# An angle, searched in steps of degrees (100 x the step) and read modulo
# 360, with no bound to keep off (fifteenth pass: the log step's 3% margin
# had held the light sheet at 359 / 1.03 = 348.5 deg).
ANGLES = {'piv_azimuth_deg'}


def clamp(k, v):
    if k in ANGLES:
        return v % 360.0
    lo, hi = FREE[k]
    return min(max(v, lo * MARGIN), hi / MARGIN)


def stepped(k, v, step):
    if k in ANGLES:
        return clamp(k, v + 100 * step)
    return clamp(k, v * math.exp(step))


def main():
    if len(sys.argv) < 3 or sys.argv[1] in ('-h', '--help'):
        sys.stderr.write(__doc__)
        sys.exit(2)
    cal, start = sys.argv[1], sys.argv[2]
    seeds, rounds, i = [], 12, 3
    pinned, workers, first_w, first_hinge = set(), 2, 1.0, None
    while i < len(sys.argv):
        if sys.argv[i] == '-S':
            seeds.append(int(sys.argv[i + 1]))
        elif sys.argv[i] == '-r':
            rounds = int(sys.argv[i + 1])
        elif sys.argv[i] == '-O':
            ONSET_W[0] = float(sys.argv[i + 1])
        elif sys.argv[i] == '-P':
            RISE_W[0] = float(sys.argv[i + 1])
        elif sys.argv[i] == '-D':
            DROP_W[0] = float(sys.argv[i + 1])
        elif sys.argv[i] == '-G':
            GRAD_W[0] = float(sys.argv[i + 1])
        elif sys.argv[i] == '-K':
            SHAPE_W[0] = float(sys.argv[i + 1])
        elif sys.argv[i] == '-N':
            KNEE_W[0] = float(sys.argv[i + 1])
        elif sys.argv[i] == '-W':
            HOLD_W[0] = float(sys.argv[i + 1])
        elif sys.argv[i] == '-B':
            FREE.update(BAND)
            i -= 1
        elif sys.argv[i] == '-F':
            first_w = float(sys.argv[i + 1])
        elif sys.argv[i] == '-x':
            pinned.add(sys.argv[i + 1])
        elif sys.argv[i] == '-j':
            workers = int(sys.argv[i + 1])
        elif sys.argv[i] == '-H':
            HINGE[0] = float(sys.argv[i + 1])
        elif sys.argv[i] == '-T':
            first_hinge = float(sys.argv[i + 1])
        elif sys.argv[i] == '-g':
            FREE.update(GRIP)
            i -= 1
        elif sys.argv[i] == '-R':
            FREE.update(REST)
            i -= 1
        elif sys.argv[i] == '-A':
            FREE.update(AGE)
            i -= 1
        elif sys.argv[i] == '-C':
            FREE.update(CLOSE)
            i -= 1
        i += 2
    seeds = seeds or [1]
    words = open(start).read().split()
    p, fixed = {}, []
    for w in words:
        if w == '-p':
            continue
        k, v = w.split('=')
        if k in pinned:
            fixed += ['-p', w]
        elif k in FREE:
            p[k] = float(v)
        elif k == 'breakaway_pa':
            p['static_ratio'] = float(v)
        else:
            fixed += ['-p', w]
    p['static_ratio'] /= p['coulomb_pa']
    for k in sorted(set(FREE) - set(p) - pinned):
        sys.stderr.write('model_search: %s is not in %s: held at the '
                         'model\'s default (give it a value to free it)\n'
                         % (k, start))
    for k in p:
        p[k] = clamp(k, p[k])
    step = {k: 0.08 for k in p}

    def cost(q):
        w = [first_w] + [1.0] * (len(seeds) - 1)
        h = [first_hinge] + [None] * (len(seeds) - 1)
        return sum(wi * search_cost(run(cal, fixed, q, s), hi)
                   for wi, hi, s in zip(w, h, seeds)) / sum(w)

    best = cost(p)
    print('start cost %.3f' % best, flush=True)
    with cf.ThreadPoolExecutor(max_workers=workers) as ex:
        for r in range(rounds):
            moved = 0
            for k in list(p):
                if step[k] < 0.005:
                    continue
                trial = []
                for sg in (1, -1):
                    q = dict(p)
                    q[k] = stepped(k, p[k], sg * step[k])
                    trial.append(q)
                costs = list(ex.map(cost, trial))
                j = min(range(2), key=lambda i: costs[i])
                if costs[j] < best - 1e-3:
                    best, p = costs[j], trial[j]
                    moved += 1
                    step[k] *= 1.5
                else:
                    step[k] *= 0.5
            print('round %d cost %.3f moved %d' % (r + 1, best, moved), flush=True)
            print(' '.join(args_of(p) + fixed), flush=True)
            if moved == 0 and max(step.values()) < 0.005:
                break


if __name__ == '__main__':
    main()
