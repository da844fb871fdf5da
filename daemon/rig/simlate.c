/*
 * simlate.c -- a hardware-like simulator's data held back for a lag of
 * wall time (simlate.h): a FIFO of copies, each due lag_ns after it came.
 *
 * Owns its entries.  Messages come in time order, so the oldest is always
 * the next one due.
 */
#include <stdlib.h>
#include <string.h>

#include "simlate.h"

struct simlate_msg {
	struct simlate_msg	*sm_next;
	int64_t			 sm_due_ns;
	int			 sm_kind;
	uint32_t		 sm_n;
	unsigned char		 sm_data[];	/* the copy */
};

struct simlate {
	int64_t			 sl_lag_ns;
	struct simlate_msg	*sl_head, **sl_tail;
	size_t			 sl_held;
};

struct simlate *
simlate_create(int64_t lag_ns)
{
	struct simlate	*sl;

	if (lag_ns <= 0 || (sl = calloc(1, sizeof(*sl))) == NULL)
		return NULL;
	sl->sl_lag_ns = lag_ns;
	sl->sl_tail = &sl->sl_head;
	return sl;
}

int
simlate_put(struct simlate *sl, int64_t now_ns, int kind, const void *msg,
    size_t len, uint32_t n)
{
	struct simlate_msg	*m;

	if ((m = malloc(sizeof(*m) + len)) == NULL)
		return -1;
	m->sm_next = NULL;
	m->sm_due_ns = now_ns + sl->sl_lag_ns;
	m->sm_kind = kind;
	m->sm_n = n;
	memcpy(m->sm_data, msg, len);
	*sl->sl_tail = m;
	sl->sl_tail = &m->sm_next;
	sl->sl_held++;
	return 0;
}

int
simlate_flush(struct simlate *sl, int64_t now_ns, simlate_emit_fn emit,
    void *arg)
{
	struct simlate_msg	*m;

	while ((m = sl->sl_head) != NULL && m->sm_due_ns <= now_ns) {
		if (emit(arg, m->sm_kind, m->sm_data, m->sm_n) == -1)
			return -1;
		if ((sl->sl_head = m->sm_next) == NULL)
			sl->sl_tail = &sl->sl_head;
		sl->sl_held--;
		free(m);
	}
	return 0;
}

size_t
simlate_held(const struct simlate *sl)
{
	return sl->sl_held;
}

void
simlate_destroy(struct simlate *sl)
{
	struct simlate_msg	*m, *next;

	if (sl == NULL)
		return;
	for (m = sl->sl_head; m != NULL; m = next) {
		next = m->sm_next;
		free(m);
	}
	free(sl);
}
