/*
 * cmdq.h -- the command queue between HTTP threads and the main loop:
 * bounded, and exactly once or not at all.  A call that waits for its
 * answer (probed_call_async(), probed.h) and is not taken by its deadline
 * is cancelled (cmdq_expire()), and its caller told so; once taken, a
 * command is carried out and answered, and the caller is told then.
 * Deadlines are on CLOCK_MONOTONIC.
 */
#ifndef CMDQ_H
#define CMDQ_H

#include "probed.h"

/* Set up q.  @retval 0 / -1 */
int	cmdq_init(struct probed_cmdq *q);
void	cmdq_destroy(struct probed_cmdq *q);

/*
 * The main loop has ended: answer every command still queued with 503
 * ("the daemon is stopping"), and refuse new ones.
 */
void	cmdq_close(struct probed_cmdq *q);

/*
 * Take the oldest command that was not cancelled (the main loop).
 * @param[out] out  the command; its pcmd_spec is now the taker's
 * @retval 1 taken, 0 the queue is empty
 */
int	cmdq_take(struct probed_cmdq *q, struct probed_cmd *out);

/* Answer a taken command (wakes its caller, if any) and release it. */
void	cmdq_answer(struct probed_cmd *c, const struct probed_reply *r);

/*
 * Cancel the asynchronous calls whose deadline passed before the main loop
 * took them (their callers are told).  Called periodically by a thread
 * that is not the main loop's (the HTTP server's timer).
 * @retval how many were cancelled
 */
int	cmdq_expire(struct probed_cmdq *q);

#endif /* CMDQ_H */
