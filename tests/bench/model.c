/*
 * model.c -- bench the simulator library alone: one trial of each of the
 * paper's methods, driven through model.h as the simulator node drives it
 * (daemon/rig/simnode.c): a 200 ms tare at rest, the plan's moves from
 * daemon/core/plan.h, a 30 s hold, the retraction at 10 mm/s, the force read
 * in 1 kHz chunks that end at every 100 ms (where the PIV grid is read)
 * and at every move's completion.
 *
 * Prints one "key=value" line per figure for tests/bench/run-bench:
 * <method>.sim_s (simulated s), .wall_ms (best of -r runs), .periods_per_s
 * (1 ms sensor periods per wall second), .rtf (real-time factor) and
 * .digest (an FNV-1a hash of every force reading and PIV field: the same
 * digest before and after a change to model/ shows the output is
 * bit-identical).  Times come from CLOCK_MONOTONIC; nothing is asserted.
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "model.h"
#include "plan.h"

#define BM_TARE_MS	200
#define BM_HOLD_MS	30000
#define BM_RETRACT_MM_S	10.0
#define BM_PERIOD_MS	100
#define BM_SEED		UINT64_C(1)

struct bm_method {
	const char	*bm_name;
	enum plan_method bm_method;
	double		 bm_speed_mm_s;
	double		 bm_stroke_mm;
};

static const struct bm_method bm_methods[] = {
	{ "direct_1",	  PLAN_DIRECT,	   1.0, 0.0 },
	{ "reciprocal_4", PLAN_RECIPROCAL, 4.0, 5.0 },
	{ "reciprocal_1", PLAN_RECIPROCAL, 1.0, 5.0 },
};

struct bm_run {
	uint64_t	br_hash;
	int64_t		br_periods;
};

static double
bm_now_s(void)
{
	struct timespec	ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void
bm_hash(struct bm_run *br, const void *p, size_t len)
{
	const unsigned char	*c = p;
	size_t			 i;

	for (i = 0; i < len; i++) {
		br->br_hash ^= c[i];
		br->br_hash *= UINT64_C(0x100000001b3);
	}
}

/* Whole ms until the first moving segment reaches its target. */
static int64_t
bm_ms_to_completion(const struct model *m, const double target_mm[],
    const double speed_mm_s[], const int active[])
{
	double	pos, vel, rem, best = INFINITY;
	int	s;

	for (s = 0; s < MODEL_NSEG; s++) {
		if (!active[s])
			continue;
		(void)model_segment(m, s, &pos, &vel);
		rem = fabs(target_mm[s] - pos * 1e3) / speed_mm_s[s];
		if (rem < best)
			best = rem;
	}
	if (isinf(best))
		return INT64_MAX;
	best = ceil(best * 1e3 - 1e-6);
	return best < 1 ? 1 : (int64_t)best;
}

/*
 * Run until every segment is at rest (ms < 0) or for ms milliseconds, in
 * the simulator node's chunks.
 */
static int
bm_advance(struct model *m, struct bm_run *br, int64_t ms,
    const double target_mm[], const double speed_mm_s[], int active[])
{
	double	force[BM_PERIOD_MS];
	double	x[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	double	y[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	int64_t	t_ms, n, done, end_ms;
	int	s, any;

	end_ms = ms < 0 ? INT64_MAX : model_time_ns(m) / 1000000 + ms;
	for (;;) {
		t_ms = model_time_ns(m) / 1000000;
		any = 0;
		for (s = 0; s < MODEL_NSEG; s++)
			any |= active[s];
		if ((ms < 0 && !any) || t_ms >= end_ms)
			return 0;
		n = BM_PERIOD_MS - t_ms % BM_PERIOD_MS;
		if (end_ms - t_ms < n)
			n = end_ms - t_ms;
		done = bm_ms_to_completion(m, target_mm, speed_mm_s, active);
		if (done < n)
			n = done;
		if (model_run(m, (unsigned int)n, force) == -1)
			return -1;
		bm_hash(br, force, (size_t)n * sizeof(force[0]));
		br->br_periods += n;
		for (s = 0; s < MODEL_NSEG; s++)
			if (active[s] && model_segment(m, s, NULL, NULL) == 0)
				active[s] = 0;
		if (model_time_ns(m) % (BM_PERIOD_MS * 1000000) == 0) {
			model_piv(m, x, y);
			bm_hash(br, x, sizeof(x));
			bm_hash(br, y, sizeof(y));
		}
	}
}

/* One trial of method bm on sample 0 of a fresh model. */
static int
bm_trial(const struct bm_method *bm, struct bm_run *br)
{
	struct plan_spec	 ps;
	struct plan_move	 mv;
	struct model		*m;
	double			 target_mm[MODEL_NSEG] = { 0 };
	double			 speed_mm_s[MODEL_NSEG] = { 0 };
	int			 active[MODEL_NSEG] = { 0 };
	int			 i, n, s, s0, s1, rc = -1;

	memset(br, 0, sizeof(*br));
	br->br_hash = UINT64_C(0xcbf29ce484222325);
	ps.ps_method = bm->bm_method;
	ps.ps_speed_mm_s = bm->bm_speed_mm_s;
	ps.ps_stroke_mm = bm->bm_stroke_mm;
	ps.ps_depth_mm = 70;
	if ((m = model_create(NULL, BM_SEED)) == NULL)
		return -1;
	(void)model_new_sample(m, 0, NULL);
	if (bm_advance(m, br, BM_TARE_MS, target_mm, speed_mm_s, active) == -1)
		goto out;
	n = plan_count(&ps);
	for (i = 0; i < n; i++) {
		if (plan_move(&ps, i, &mv) == -1)
			goto out;
		s0 = mv.pm_seg == PLAN_ALL ? 0 : mv.pm_seg;
		s1 = mv.pm_seg == PLAN_ALL ? MODEL_NSEG - 1 : mv.pm_seg;
		for (s = s0; s <= s1; s++) {
			if (model_move(m, s, mv.pm_target_mm * 1e-3,
			    mv.pm_speed_mm_s * 1e-3) == -1)
				goto out;
			target_mm[s] = mv.pm_target_mm;
			speed_mm_s[s] = mv.pm_speed_mm_s;
			active[s] = 1;
		}
		if (bm_advance(m, br, -1, target_mm, speed_mm_s, active) == -1)
			goto out;
	}
	if (bm_advance(m, br, BM_HOLD_MS, target_mm, speed_mm_s, active) == -1)
		goto out;
	for (s = 0; s < MODEL_NSEG; s++) {
		(void)model_move(m, s, 0, BM_RETRACT_MM_S * 1e-3);
		target_mm[s] = 0;
		speed_mm_s[s] = BM_RETRACT_MM_S;
		active[s] = 1;
	}
	if (bm_advance(m, br, -1, target_mm, speed_mm_s, active) == -1)
		goto out;
	rc = 0;
out:
	model_destroy(m);
	return rc;
}

int
main(int argc, char *argv[])
{
	struct bm_run	br;
	double		t0, wall, best;
	size_t		i;
	int		r, reps = 5, ch;

	while ((ch = getopt(argc, argv, "r:")) != -1) {
		switch (ch) {
		case 'r':
			reps = atoi(optarg);
			break;
		default:
			fprintf(stderr, "usage: model [-r reps]\n");
			return 2;
		}
	}
	if (reps < 1)
		reps = 1;
	for (i = 0; i < sizeof(bm_methods) / sizeof(bm_methods[0]); i++) {
		best = INFINITY;
		for (r = 0; r < reps; r++) {
			t0 = bm_now_s();
			if (bm_trial(&bm_methods[i], &br) == -1) {
				fprintf(stderr, "model: %s: integration failed\n",
				    bm_methods[i].bm_name);
				return 1;
			}
			wall = bm_now_s() - t0;
			if (wall < best)
				best = wall;
		}
		printf("%s.sim_s=%.3f\n", bm_methods[i].bm_name,
		    (double)br.br_periods * 1e-3);
		printf("%s.wall_ms=%.2f\n", bm_methods[i].bm_name, best * 1e3);
		printf("%s.periods_per_s=%.0f\n", bm_methods[i].bm_name,
		    (double)br.br_periods / best);
		printf("%s.rtf=%.0f\n", bm_methods[i].bm_name,
		    (double)br.br_periods * 1e-3 / best);
		printf("%s.digest=\"%016" PRIx64 "\"\n", bm_methods[i].bm_name,
		    br.br_hash);
	}
	return 0;
}
