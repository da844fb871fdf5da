/*
 * timeline.h -- hold what a rig sends until rig time is complete, then
 * release it in time order: force samples, displacement fields and
 * segment states travel on three topics that DDS does not order among
 * themselves, and a trial must see them as they happened (a sample at
 * 107.1 s before the state that ends the trial at 107.2 s, never after).
 */
#ifndef TIMELINE_H
#define TIMELINE_H

#include <stddef.h>
#include <stdint.h>

#include "probe.h"

struct timeline;

/* Called in time order by timeline_release(); ties: force, displacement, state. */
struct timeline_cb {
	void	(*tc_force)(void *arg, const probe_ForceSample *s,
		    int64_t rx_ns, int64_t source_id);
	void	(*tc_disp)(void *arg, const probe_DisplacementField *f,
		    int64_t rx_ns, int64_t source_id);
	void	(*tc_state)(void *arg, const probe_SegmentState *s);
	void	(*tc_batch_end)(void *arg);	/* after each release */
};

int	timeline_open(struct timeline **out);
void	timeline_close(struct timeline *tl);

/* Hold copies of arrived data.  @retval 0 / -1 (out of memory) */
int	timeline_force(struct timeline *tl, const probe_ForceSample *s,
	    size_t n, int64_t rx_ns, int64_t source_id);
int	timeline_disp(struct timeline *tl, const probe_DisplacementField *f,
	    int64_t rx_ns, int64_t source_id);
int	timeline_state(struct timeline *tl, const probe_SegmentState *s);

/*
 * Release, in time order, everything held with a time at or before
 * upto_ns (INT64_MAX: everything).  Each queue keeps its arrival order.
 */
void	timeline_release(struct timeline *tl, int64_t upto_ns,
	    const struct timeline_cb *cb, void *arg);

/* Drop everything held (a rig restarted). */
void	timeline_clear(struct timeline *tl);

/* How many items are held (for memory accounting and tests). */
size_t	timeline_held(const struct timeline *tl);

#endif /* TIMELINE_H */
