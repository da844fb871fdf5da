/*
 * probed.h -- the daemon context: configuration, handles (the rig link,
 * the store, the HTTP server, the status snapshot, the command queue) and
 * the rig's core instance, in one struct probed created in main() and
 * passed to every module.  The experiment's state is the cores' (one
 * struct core per rig, core/core.h); this struct holds none of it.
 *
 * A lab: the daemon drives pd_nrigs rigs at once, each a struct
 * probed_rig with its own DDS link, core, time line and bookkeeping
 * (daemon/README.md, "A lab of rigs").
 *
 * Threads: the main loop owns everything here except pd_status (shared with
 * HTTP under its own mutex) and pd_cmdq (the queue HTTP posts commands to).
 */
#ifndef PROBED_H
#define PROBED_H

#include <pthread.h>
#include <signal.h>
#include <stddef.h>
#include <stdint.h>

#include "core.h"
#include "grant.h"
#include "status.h"

#define PROBED_VERSION		"0.1.0"
#define PROBED_MAX_RAN		64
#define PROBED_NSRC		4	/* sources cached (loop_source()) */
#define PROBED_NPEND		8	/* samples the writer may not have committed */
#define PROBED_GRANT_NS		INT64_C(1000000000)	/* lock-step window: 1 s */
#define PROBED_STQ_MAX		4	/* rig statuses held (loop.c (1)) */
/*
 * States waiting for their data (loop.c (1)): 1 s of them at the
 * contract's 10 Hz, the longest their data may lag (R21); a rig that sends
 * more keeps the oldest and the newest.
 */
#define PROBED_PEND_MAX		16
#define PROBED_STATUS_PEND_MAX	4	/* campaign statuses kept (loop.c) */
#define PROBED_MAX_RIGS		STATUS_MAX_RIGS		/* rigs one daemon drives */

struct rig;
struct store;
struct dbfile;
struct http;
struct simnode;
struct feed;
struct timeline;

struct probed_config {
	char		pc_db[512];
	char		pc_http_addr[64];
	int		pc_http_port;
	uint64_t	pc_seed;
	double		pc_pace;		/* 0: as fast as possible */
	int		pc_sim;			/* run the simulator in-process */
	int		pc_once;
	char		pc_campaign_file[512];
	uint32_t	pc_domain;
	char		pc_rig_id[33];		/* the first rig's; "" = the first that reports */
	char		pc_rig_ids[PROBED_MAX_RIGS][33];	/* --rig-id a,b,c */
	int		pc_nrigs;		/* 1 unless a list was given */
	int		pc_discover;		/* --rig '*': every rig on the domain */
	int		pc_verbose;
	double		pc_rig_timeout_s;	/* wall time to wait for a rig */
	char		pc_token_file[512];	/* bearer token; "" = beside the db */
	double		pc_force_limit_n;	/* safety limit, tared (N) */
	double		pc_lease_s;		/* rig silence that faults a trial (wall s) */
	double		pc_min_free_mb;		/* pre-flight: free disk beside the db (MiB) */
};

/*
 * Commands posted by other threads (HTTP) to the main loop (see STYLE.md
 * (9)): a type, a fixed payload, and a reply the caller is told of with
 * probed_call_async().  The main loop validates every field on receipt.
 */
enum probed_cmd_type {
	PROBED_CMD_NONE = 0,
	PROBED_CMD_WAKE,	/* re-read the campaign queue */
	PROBED_CMD_QUIT,
	PROBED_CMD_SUBMIT,	/* queue pcmd_campaign (parsed once); reply id */
	PROBED_CMD_PAUSE,	/* campaign pcmd_id: finish the trial, then wait */
	PROBED_CMD_RESUME,	/* campaign pcmd_id: carry on */
	PROBED_CMD_STOP,	/* campaign pcmd_id: end after the current trial */
	PROBED_CMD_ABORT,	/* campaign pcmd_id: stop motion now, retract, end */
	PROBED_CMD_DELETE,	/* campaign pcmd_id, queued only: remove it */
	PROBED_CMD_ACK_SAFETY,	/* the operator acknowledges a safety stop */
	PROBED_CMD_SAMPLE,	/* pcmd_spec: {"id","recipe","cast_at","rest_h","notes"} */
	PROBED_CMD_RETRACT,	/* bring the probe to the surface */
	PROBED_CMD_STOP_ALL,	/* the lab-wide stop: every rig stops and retracts */
	PROBED_CMD_N
};

/* The main loop's answer: an HTTP status and, for errors, the envelope. */
struct probed_reply {
	int		pr_status;	/* 200, 201, 202, 404, 409, 500, 503 ... */
	char		pr_error[32];	/* "" on success; else e.g. "conflict" */
	char		pr_detail[256];
	int64_t		pr_id;		/* SUBMIT: the new campaign's id */
};

struct probed_call;		/* private to cmdq.c: a pending probed_call_async() */
struct campaign_spec;

struct probed_cmd {
	enum probed_cmd_type	 pcmd_type;
	int64_t			 pcmd_id;	/* campaign id */
	char			 pcmd_rig[33];	/* ACK_SAFETY, SAMPLE, RETRACT: which
						   rig ("": the only one) */
	char			 pcmd_actor[64];	/* who, for the audit log */
	char			 pcmd_note[256];	/* optional operator note */
	char			*pcmd_spec;	/* SAMPLE: malloc'ed; the loop frees it */
	struct campaign_spec	*pcmd_campaign;	/* SUBMIT: malloc'ed, validated; likewise */
	struct probed_call	*pcmd_call;	/* set by probed_call_async(); else NULL */
};

#define PROBED_CMDQ_LEN	64

struct probed_cmdq {
	pthread_mutex_t		cq_mtx;
	struct probed_cmd	cq_ring[PROBED_CMDQ_LEN];
	unsigned int		cq_head, cq_len;
	int			cq_closed;	/* the main loop is gone */
};

/*
 * The rig link's bookkeeping (loop.c): what the adapter needs to turn DDS
 * samples into the core's events in rig time.  No experiment state: that
 * is the core's (core/core.h).
 */
struct probed_link {
	int		 lk_rig_seen;		/* a RigStatus arrived */
	int		 lk_rig_hardware;
	uint64_t	 lk_incarnation;	/* RigStatus.incarnation */
	int64_t		 lk_complete_ns;	/* all data up to here is in */
	int64_t		 lk_granted_ns;		/* granted up to here */
	int64_t		 lk_state_max_ns;	/* the newest state's rig time */
	int64_t		 lk_granted_prev_ns;	/* the grant before (grant.c (2)) */
	struct grant_cmd lk_held[GRANT_HELD_MAX];	/* grant.c (3) */
	int		 lk_nheld;
	int64_t		 lk_hold_ns;		/* ... until the rig stands here */
	int64_t		 lk_hold_mono;		/* ... held since (mono) */
	int64_t		 lk_ngrants[2];		/* grants: drained, ahead */
	int64_t		 lk_ncmds_held;		/* commands held, since start-up */
	/* a lock-step rig's status, held until its time is released (loop.c (1)) */
	struct core_status_ev lk_stq[PROBED_STQ_MAX];
	int		 lk_nstq;
	uint64_t	 lk_force_next;		/* next force seq expected */
	uint64_t	 lk_disp_next;
	int		 lk_seq_synced;		/* the counters follow this rig */
	/* states waiting for their data, oldest first (loop.c (1)) */
	struct probed_state_wait {
		int64_t		 pd_t_ns;
		uint64_t	 pd_force, pd_disp;	/* *_seq_next */
	}		 lk_pend[PROBED_PEND_MAX];
	int		 lk_npend;
	int		 lk_lag_told;		/* a state's data overdue: said so */
	int64_t		 lk_nforce;		/* received since start-up */
	int64_t		 lk_force_lost;		/* seqs missing, since start-up */
	int64_t		 lk_last_rx_mono;	/* monotonic ns of the last force batch */
	int64_t		 lk_grant_mono;		/* monotonic ns of the last grant */
	int64_t		 lk_nudge_mono;		/* the rig seen, or last nudged (grant.c) */
	int64_t		 lk_alive_mono;		/* its liveliness last changed (grant.c (5)) */
	/* store sources of the last writers (force and displacement differ) */
	int64_t		 lk_src_id[PROBED_NSRC];
	char		 lk_src_writer[PROBED_NSRC][33];
	int		 lk_src_next;		/* the entry replaced next */
	char		 lk_known_sample[65];	/* last sample id looked up */
	int		 lk_known;		/* ... and whether the store has it */
	int64_t		 lk_feed_force_t_ns;	/* last force pushed to the feed */
	uint64_t	 lk_feed_version;	/* last status version pushed */
	int64_t		 lk_pace_mono, lk_pace_rig;	/* pace window: its start */
	int64_t		 lk_turn_mono;		/* this loop turn began (mono) */
	char		 lk_status_writer[33];	/* the writer of our rig's status */
	char		 lk_other_writer[33];	/* another writer of that rig id */
	int64_t		 lk_other_mono;		/* ... last heard (mono) */
	int64_t		 lk_stall_until;	/* a stall's grace ends (mono) */
	double		 lk_pace;		/* rig s per wall s; -1 unknown */
	/*
	 * Campaign statuses the store refused (locked): written before
	 * anything else of this rig's, and before its next load, so that a
	 * restart never finds a paused or ended campaign 'running'.
	 */
	struct core_fx	 lk_status_pend[PROBED_STATUS_PEND_MAX];
	int		 lk_nstatus_pend;
	int64_t		 lk_status_retry_mono;	/* tried again from (mono) */
	/*
	 * The store's ids of the current campaign's trials, by seq; the
	 * first lk_ntrial_committed are committed, the rest are in the
	 * loop's open transaction (loop.c (6)).
	 */
	int64_t		 lk_camp_id;
	int64_t		*lk_trial_ids;
	int		 lk_ntrial_ids;
	int		 lk_ntrial_committed;
};

struct core;
struct core_config;
struct rig_scan;
struct probed;

/*
 * One rig of the lab: its DDS link, its experiment core, the time line of
 * what it sent and the link's bookkeeping.  Owned by the main loop.
 */
struct probed_rig {
	struct probed		*pr_pd;		/* the daemon it belongs to */
	int			 pr_idx;	/* in pd_rigs[] */
	struct rig		*pr_rig;
	struct core		*pr_core;
	struct timeline		*pr_timeline;	/* the rig's data, held until complete */
	struct simnode		*pr_sim;	/* --sim: its in-process simulator */
	struct probed_link	 pr_link;
	int64_t			 pr_last_hb;	/* monotonic ns of the last heartbeat */
	int			 pr_halted;	/* its share was paused by a halt: lab_handover() */
};

/*
 * One audit row (storage/README.md, "audit"), kept in memory when the
 * database could not take it (disk full): written once it can.
 */
struct probed_audit {
	char	pa_rig[33];		/* "": no one rig (or a one-rig daemon) */
	char	pa_actor[64];
	char	pa_action[16];
	int64_t	pa_campaign_id;		/* 0: none */
	int64_t	pa_trial_id;		/* 0: none */
	char	pa_note[256];
	char	pa_result[300];
};

#define PROBED_AUDIT_BACKLOG	64

/* How probed ends (README, "Exit codes"). */
#define PROBED_EXIT_OK		0	/* done, or stopped by SIGTERM/SIGINT */
#define PROBED_EXIT_FAILED	1	/* --once: a campaign did not complete;
					   no rig; DDS or the main loop failed */
#define PROBED_EXIT_REFUSED	2	/* a bad option, or refused at start-up:
					   database in use, unusable or corrupt,
					   HTTP address in use */

struct probed {
	struct probed_config	 pd_cfg;
	/* handles */
	struct dbfile		*pd_dbfile;	/* the database file, locked */
	struct store		*pd_store;	/* the writer's while it runs: record.h */
	struct writer		*pd_writer;	/* recording thread (storage/writer.h) */
	struct store		*pd_ro_store;	/* the loop's reads of what is committed */
	/* samples handed to the writer, by the batch they went in (record.c) */
	struct probed_pend {
		char		 pp_id[65];
		int64_t		 pp_seq;
	}			 pd_pend[PROBED_NPEND];
	int			 pd_npend;
	struct http		*pd_http;
	struct status		 pd_status;
	struct feed		*pd_feed;	/* live events for GET /events */
	struct probed_cmdq	 pd_cmdq;
	volatile sig_atomic_t	*pd_stop;	/* set by the signal handler */
	/* the lab: one rig link and one core per rig */
	struct probed_rig	*pd_rigs;		/* PROBED_MAX_RIGS when discovering */
	int			 pd_nrigs;
	int			 pd_lab;	/* a lab: several rigs, or --rig '*' */
	int			 pd_lab_settle;	/* lab.c (5): due */
	int64_t			 pd_settle_mono;	/* ... not before (monotonic ns) */
	struct rig_scan		*pd_scan;	/* --rig '*': finds the rigs */
	int64_t			 pd_scan_mono;	/* monotonic ns of the last scan */
	struct core_config	*pd_core_cfg;	/* each new rig's core's */
	struct rig *_Atomic	 pd_wake;	/* the rig link HTTP wakes (cmdq.c) */
	unsigned int		 pd_wait_next;	/* loop_wait(): whose turn to nap on */
	/* the loop's own transaction (loop.c (3), record.h) */
	int			 pd_dirty;	/* the loop holds the store: uncommitted writes */
	int			 pd_store_failed; /* a write failed: stop, pause */
	char			 pd_store_errmsg[128];
	int			 pd_db_lost;	/* the file was deleted or replaced */
	/* operator actions the database could not record yet (disk full) */
	struct probed_audit	 pd_audit_last;		/* the last command's row */
	int			 pd_audit_unwritten;	/* ... and its INSERT failed */
	struct probed_audit	 pd_audit_backlog[PROBED_AUDIT_BACKLOG];
	int			 pd_naudit_backlog;
	int64_t			 pd_audit_retry_mono;	/* monotonic ns of the next try */
	int64_t			 pd_db_check_mono;	/* monotonic ns of the last check */
	/* campaigns ended in this run, for the --once report */
	int64_t			 pd_ran[PROBED_MAX_RAN];
	int			 pd_nran;
	int			 pd_queued;	/* queued campaigns, for /status */
};

/*
 * Post a command to the main loop and wake it; any thread.  Ownership of
 * cmd->pcmd_spec and cmd->pcmd_campaign passes to the loop, even on
 * failure.
 * @retval 0 posted
 * @retval -1 the queue is full
 */
int	probed_post(struct probed *pd, const struct probed_cmd *cmd);

/*
 * Post a command without waiting (any thread but the main loop's): done(arg)
 * is called once, from the main loop's thread when the command was carried
 * out and answered, or from cmdq_expire() when it was not taken within
 * timeout_ms and so was cancelled, never carried out.  Then read the
 * answer with probed_call_result(); always probed_call_release() it.
 * @param[out] out  the call
 * @retval 0 posted
 * @retval -1 queue full or out of memory (not carried out; no done())
 */
int	probed_call_async(struct probed *pd, struct probed_cmd *cmd,
	    void (*done)(void *arg), void *arg, int timeout_ms,
	    struct probed_call **out);

/*
 * The answer of an asynchronous call.
 * @retval 0 answered (*reply filled)
 * @retval 1 not yet
 * @retval -1 cancelled, not carried out (*reply: 503, saying so)
 */
int	probed_call_result(struct probed_call *call, struct probed_reply *reply);

/* Let go of an asynchronous call; a pending one is cancelled.  NULL is fine. */
void	probed_call_release(struct probed_call *call);

#endif /* PROBED_H */
