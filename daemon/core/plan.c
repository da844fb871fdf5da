/*
 * plan.c -- turn an insertion spec (direct or reciprocal, speed, stroke,
 * depth) into its sequence of segment moves.
 *
 * Owns nothing; pure functions of the spec.  Invariant: the last move of
 * every plan leaves all four segments at exactly ps_depth_mm, and in a
 * reciprocal plan no segment ever leads another by more than one stroke.
 */
#include <math.h>
#include <stddef.h>

#include "plan.h"

/* Reciprocal cycles: each advances every segment by one stroke. */
static int
plan_cycles(const struct plan_spec *ps)
{
	double	c = ceil(ps->ps_depth_mm / ps->ps_stroke_mm - 1e-9);

	return (int)c;
}

int
plan_check(const struct plan_spec *ps, const char **why)
{
	const char	*w = NULL;

	if (ps == NULL)
		w = "no plan";
	else if (ps->ps_method != PLAN_DIRECT &&
	    ps->ps_method != PLAN_RECIPROCAL)
		w = "unknown method";
	else if (!isfinite(ps->ps_speed_mm_s) || ps->ps_speed_mm_s <= 0)
		w = "speed must be > 0 mm/s";
	else if (!isfinite(ps->ps_depth_mm) || ps->ps_depth_mm <= 0)
		w = "depth must be > 0 mm";
	else if (ps->ps_method == PLAN_RECIPROCAL &&
	    (!isfinite(ps->ps_stroke_mm) || ps->ps_stroke_mm <= 0 ||
	    ps->ps_stroke_mm > ps->ps_depth_mm))
		w = "stroke must be in (0, depth] mm";
	if (why != NULL)
		*why = w;
	return w == NULL ? 0 : -1;
}

int
plan_count(const struct plan_spec *ps)
{
	if (plan_check(ps, NULL) == -1)
		return -1;
	if (ps->ps_method == PLAN_DIRECT)
		return 1;
	return PLAN_NSEG * plan_cycles(ps);
}

int
plan_move(const struct plan_spec *ps, int i, struct plan_move *out)
{
	int	n, cycle;
	double	target;

	if ((n = plan_count(ps)) == -1 || i < 0 || i >= n)
		return -1;
	out->pm_speed_mm_s = ps->ps_speed_mm_s;
	if (ps->ps_method == PLAN_DIRECT) {
		out->pm_seg = PLAN_ALL;
		out->pm_target_mm = ps->ps_depth_mm;
		return 0;
	}
	cycle = i / PLAN_NSEG + 1;
	target = cycle * ps->ps_stroke_mm;
	if (target > ps->ps_depth_mm)
		target = ps->ps_depth_mm;	/* a short last stroke */
	out->pm_seg = i % PLAN_NSEG;
	out->pm_target_mm = target;
	return 0;
}

double
plan_duration_s(const struct plan_spec *ps)
{
	struct plan_move	mv;
	double			pos[PLAN_NSEG] = { 0 }, t = 0, d;
	int			i, n, s;

	if ((n = plan_count(ps)) == -1)
		return 0;
	for (i = 0; i < n; i++) {
		(void)plan_move(ps, i, &mv);
		s = mv.pm_seg == PLAN_ALL ? 0 : mv.pm_seg;
		d = fabs(mv.pm_target_mm - pos[s]);
		t += d / mv.pm_speed_mm_s;
		if (mv.pm_seg == PLAN_ALL)
			for (s = 0; s < PLAN_NSEG; s++)
				pos[s] = mv.pm_target_mm;
		else
			pos[s] = mv.pm_target_mm;
	}
	return t;
}
