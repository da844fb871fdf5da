/*
 * timeline.c -- three FIFO queues (force, displacement, state) merged by
 * time on release.
 *
 * Owns struct timeline.  Invariants: each queue is a growable ring in
 * arrival order; release pops the head with the smallest time (force
 * before displacement before state on a tie) while it is <= upto, so what
 * comes out is in time order wherever the rig's own order was.
 */
#include <stdlib.h>
#include <string.h>

#include "timeline.h"

struct tl_force {
	probe_ForceSample	tf_s;
	int64_t			tf_rx_ns;
	int64_t			tf_sid;
};

struct tl_disp {
	probe_DisplacementField	td_f;
	int64_t			td_rx_ns;
	int64_t			td_sid;
};

/* A ring of fixed-size items. */
struct tl_ring {
	unsigned char	*r_buf;
	size_t		 r_item, r_cap, r_head, r_len;
};

struct timeline {
	struct tl_ring	tl_force;
	struct tl_ring	tl_disp;
	struct tl_ring	tl_state;
};

static void *
tl_at(const struct tl_ring *r, size_t i)
{
	return r->r_buf + ((r->r_head + i) % r->r_cap) * r->r_item;
}

static void *
tl_push(struct tl_ring *r)
{
	unsigned char	*nb;
	size_t		 ncap, i;

	if (r->r_len == r->r_cap) {
		ncap = r->r_cap ? r->r_cap * 2 : 256;
		if ((nb = malloc(ncap * r->r_item)) == NULL)
			return NULL;
		for (i = 0; i < r->r_len; i++)
			memcpy(nb + i * r->r_item, tl_at(r, i), r->r_item);
		free(r->r_buf);
		r->r_buf = nb;
		r->r_cap = ncap;
		r->r_head = 0;
	}
	r->r_len++;
	return tl_at(r, r->r_len - 1);
}

static void
tl_pop(struct tl_ring *r)
{
	r->r_head = (r->r_head + 1) % r->r_cap;
	r->r_len--;
}

int
timeline_open(struct timeline **out)
{
	struct timeline	*tl;

	if ((tl = calloc(1, sizeof(*tl))) == NULL)
		return -1;
	tl->tl_force.r_item = sizeof(struct tl_force);
	tl->tl_disp.r_item = sizeof(struct tl_disp);
	tl->tl_state.r_item = sizeof(probe_SegmentState);
	*out = tl;
	return 0;
}

void
timeline_close(struct timeline *tl)
{
	if (tl == NULL)
		return;
	free(tl->tl_force.r_buf);
	free(tl->tl_disp.r_buf);
	free(tl->tl_state.r_buf);
	free(tl);
}

int
timeline_force(struct timeline *tl, const probe_ForceSample *s, size_t n,
    int64_t rx_ns, int64_t source_id)
{
	struct tl_force	*f;
	size_t		 i;

	for (i = 0; i < n; i++) {
		if ((f = tl_push(&tl->tl_force)) == NULL)
			return -1;
		f->tf_s = s[i];
		f->tf_rx_ns = rx_ns;
		f->tf_sid = source_id;
	}
	return 0;
}

int
timeline_disp(struct timeline *tl, const probe_DisplacementField *f,
    int64_t rx_ns, int64_t source_id)
{
	struct tl_disp	*d;

	if ((d = tl_push(&tl->tl_disp)) == NULL)
		return -1;
	d->td_f = *f;
	d->td_rx_ns = rx_ns;
	d->td_sid = source_id;
	return 0;
}

int
timeline_state(struct timeline *tl, const probe_SegmentState *s)
{
	probe_SegmentState	*p;

	if ((p = tl_push(&tl->tl_state)) == NULL)
		return -1;
	*p = *s;
	return 0;
}

void
timeline_release(struct timeline *tl, int64_t upto_ns,
    const struct timeline_cb *cb, void *arg)
{
	const struct tl_force		*f;
	const struct tl_disp		*d;
	const probe_SegmentState	*s;
	int64_t				 tf, td, ts;

	for (;;) {
		f = tl->tl_force.r_len ? tl_at(&tl->tl_force, 0) : NULL;
		d = tl->tl_disp.r_len ? tl_at(&tl->tl_disp, 0) : NULL;
		s = tl->tl_state.r_len ? tl_at(&tl->tl_state, 0) : NULL;
		tf = f != NULL ? f->tf_s.t_ns : INT64_MAX;
		td = d != NULL ? d->td_f.t_ns : INT64_MAX;
		ts = s != NULL ? s->t_ns : INT64_MAX;
		if (f != NULL && tf <= upto_ns && tf <= td && tf <= ts) {
			cb->tc_force(arg, &f->tf_s, f->tf_rx_ns, f->tf_sid);
			tl_pop(&tl->tl_force);
		} else if (d != NULL && td <= upto_ns && td <= ts) {
			cb->tc_disp(arg, &d->td_f, d->td_rx_ns, d->td_sid);
			tl_pop(&tl->tl_disp);
		} else if (s != NULL && ts <= upto_ns) {
			cb->tc_state(arg, s);
			tl_pop(&tl->tl_state);
		} else
			break;
	}
	if (cb->tc_batch_end != NULL)
		cb->tc_batch_end(arg);
}

void
timeline_clear(struct timeline *tl)
{
	tl->tl_force.r_head = tl->tl_force.r_len = 0;
	tl->tl_disp.r_head = tl->tl_disp.r_len = 0;
	tl->tl_state.r_head = tl->tl_state.r_len = 0;
}

size_t
timeline_held(const struct timeline *tl)
{
	return tl->tl_force.r_len + tl->tl_disp.r_len + tl->tl_state.r_len;
}
