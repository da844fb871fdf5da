/*
 * feed.h -- the live feed behind GET /events: a bounded ring of numbered
 * events (state changes, live force) that the main loop pushes and any
 * number of Server-Sent-Events readers follow, each from its own position,
 * resumable by id (Last-Event-ID).
 */
#ifndef FEED_H
#define FEED_H

#include <stddef.h>
#include <stdint.h>

#define FEED_TYPE_LEN	16
#define FEED_DATA_LEN	1024

struct feed_event {
	uint64_t	fe_id;			/* from 1, +1 per event */
	char		fe_type[FEED_TYPE_LEN];	/* "status", "force", "trial", ... */
	char		fe_data[FEED_DATA_LEN];	/* one JSON object, one line */
};

struct feed;

/* A ring of cap events.  @retval 0 / -1 */
int	feed_open(struct feed **out, size_t cap);
void	feed_close(struct feed *f);

/*
 * Append an event (any thread); the oldest falls off when the ring is full.
 * data longer than FEED_DATA_LEN - 1 is refused.
 * @retval the event's id, or 0 if refused
 */
uint64_t feed_push(struct feed *f, const char *type, const char *data);

/*
 * Copy the first event with id > after into *out, if there is one.
 * @retval 1 copied
 * @retval 0 none yet
 * @retval 2 events after `after` were lost (fell off the ring); *out is
 *           the oldest still held
 */
int	feed_next(struct feed *f, uint64_t after, struct feed_event *out);

/* The id of the newest event (0: none yet). */
uint64_t feed_last_id(struct feed *f);

#endif /* FEED_H */
