/*
 * probed.h -- the daemon context: configuration, the rig link, the store,
 * the HTTP server, the status snapshot and the experiment's state, in one
 * struct probed created in main() and passed to every module.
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

#include "campaign.h"
#include "status.h"
#include "trial.h"

#define PROBED_VERSION		"0.1.0"
#define PROBED_MAX_RAN		64
#define PROBED_GRANT_NS		INT64_C(1000000000)	/* lock-step window: 1 s */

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
	char		pc_rig_id[33];
	int		pc_verbose;
	double		pc_rig_timeout_s;	/* wall time to wait for a rig */
	char		pc_token_file[512];	/* bearer token; "" = beside the db */
	double		pc_force_limit_n;	/* safety limit, tared (N) */
	double		pc_lease_s;		/* rig silence that faults a trial (wall s) */
	double		pc_min_free_mb;		/* pre-flight: free disk beside the db (MiB) */
};

/*
 * Commands posted by other threads (HTTP) to the main loop (see STYLE.md
 * (9)): a type, a fixed payload, and a reply the caller may wait for with
 * probed_call().  The main loop validates every field on receipt.
 */
enum probed_cmd_type {
	PROBED_CMD_NONE = 0,
	PROBED_CMD_WAKE,	/* re-read the campaign queue */
	PROBED_CMD_QUIT,
	PROBED_CMD_SUBMIT,	/* queue pcmd_spec (normalised JSON); reply id */
	PROBED_CMD_PAUSE,	/* campaign pcmd_id: finish the trial, then wait */
	PROBED_CMD_RESUME,	/* campaign pcmd_id: carry on */
	PROBED_CMD_STOP,	/* campaign pcmd_id: end after the current trial */
	PROBED_CMD_ABORT,	/* campaign pcmd_id: stop motion now, retract, end */
	PROBED_CMD_DELETE,	/* campaign pcmd_id, queued only: remove it */
	PROBED_CMD_ACK_SAFETY,	/* the operator acknowledges a safety stop */
	PROBED_CMD_SAMPLE,	/* pcmd_spec: {"id","recipe","cast_at","rest_h","notes"} */
	PROBED_CMD_N
};

/* The main loop's answer: an HTTP status and, for errors, the envelope. */
struct probed_reply {
	int		pr_status;	/* 200, 201, 202, 404, 409, 500, 503 ... */
	char		pr_error[32];	/* "" on success; else e.g. "conflict" */
	char		pr_detail[256];
	int64_t		pr_id;		/* SUBMIT: the new campaign's id */
};

struct probed_call;		/* private to loop.c: a pending probed_call() */

struct probed_cmd {
	enum probed_cmd_type	 pcmd_type;
	int64_t			 pcmd_id;	/* campaign id */
	char			 pcmd_actor[64];	/* who, for the audit log */
	char			 pcmd_note[256];	/* optional operator note */
	char			*pcmd_spec;	/* SUBMIT: malloc'ed; the loop frees it */
	struct probed_call	*pcmd_call;	/* set by probed_call(); NULL otherwise */
};

#define PROBED_CMDQ_LEN	64

struct probed_cmdq {
	pthread_mutex_t		cq_mtx;
	struct probed_cmd	cq_ring[PROBED_CMDQ_LEN];
	unsigned int		cq_head, cq_len;
};

/*
 * One audit row (storage/README.md, "audit"), kept in memory when the
 * database could not take it (disk full): written once it can.
 */
struct probed_audit {
	char	pa_actor[64];
	char	pa_action[16];
	int64_t	pa_campaign_id;		/* 0: none */
	int64_t	pa_trial_id;		/* 0: none */
	char	pa_note[256];
	char	pa_result[300];
};

#define PROBED_AUDIT_BACKLOG	64

/* The campaign being run. */
struct probed_campaign {
	int64_t			pca_id;		/* 0: none */
	struct campaign_spec	pca_spec;
	int			pca_total;	/* trials it needs: methods x repeats */
	int			pca_done;	/* completed trials */
	int			pca_retries;	/* replacement trials scheduled */
	int			pca_done_of[CAMPAIGN_MAX_METHODS]; /* completed, per method */
	int			pca_pause_req;	/* pause after the current trial */
	int			pca_paused;
	int			pca_stop_req;	/* end "stopped" after the current trial */
	int			pca_abort_req;	/* end "aborted" once the trial retracted */
	char			pca_reason[160];
};

/* How probed ends (README, "Exit codes"). */
#define PROBED_EXIT_OK		0	/* done, or stopped by SIGTERM/SIGINT */
#define PROBED_EXIT_FAILED	1	/* --once: a campaign did not complete;
					   no rig; DDS or the main loop failed */
#define PROBED_EXIT_REFUSED	2	/* a bad option, or refused at start-up:
					   database in use, unusable or corrupt,
					   HTTP address in use */

struct probed {
	struct probed_config	 pd_cfg;
	struct dbfile		*pd_dbfile;	/* the database file, locked */
	struct rig		*pd_rig;
	struct store		*pd_store;
	struct http		*pd_http;
	struct simnode		*pd_sim;
	struct status		 pd_status;
	struct feed		*pd_feed;	/* live events for GET /events */
	struct timeline		*pd_timeline;	/* the rig's data, held until complete */
	struct probed_cmdq	 pd_cmdq;
	volatile sig_atomic_t	*pd_stop;	/* set by the signal handler */

	/* rig time, see rig.h and simnode.c (1) */
	int			 pd_rig_seen;		/* a RigStatus arrived */
	int			 pd_rig_hardware;
	uint64_t		 pd_rig_incarnation;	/* RigStatus.incarnation */
	int64_t			 pd_complete_ns;	/* all data up to here is in */
	int64_t			 pd_granted_ns;		/* granted up to here */
	uint64_t		 pd_force_next;		/* next force seq expected */
	uint64_t		 pd_disp_next;
	int			 pd_seq_synced;		/* the counters follow this rig */
	int64_t			 pd_state_t_ns;		/* last state's time */
	double			 pd_pos_mm[4];		/* last state's positions */
	int64_t			 pd_last_force_t_ns;
	double			 pd_last_force_n;	/* raw */
	int64_t			 pd_nforce;
	int64_t			 pd_force_lost;		/* seqs missing, since start-up */
	char			 pd_sample_id[65];	/* the rig's current sample */
	int			 pd_sample_loaded;
	uint64_t		 pd_status_cmd_id;	/* RigStatus.last_cmd_id */
	int			 pd_dirty;		/* uncommitted writes */
	int64_t			 pd_tx_wall;		/* wall ns the open transaction began */
	int			 pd_store_failed;	/* a write failed: stop, pause */
	int			 pd_db_lost;		/* the file was deleted or replaced */
	struct probed_audit	 pd_audit_last;		/* the last command's audit row */
	int			 pd_audit_unwritten;	/* ... and its INSERT failed */
	struct probed_audit	 pd_audit_backlog[PROBED_AUDIT_BACKLOG];
	int			 pd_naudit_backlog;	/* rows waiting for the database */
	int64_t			 pd_audit_retry_wall;	/* wall ns of the next try */
	int64_t			 pd_db_check_wall;	/* wall ns of the last dbfile_check() */
	char			 pd_store_errmsg[128];	/* SQLite's words for it */
	int			 pd_safety_latched;	/* an over-force stop, until acknowledged */
	char			 pd_safety_reason[160];
	unsigned int		 pd_rig_alive;		/* live writers of the rig's state */
	int64_t			 pd_last_rx_wall;	/* wall ns of the last force sample */
	int64_t			 pd_grant_wall;		/* wall ns of the last time grant */
	int64_t			 pd_src_id;		/* store source of pd_src_writer */
	char			 pd_src_writer[33];
	int64_t			 pd_trial_wall;		/* wall ns the trial began expecting data */
	char			 pd_error[300];		/* the last fault the daemon could not fix */
	char			 pd_pending_sample[65];	/* operator-confirmed, not yet used */
	char			 pd_pending_props[1024];

	struct probed_campaign	 pd_camp;
	struct trial		 pd_trial;
	int			 pd_queue_empty;	/* no unfinished campaign */
	int			 pd_failed;		/* a campaign did not complete */
	int64_t			 pd_ran[PROBED_MAX_RAN];	/* campaigns ended this run */
	int			 pd_nran;
	int64_t			 pd_feed_force_t_ns;	/* last force pushed to the feed */
	uint64_t		 pd_feed_version;	/* last status version pushed */
	int64_t			 pd_pend_t_ns;		/* a state waiting for its data */
	uint64_t		 pd_pend_force, pd_pend_disp;
};

/*
 * Post a command to the main loop and wake it; any thread.  Ownership of
 * cmd->pcmd_spec passes to the loop, even on failure.
 * @retval 0 posted
 * @retval -1 the queue is full
 */
int	probed_post(struct probed *pd, const struct probed_cmd *cmd);

/*
 * Post a command and wait for the main loop's reply (any thread but the
 * main loop's).
 * @param[in,out] cmd    its pcmd_call is set here
 * @param[out]    reply  filled in from the main loop's answer
 * @param[in]     timeout_ms  how long to wait
 * @retval 0 replied
 * @retval -1 queue full or no reply in time (reply->pr_status 503)
 */
int	probed_call(struct probed *pd, struct probed_cmd *cmd,
	    struct probed_reply *reply, int timeout_ms);

#endif /* PROBED_H */
