/*
 * rig.h -- the daemon's link to a rig over DDS: send segment commands and
 * heartbeats, wait for and dispatch what the rig publishes, in the rig's
 * own partition (probed.rig.<rig_id>); and the scan that lists the rigs on
 * a domain.  The rig may be the built-in simulator or a hardware bridge;
 * this module cannot tell and does not care.  Any number of struct rig
 * (one per rig id) and struct rig_scan may live in one process: each has
 * its own participant (rig.c, (1)), nothing is shared.
 */
#ifndef RIG_H
#define RIG_H

#include <stddef.h>
#include <stdint.h>

#include <dds/dds.h>

#include "probe.h"

/* Where a sample came from, and when the daemon took it. */
struct rig_src {
	const char	*rs_rig_id;
	const char	*rs_writer;	/* the DDS writer's GUID, 32 hex digits */
	int64_t		 rs_rx_ns;	/* receive time: wall clock, ns since the epoch */
};

/* What the experiment wants to hear of; every callback may be NULL. */
struct rig_cb {
	void	(*rc_force)(void *arg, const probe_ForceSample *s, size_t n,
		    const struct rig_src *src);
	void	(*rc_disp)(void *arg, const probe_DisplacementField *f,
		    const struct rig_src *src);
	void	(*rc_state)(void *arg, const probe_SegmentState *s);
	void	(*rc_status)(void *arg, const probe_RigStatus *s,
		    const struct rig_src *src);	/* src: its writer, to tell two rigs of one id apart */
	/* The rig's writers came or went: alive is how many are alive now. */
	void	(*rc_liveliness)(void *arg, unsigned int alive);
	/*
	 * A sample from another rig id than ours reached us (refused): told
	 * once per topic and rig id, then every 1000th time.
	 */
	void	(*rc_foreign)(void *arg, const char *topic, const char *rig_id,
		    uint64_t count);
	/* A malformed sample was refused (told once per 1000). */
	void	(*rc_invalid)(void *arg, const char *topic, const char *why,
		    uint64_t count);
	/* The requested deadline of a rig topic was missed (DDS says so). */
	void	(*rc_deadline)(void *arg, const char *topic);
};

struct rig;
struct rig_scan;

/*
 * Discovery: which rigs are on a domain.  A rig is listed while a
 * probe_rig_status writer of it exists in its partition "probed.rig.<id>"
 * (DDS discovery, DCPSPublication: no sample is read, so a rig writing
 * another rig's id in its own partition lists only itself).  A rig killed
 * without a goodbye drops out when its participant's lease ends (2 s, the
 * shipped cyclonedds.xml).  In secure mode the scan is a participant with
 * the daemon's identity.  Use from one thread.
 *
 * rig_scan_open(): join domain and start discovering.
 *   @param[out] out  the scan; NULL on failure
 *   @retval 0 / -1 (err says why)
 * rig_scan_poll(): the rig ids there now, sorted (strcmp), no repeats.
 *   @param[out] ids  up to max ids, each NUL-terminated
 *   @retval the number of ids (0..max), or -1 (a DDS failure, logged)
 * rig_scan_condition(): a read condition that triggers when the writers
 *   on the domain change, to attach to the caller's waitset (the scan
 *   owns it; it goes with rig_scan_close()).
 * rig_scan_close(): leave the domain; NULL is fine.
 */
int	rig_scan_open(struct rig_scan **out, uint32_t domain, char *err,
	    size_t errlen);
int	rig_scan_poll(struct rig_scan *sc, char ids[][33], int max);
dds_entity_t rig_scan_condition(const struct rig_scan *sc);
void	rig_scan_close(struct rig_scan *sc);

/*
 * Join domain `domain` as the daemon side of the contract for one rig:
 * its readers and writers in the partition "probed.rig.<rig_id>".
 * @param[in] rig_id  the rig to command (1..32 of [A-Za-z0-9_.-]); "" to
 *     take the first the scan finds (rig_scan_poll()'s order; with one rig
 *     on the domain, that rig): until then rig_wait() waits for the scan,
 *     rig_id() is "", commands and heartbeats are not sent (0) and
 *     rig_wait_matched() fails.
 * @retval 0 / -1 (err says why: a bad id, a DDS or security failure)
 */
int	rig_open(struct rig **out, uint32_t domain, const char *rig_id,
	    char *err, size_t errlen);

/* Leave the domain.  NULL is fine. */
void	rig_close(struct rig *rg);

/* The rig id in use ("" until a rig has reported). */
const char *rig_id(const struct rig *rg);

/*
 * Wait up to timeout for the rig's data or a wake-up, then take everything
 * that is there and dispatch it, in topic order force, displacement,
 * state, status (see simnode.c (3) for why that order).
 * @retval the number of samples dispatched (0: timeout or wake-up)
 * @retval -1 DDS failure
 */
int	rig_wait(struct rig *rg, dds_duration_t timeout,
	    const struct rig_cb *cb, void *arg);

/* Wake rig_wait() from another thread (a guard condition). */
void	rig_wake(struct rig *rg);

/*
 * Command segment seg (0..3 or probe_SEG_ALL) to target_mm at speed_mm_s,
 * starting when command after_cmd_id has completed (0: at once).  Every
 * command carries cmd_id, which the experiment core gave it (ids rise in
 * a session); 0 takes the next after the last one sent.
 * @retval the command's id (> 0)
 * @retval 0 not sent (DDS failure, logged)
 */
uint64_t rig_move(struct rig *rg, uint64_t cmd_id, int seg, double target_mm,
	    double speed_mm_s, uint64_t after_cmd_id);

/* Stop every segment now.  @retval the command id, 0 on failure. */
uint64_t rig_stop_all(struct rig *rg, uint64_t cmd_id);

/* Clear a rig-side safety latch.  @retval the command id, or 0. */
uint64_t rig_ack_safety(struct rig *rg, uint64_t cmd_id);

/* Every segment back to the surface (CMD_RETRACT).  @retval the id, or 0. */
uint64_t rig_retract(struct rig *rg, uint64_t cmd_id);

/* Ask the simulator for a fresh sample.  @retval the command id, or 0. */
uint64_t rig_new_sample(struct rig *rg, uint64_t cmd_id);

/*
 * Send a heartbeat granting the rig time up to grant_until_ns (-1: free
 * running) and naming the last command sent.  @retval 0 / -1
 */
int	rig_heartbeat(struct rig *rg, int64_t grant_until_ns);

/*
 * Wait until the rig side has matched our command and heartbeat writers.
 * @retval 0 matched
 * @retval -1 timed out
 */
int	rig_wait_matched(const struct rig *rg, dds_duration_t timeout);

/*
 * This daemon start's session id: every command and heartbeat carries it,
 * and a rig that sees a new one forgets the old session's commands.
 */
uint64_t rig_session(const struct rig *rg);

/*
 * Address commands and heartbeats to this incarnation of the rig (from its
 * RigStatus): a restarted rig ignores what was meant for its predecessor.
 */
void	rig_set_incarnation(struct rig *rg, uint64_t incarnation);

/* The last command id sent. */
uint64_t rig_last_cmd_id(const struct rig *rg);

#endif /* RIG_H */
