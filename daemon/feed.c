/*
 * feed.c -- a mutex-protected ring of numbered events with many readers.
 *
 * Owns struct feed.  Invariant: the ring holds ids (f_next - f_len ..
 * f_next - 1), oldest at f_head; ids are never reused, so a reader's
 * position is just the last id it has seen.
 */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "feed.h"

struct feed {
	pthread_mutex_t		 f_mtx;
	struct feed_event	*f_ring;
	size_t			 f_cap, f_head, f_len;
	uint64_t		 f_next;	/* the id the next push gets */
};

int
feed_open(struct feed **out, size_t cap)
{
	struct feed	*f;

	*out = NULL;
	if (cap == 0 || (f = calloc(1, sizeof(*f))) == NULL)
		return -1;
	if ((f->f_ring = calloc(cap, sizeof(*f->f_ring))) == NULL ||
	    pthread_mutex_init(&f->f_mtx, NULL) != 0) {
		free(f->f_ring);
		free(f);
		return -1;
	}
	f->f_cap = cap;
	f->f_next = 1;
	*out = f;
	return 0;
}

void
feed_close(struct feed *f)
{
	if (f == NULL)
		return;
	pthread_mutex_destroy(&f->f_mtx);
	free(f->f_ring);
	free(f);
}

uint64_t
feed_push(struct feed *f, const char *type, const char *data)
{
	struct feed_event	*e;
	uint64_t		 id;

	if (strlen(data) >= FEED_DATA_LEN || strlen(type) >= FEED_TYPE_LEN)
		return 0;
	pthread_mutex_lock(&f->f_mtx);
	if (f->f_len == f->f_cap) {
		f->f_head = (f->f_head + 1) % f->f_cap;
		f->f_len--;
	}
	e = &f->f_ring[(f->f_head + f->f_len) % f->f_cap];
	id = e->fe_id = f->f_next++;
	snprintf(e->fe_type, sizeof(e->fe_type), "%s", type);
	snprintf(e->fe_data, sizeof(e->fe_data), "%s", data);
	f->f_len++;
	pthread_mutex_unlock(&f->f_mtx);
	return id;
}

int
feed_next(struct feed *f, uint64_t after, struct feed_event *out)
{
	uint64_t	oldest;
	int		rc = 0;

	pthread_mutex_lock(&f->f_mtx);
	if (f->f_len > 0) {
		oldest = f->f_next - f->f_len;
		if (after + 1 < oldest) {
			*out = f->f_ring[f->f_head];
			rc = 2;
		} else if (after + 1 < f->f_next) {
			*out = f->f_ring[(f->f_head + (after + 1 - oldest)) %
			    f->f_cap];
			rc = 1;
		}
	}
	pthread_mutex_unlock(&f->f_mtx);
	return rc;
}

uint64_t
feed_last_id(struct feed *f)
{
	uint64_t	id;

	pthread_mutex_lock(&f->f_mtx);
	id = f->f_next - 1;
	pthread_mutex_unlock(&f->f_mtx);
	return id;
}
