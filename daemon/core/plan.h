/*
 * plan.h -- the motion plan of one insertion: the sequence of segment moves
 * that carries the probe to depth by direct or reciprocal insertion
 * (the paper, section II.F).
 *
 * Pure computation, shared by the daemon (which commands the rig move by
 * move) and by the model's calibration (which drives the model directly).
 * Units at this interface: mm and mm/s.
 */
#ifndef PLAN_H
#define PLAN_H

#include <stddef.h>

#define PLAN_NSEG	4
#define PLAN_ALL	(-1)	/* pm_seg: every segment at once */

enum plan_method {
	PLAN_DIRECT = 0,	/* all segments together at the probe speed */
	PLAN_RECIPROCAL = 1	/* one segment at a time, a stroke each */
};

struct plan_spec {
	enum plan_method ps_method;
	double		 ps_speed_mm_s;	/* probe speed (direct) or segment speed (reciprocal) */
	double		 ps_stroke_mm;	/* reciprocal stroke; ignored for direct */
	double		 ps_depth_mm;	/* insertion depth from the sample surface */
};

/*
 * One move: segment pm_seg (0..3, or PLAN_ALL) to pm_target_mm at
 * pm_speed_mm_s.  Moves run one after another; a move starts the moment
 * the previous one has completed (no pause, as in the paper).
 */
struct plan_move {
	int	pm_seg;
	double	pm_target_mm;
	double	pm_speed_mm_s;
};

/*
 * Check a spec: speed > 0, depth > 0, stroke in (0, depth] for reciprocal.
 *
 * @param[in]  ps   the spec
 * @param[out] why  a one-line reason on failure (may be NULL), static text
 * @retval 0 valid
 * @retval -1 invalid
 */
int	plan_check(const struct plan_spec *ps, const char **why);

/*
 * The number of moves of a spec's plan (1 for direct, 4 x ceil(depth /
 * stroke) for reciprocal), or -1 if the spec is invalid.
 */
int	plan_count(const struct plan_spec *ps);

/*
 * Move number i (0 .. plan_count() - 1) of a spec's plan.
 *
 * @retval 0 *out is filled
 * @retval -1 i out of range or spec invalid
 */
int	plan_move(const struct plan_spec *ps, int i, struct plan_move *out);

/*
 * Expected insertion time (s) of a spec's plan: the sum of every move's
 * distance over its speed.
 */
double	plan_duration_s(const struct plan_spec *ps);

#endif /* PLAN_H */
