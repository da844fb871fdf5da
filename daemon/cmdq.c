/*
 * cmdq.c -- the command queue of cmdq.h, probed_post() and
 * probed_call_async().
 *
 * Owns struct probed_cmdq and every struct probed_call.  A call is shared
 * by its caller and the main loop and freed by whichever lets go last, so
 * a caller that timed out never leaves the loop writing into freed memory.
 * A call moves PENDING -> TAKEN -> DONE, or PENDING -> CANCELLED (the
 * caller gave up first: the loop skips it).
 */
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cmdq.h"
#include "rig.h"

enum cmdq_call_state {
	CMDQ_PENDING = 0,
	CMDQ_TAKEN,
	CMDQ_DONE,
	CMDQ_CANCELLED
};

struct probed_call {
	pthread_mutex_t		pc_mtx;
	enum cmdq_call_state	pc_state;
	int			pc_refs;
	struct probed_reply	pc_reply;
	/* asynchronous calls: told once, when answered or cancelled */
	void		      (*pc_done)(void *arg);
	void		       *pc_arg;
	int64_t			pc_deadline_ns;	/* CLOCK_MONOTONIC */
};

static int64_t
cmdq_mono_ns(void)
{
	struct timespec	ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * INT64_C(1000000000) + ts.tv_nsec;
}

/*
 * An asynchronous caller is to be told that its call is over (answered or
 * cancelled): take the callback, under pc_mtx, to call after unlocking.
 */
struct cmdq_tell {
	void	(*ct_done)(void *);
	void	 *ct_arg;
};

static struct cmdq_tell
cmdq_tell(struct probed_call *call)
{
	struct cmdq_tell	t = { call->pc_done, call->pc_arg };

	call->pc_done = NULL;
	return t;
}

int
cmdq_init(struct probed_cmdq *q)
{
	memset(q, 0, sizeof(*q));
	return pthread_mutex_init(&q->cq_mtx, NULL) == 0 ? 0 : -1;
}

void
cmdq_destroy(struct probed_cmdq *q)
{
	cmdq_close(q);
	pthread_mutex_destroy(&q->cq_mtx);
}

void
cmdq_close(struct probed_cmdq *q)
{
	struct probed_cmd	c;
	struct probed_reply	r;

	pthread_mutex_lock(&q->cq_mtx);
	q->cq_closed = 1;
	pthread_mutex_unlock(&q->cq_mtx);
	memset(&r, 0, sizeof(r));
	r.pr_status = 503;
	snprintf(r.pr_error, sizeof(r.pr_error), "unavailable");
	snprintf(r.pr_detail, sizeof(r.pr_detail), "the daemon is stopping");
	while (cmdq_take(q, &c) == 1) {
		free(c.pcmd_spec);
		free(c.pcmd_campaign);
		cmdq_answer(&c, &r);
	}
}

static void
cmdq_release(struct probed_call *call)
{
	int	last;

	pthread_mutex_lock(&call->pc_mtx);
	last = --call->pc_refs == 0;
	pthread_mutex_unlock(&call->pc_mtx);
	if (!last)
		return;
	pthread_mutex_destroy(&call->pc_mtx);
	free(call);
}

int
cmdq_take(struct probed_cmdq *q, struct probed_cmd *out)
{
	struct probed_call	*call;
	int			 cancelled;

	for (;;) {
		pthread_mutex_lock(&q->cq_mtx);
		if (q->cq_len == 0) {
			pthread_mutex_unlock(&q->cq_mtx);
			return 0;
		}
		*out = q->cq_ring[q->cq_head];
		q->cq_head = (q->cq_head + 1) % PROBED_CMDQ_LEN;
		q->cq_len--;
		pthread_mutex_unlock(&q->cq_mtx);
		out->pcmd_actor[sizeof(out->pcmd_actor) - 1] = '\0';
		out->pcmd_note[sizeof(out->pcmd_note) - 1] = '\0';
		if ((call = out->pcmd_call) == NULL)
			return 1;
		pthread_mutex_lock(&call->pc_mtx);
		cancelled = call->pc_state == CMDQ_CANCELLED;
		if (!cancelled)
			call->pc_state = CMDQ_TAKEN;
		pthread_mutex_unlock(&call->pc_mtx);
		if (!cancelled)
			return 1;
		/* Its caller gave up before we took it: never carried out. */
		free(out->pcmd_spec);
		free(out->pcmd_campaign);
		cmdq_release(call);
	}
}

void
cmdq_answer(struct probed_cmd *c, const struct probed_reply *r)
{
	struct probed_call	*call = c->pcmd_call;
	struct cmdq_tell	 tell;

	if (call == NULL)
		return;
	pthread_mutex_lock(&call->pc_mtx);
	call->pc_reply = *r;
	call->pc_state = CMDQ_DONE;
	tell = cmdq_tell(call);
	pthread_mutex_unlock(&call->pc_mtx);
	if (tell.ct_done != NULL)
		tell.ct_done(tell.ct_arg);
	cmdq_release(call);
	c->pcmd_call = NULL;
}

int
cmdq_expire(struct probed_cmdq *q)
{
	struct probed_call	*call;
	struct cmdq_tell	 tell[PROBED_CMDQ_LEN];
	int64_t			 now = cmdq_mono_ns();
	unsigned int		 i;
	int			 n = 0, k;

	pthread_mutex_lock(&q->cq_mtx);
	for (i = 0; i < q->cq_len; i++) {
		call = q->cq_ring[(q->cq_head + i) % PROBED_CMDQ_LEN].pcmd_call;
		if (call == NULL || call->pc_done == NULL)
			continue;
		pthread_mutex_lock(&call->pc_mtx);
		if (call->pc_state == CMDQ_PENDING &&
		    now >= call->pc_deadline_ns) {
			/* Not taken in time: cancelled, never carried out. */
			call->pc_state = CMDQ_CANCELLED;
			tell[n++] = cmdq_tell(call);
		}
		pthread_mutex_unlock(&call->pc_mtx);
	}
	pthread_mutex_unlock(&q->cq_mtx);
	/*
	 * Told after unlocking; the queue still holds a reference to each
	 * call, and the callers theirs until they have been told.
	 */
	for (k = 0; k < n; k++)
		tell[k].ct_done(tell[k].ct_arg);
	return n;
}

int
probed_call_async(struct probed *pd, struct probed_cmd *cmd,
    void (*done)(void *arg), void *arg, int timeout_ms,
    struct probed_call **out)
{
	struct probed_call	*call;

	*out = NULL;
	if ((call = calloc(1, sizeof(*call))) == NULL) {
		free(cmd->pcmd_spec);
		free(cmd->pcmd_campaign);
		return -1;
	}
	pthread_mutex_init(&call->pc_mtx, NULL);
	call->pc_refs = 2;	/* the caller and the main loop */
	call->pc_done = done;
	call->pc_arg = arg;
	call->pc_deadline_ns = cmdq_mono_ns() + (int64_t)timeout_ms * 1000000;
	cmd->pcmd_call = call;
	if (probed_post(pd, cmd) == -1) {
		call->pc_refs = 1;
		cmdq_release(call);
		return -1;
	}
	*out = call;
	return 0;
}

int
probed_call_result(struct probed_call *call, struct probed_reply *reply)
{
	int	rc;

	pthread_mutex_lock(&call->pc_mtx);
	rc = call->pc_state == CMDQ_DONE ? 0 : call->pc_state ==
	    CMDQ_CANCELLED ? -1 : 1;
	if (rc == 0)
		*reply = call->pc_reply;
	pthread_mutex_unlock(&call->pc_mtx);
	if (rc == -1) {
		memset(reply, 0, sizeof(*reply));
		reply->pr_status = 503;
		snprintf(reply->pr_error, sizeof(reply->pr_error),
		    "unavailable");
		snprintf(reply->pr_detail, sizeof(reply->pr_detail), "the main "
		    "loop did not take the command in time; it was cancelled "
		    "and not carried out");
	}
	return rc;
}

void
probed_call_release(struct probed_call *call)
{
	if (call == NULL)
		return;
	pthread_mutex_lock(&call->pc_mtx);
	call->pc_done = NULL;	/* the caller is gone: tell nobody */
	if (call->pc_state == CMDQ_PENDING)
		call->pc_state = CMDQ_CANCELLED;
	pthread_mutex_unlock(&call->pc_mtx);
	cmdq_release(call);
}

int
probed_post(struct probed *pd, const struct probed_cmd *cmd)
{
	struct probed_cmdq	*q = &pd->pd_cmdq;
	int			 rc = -1;

	pthread_mutex_lock(&q->cq_mtx);
	if (q->cq_len < PROBED_CMDQ_LEN && !q->cq_closed) {
		q->cq_ring[(q->cq_head + q->cq_len) % PROBED_CMDQ_LEN] = *cmd;
		q->cq_len++;
		rc = 0;
	}
	pthread_mutex_unlock(&q->cq_mtx);
	if (rc == 0)
		rig_wake(atomic_load(&pd->pd_wake));
	else {
		free(cmd->pcmd_spec);
		free(cmd->pcmd_campaign);
	}
	return rc;
}
