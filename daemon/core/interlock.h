/*
 * interlock.h -- the daemon's safety interlocks and plausibility checks,
 * as pure functions: a force limit, travel limits, the reciprocal lead
 * limit, and the classification of each force sample a rig sends.  The
 * simulator node applies the same limits on the rig side, as a bridge
 * should.
 */
#ifndef INTERLOCK_H
#define INTERLOCK_H

#include <stddef.h>
#include <stdint.h>

#include "vocab.h"

#define INTERLOCK_SENSOR_MAX_N	VOCAB_SENSOR_MAX_N	/* the force sensor's range */
#define INTERLOCK_FORCE_N	VOCAB_FORCE_LIMIT_N	/* default force limit */
#define INTERLOCK_PROBE_MM	VOCAB_PROBE_MM		/* the probe's length: absolute travel */
#define INTERLOCK_MARGIN_MM	2.0	/* travel allowed beyond the campaign depth */

struct interlock {
	double	il_force_limit_n;	/* tared force above this trips */
	double	il_depth_mm;		/* the running trial's depth */
	double	il_stroke_mm;		/* reciprocal stroke; 0 for direct */
};

/*
 * May segment seg (0..3, or -1 for all) be commanded to target_mm, given
 * the segments' commanded positions cmd_mm?  No target below 0, beyond
 * depth + INTERLOCK_MARGIN_MM or INTERLOCK_PROBE_MM, and in a reciprocal
 * trial no segment may lead another by more than one stroke.
 * @param[out] why  the reason, on refusal (at least 128 bytes)
 * @retval 0 allowed
 * @retval -1 refused
 */
int	interlock_move_ok(const struct interlock *il, const double cmd_mm[4],
	    int seg, double target_mm, char *why, size_t whylen);

/* What a force sample is, against the stream's last one. */
enum interlock_sample {
	INTERLOCK_S_OK = 0,
	INTERLOCK_S_NAN,	/* NaN or infinite force: not recorded */
	INTERLOCK_S_DUPLICATE,	/* seq seen already: not recorded */
	INTERLOCK_S_GAP,	/* seq skipped some: recorded, gap noted */
	INTERLOCK_S_BACKWARDS,	/* time not after the last sample's: recorded, noted */
	INTERLOCK_S_N
};

extern const char *const interlock_sample_names[INTERLOCK_S_N];

/*
 * Classify a sample.
 * @param[in] first     1 if no sample of the stream came before
 * @param[in] last_seq  the last recorded seq
 * @param[in] last_t_ns the last recorded time
 */
enum interlock_sample interlock_classify(int first, uint64_t last_seq,
	    int64_t last_t_ns, uint64_t seq, int64_t t_ns, double force_n);

/* Does a tared force trip the limit?  NaN never trips (it is refused). */
int	interlock_over_force(const struct interlock *il, double tared_n);

#endif /* INTERLOCK_H */
