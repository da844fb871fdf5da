/*
 * interlock.c -- decide whether a move may be sent and what a force sample
 * is.  Pure functions of their arguments; the trial state machine acts on
 * the answers (trial.c).
 */
#include <math.h>
#include <stdio.h>

#include "interlock.h"

const char *const interlock_sample_names[INTERLOCK_S_N] = {
	"ok", "nan_force", "seq_duplicate", "seq_gap", "time_backwards"
};

int
interlock_move_ok(const struct interlock *il, const double cmd_mm[4], int seg,
    double target_mm, char *why, size_t whylen)
{
	double	pos[4], lo, hi, limit;
	int	s;

	limit = fmin(il->il_depth_mm + INTERLOCK_MARGIN_MM, INTERLOCK_PROBE_MM);
	if (!isfinite(target_mm) || target_mm < 0 || target_mm > limit) {
		snprintf(why, whylen, "travel limit: %.3f mm outside [0, %.1f] "
		    "mm", target_mm, limit);
		return -1;
	}
	if (seg < -1 || seg > 3) {
		snprintf(why, whylen, "no segment %d", seg);
		return -1;
	}
	for (s = 0; s < 4; s++) {
		pos[s] = seg == -1 || seg == s ? target_mm : cmd_mm[s];
		if (!isfinite(pos[s])) {
			snprintf(why, whylen, "segment %d's position is not "
			    "known (%g mm)", s, pos[s]);
			return -1;
		}
	}
	if (il->il_stroke_mm > 0) {
		lo = hi = pos[0];
		for (s = 1; s < 4; s++) {
			lo = fmin(lo, pos[s]);
			hi = fmax(hi, pos[s]);
		}
		if (hi - lo > il->il_stroke_mm + 1e-6) {
			snprintf(why, whylen, "lead limit: segment %d would "
			    "lead by %.3f mm, more than the %.3f mm stroke",
			    seg, hi - lo, il->il_stroke_mm);
			return -1;
		}
	}
	return 0;
}

enum interlock_sample
interlock_classify(int first, uint64_t last_seq, int64_t last_t_ns,
    uint64_t seq, int64_t t_ns, double force_n)
{
	if (!isfinite(force_n))
		return INTERLOCK_S_NAN;
	if (first)
		return INTERLOCK_S_OK;
	if (seq <= last_seq)
		return INTERLOCK_S_DUPLICATE;
	if (t_ns <= last_t_ns)
		return INTERLOCK_S_BACKWARDS;
	if (seq != last_seq + 1)
		return INTERLOCK_S_GAP;
	return INTERLOCK_S_OK;
}

int
interlock_over_force(const struct interlock *il, double tared_n)
{
	return isfinite(tared_n) && tared_n > il->il_force_limit_n;
}
