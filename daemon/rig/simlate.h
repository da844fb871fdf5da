/*
 * simlate.h -- a hardware-like simulator's data held back for a lag of
 * wall time before they are written, as a slow link or a bridge's own
 * buffering delivers them after the states that count them (the contract
 * allows up to 1 s, R21).
 *
 * Owns copies of what it holds; plain C, no DDS and no clock: the caller
 * says what time it is.
 */
#ifndef SIMLATE_H
#define SIMLATE_H

#include <stddef.h>
#include <stdint.h>

struct simlate;

/* Writes a message once it is due.  @retval 0 / -1 (stop emitting) */
typedef int	(*simlate_emit_fn)(void *arg, int kind, const void *msg,
		    uint32_t n);

/* @retval a queue holding messages for lag_ns (> 0), or NULL: no memory */
struct simlate	*simlate_create(int64_t lag_ns);

/*
 * Hold a copy of msg (len bytes; n: the caller's count, handed back) of
 * the caller's kind, received at now_ns, until now_ns + lag.
 * @retval 0 / -1 (no memory: the message is lost)
 */
int	simlate_put(struct simlate *sl, int64_t now_ns, int kind,
	    const void *msg, size_t len, uint32_t n);

/*
 * Emit, oldest first, every message due at now_ns (INT64_MAX: all).
 * @retval 0 / -1 (emit failed; that message stays queued)
 */
int	simlate_flush(struct simlate *sl, int64_t now_ns, simlate_emit_fn emit,
	    void *arg);

/* Messages held. */
size_t	simlate_held(const struct simlate *sl);

void	simlate_destroy(struct simlate *sl);

#endif
