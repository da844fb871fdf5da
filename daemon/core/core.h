/*
 * core.h -- the experiment core of one rig: the campaign lifecycle, the
 * trial state machine, the pre-flight check, the interlocks and the safety
 * latch, as a pure state machine.  Typed events go in (what the rig sent,
 * in rig time; ticks; operator commands as fixed-size structs); typed
 * effects come out (move, stop all, new sample, record rows and events,
 * set a status, commit now) and a result for each command.
 *
 * The core does no I/O and reads no clock: every time it knows came in an
 * event.  The main loop (loop.c) is its adapter: it feeds events in and
 * carries the effects out to the rig link and the store, in order, after
 * each call.  One struct core per rig; it owns no globals.
 *
 *  events                                   effects (core_fx)
 *  core_on_status/state/force/disp  --+   +--> MOVE, STOP_ALL, NEW_SAMPLE,
 *  core_on_tick (rig time, monotonic) -+-> +     ACK_SAFETY           -> rig
 *  core_on_liveliness/deadline/...  --+   +--> TRIAL_*, EVENT, ROWS,
 *  core_on_campaign (loaded)         --+   |     CAMPAIGN_STATUS, LATCH -> store
 *  core_command (operator)           --+   +--> LOAD_CAMPAIGN, COMMIT   -> loop
 *                                          +--> LOG                     -> log
 *
 * Trials are named in effects by (campaign id, seq): the store's trial ids
 * are the adapter's business (see core_fx.fx_seq).
 */
#ifndef CORE_H
#define CORE_H

#include <stddef.h>
#include <stdint.h>

#include "campaign.h"
#include "interlock.h"
#include "plan.h"
#include "sha256.h"
#include "vocab.h"

#define CORE_NSEG		4
#define CORE_NGRID		30		/* PIV grid: 5 axial x 6 rows */
#define CORE_TARE_NS		INT64_C(200000000)	/* baseline before contact */
#define CORE_RETRACT_MM_S	10.0		/* retraction speed */
/* CMD_RETRACT from the deepest travel (130 mm at 10 mm/s), and a margin */
#define CORE_RETRACT_BUDGET_NS	INT64_C(20000000000)
#define CORE_RETRACT_NSTAT	2	/* statuses without the retract: again */
#define CORE_RETRACT_RESENDS	3
#define CORE_MAX_GAPS		16		/* gap ranges listed */
#define CORE_ROWS		1024		/* force rows buffered */
#define CORE_TARE_MAX_N		1.0		/* a plausible baseline at rest */
#define CORE_AT_TARGET_MM	0.05		/* a move reached its target */
#define CORE_NAN_RUN		10		/* non-finite readings in a row: blind */
#define CORE_DUP_RUN		100		/* duplicates in a row: the counter went back */
#define CORE_STATE_NS		INT64_C(100000000)	/* states recorded at 10 Hz */
#define CORE_PREFLIGHT_RETRY_NS	INT64_C(1000000000)	/* monotonic */
#define CORE_LOAD_RETRY_NS	INT64_C(1000000000)	/* monotonic: a failed load again */
#define CORE_BACK_FAULT_NS	INT64_C(1000000000)	/* a state this far back faults the trial */
#define CORE_FORCE_WAIT_NS	INT64_C(10000000000)	/* monotonic: a confirmed sample waits for force */
/*
 * A trial's last data from a hardware rig: a batch written up to 1 s after
 * its first sample (R17), arriving up to 1 s after that (R21).
 */
#define CORE_END_WAIT_NS	INT64_C(2000000000)	/* rig time */
#define CORE_MAX_TRIALS		(CAMPAIGN_REPEATS_MAX * CAMPAIGN_MAX_METHODS * 2)

#define CORE_END_FORCE		0x01	/* tr_end_need: a force sample after the end */
#define CORE_END_DISP		0x02	/* ... a displacement field after it */

/* What a trial's data showed: stored in trials.flags. */
#define CORE_F_NAN		0x01	/* NaN or infinite force refused */
#define CORE_F_DUPLICATE	0x02	/* a seq came twice */
#define CORE_F_GAP		0x04	/* seq numbers missing */
#define CORE_F_BACKWARDS	0x08	/* rig time went backwards */
#define CORE_F_INCOMPLETE	0x10	/* fewer samples than the time span holds */

/* --- the trial state machine (core_trial.c) ---------------------------------
 *
 *      START            SAMPLE_READY          TARE_DONE
 *  IDLE -----> LOADING -------------> TARE -----------> INSERT
 *               |  ^ SAMPLE_USED      |  ^                | MOVE_DONE (stay,
 *               +--+ (ask again)      |  | PREFLIGHT_OK   |  queue next move)
 *                       PREFLIGHT_FAIL|  | (tare again)   | INSERT_DONE
 *                                     v  |                v
 *                                   PREFLIGHT           HOLD
 *                     RETRACT_DONE                         | HOLD_DONE
 *  DONE <------------------------- RETRACT <--------------+
 *
 *  ABORT in LOADING or PREFLIGHT: stop all, end "aborted" (nothing moved).
 *  ABORT in TARE..HOLD: stop all, retract, end "aborted".
 *  SAFETY (over-force) in TARE..HOLD: stop all, retract, "aborted_safety".
 *  ABORT or SAFETY in RETRACT: the retraction goes on (a safety stop is
 *  latched); nothing ever stops a probe on its way out.
 *  FAULT in any active state: stop all, end "faulted".
 *  Any other (state, event) pair is unexpected: logged, and a FAULT.
 */
enum core_trial_state {
	CORE_T_IDLE = 0,
	CORE_T_LOADING,		/* waiting for a fresh sample */
	CORE_T_TARE,		/* measuring the baseline, probe at rest */
	CORE_T_PREFLIGHT,	/* the pre-flight check failed: waiting */
	CORE_T_INSERT,
	CORE_T_HOLD,
	CORE_T_RETRACT,
	CORE_T_DONE,
	CORE_T_N
};

enum core_trial_event {
	CORE_TE_START = 0,
	CORE_TE_SAMPLE_READY,
	CORE_TE_SAMPLE_USED,
	CORE_TE_TARE_DONE,
	CORE_TE_PREFLIGHT_FAIL,
	CORE_TE_PREFLIGHT_OK,
	CORE_TE_MOVE_DONE,
	CORE_TE_INSERT_DONE,
	CORE_TE_HOLD_DONE,
	CORE_TE_RETRACT_DONE,
	CORE_TE_ABORT,
	CORE_TE_FAULT,
	CORE_TE_SAFETY,
	CORE_TE_N
};

/* --- the campaign lifecycle (core_campaign.c) -------------------------------
 *
 *          LOAD_RUNNING            PAUSE (trial running)
 *   NONE --------------> RUNNING --------------------> PAUSING
 *    |  LOAD_PAUSED        ^  |  HALT (fault, safety)    | IDLE (trial over)
 *    +-------------> PAUSED<--+--------------------------+
 *                      |  ^ PAUSE (no trial)
 *                      +--+ RESUME -> RUNNING
 *   RUNNING/PAUSING/PAUSED --STOP--> STOPPING --IDLE--> NONE ("stopped")
 *   RUNNING/PAUSING/PAUSED/STOPPING --ABORT--> ABORTING --IDLE--> NONE
 *   RUNNING --IDLE--> start the next trial, or NONE ("completed"/"failed")
 */
enum core_camp_state {
	CORE_C_NONE = 0,
	CORE_C_RUNNING,
	CORE_C_PAUSING,		/* pause after the current trial */
	CORE_C_PAUSED,
	CORE_C_STOPPING,	/* end "stopped" after the current trial */
	CORE_C_ABORTING,	/* end "aborted" once the trial retracted */
	CORE_C_N
};

enum core_camp_event {
	CORE_CE_LOAD_RUNNING = 0,
	CORE_CE_LOAD_PAUSED,
	CORE_CE_PAUSE,
	CORE_CE_RESUME,
	CORE_CE_STOP,
	CORE_CE_ABORT,
	CORE_CE_HALT,		/* a fault, safety stop or store failure */
	CORE_CE_IDLE,		/* no trial is running: decide what is next */
	CORE_CE_N
};

extern const char *const core_trial_state_names[CORE_T_N];
extern const char *const core_trial_event_names[CORE_TE_N];
extern const char *const core_camp_state_names[CORE_C_N];
extern const char *const core_camp_event_names[CORE_CE_N];

/* --- effects ----------------------------------------------------------- */

enum core_fx_kind {
	/* to the rig: every command carries the id the core gave it */
	CORE_FX_MOVE = 0,	/* fx_seg to fx_mm at fx_speed after fx_after */
	CORE_FX_STOP_ALL,
	CORE_FX_NEW_SAMPLE,
	CORE_FX_ACK_SAFETY,
	CORE_FX_RETRACT,	/* every segment to the surface (CMD_RETRACT) */
	/* to the store */
	CORE_FX_TRIAL_INSERT,	/* schedule trial fx_seq: fx_trial */
	CORE_FX_TRIAL_START,	/* fx_seq starts on sample fx_text at fx_t_ns */
	CORE_FX_TRIAL_TARE,	/* fx_seq's baseline fx_value (N) */
	CORE_FX_TRIAL_PHASE,	/* fx_seq enters phase fx_text at fx_t_ns */
	CORE_FX_TRIAL_FINISH,	/* fx_seq ends fx_text (status), fx_reason, fx_result */
	CORE_FX_TRIAL_FAIL_RUNNING, /* trials left 'running' end fx_text, fx_reason */
	CORE_FX_EVENT,		/* event fx_text (kind) fx_reason (detail) at fx_t_ns */
	CORE_FX_SAMPLE_INSERT,	/* sample fx_text, origin fx_origin, fx_reason (props) */
	CORE_FX_FORCE_ROWS,	/* fx_nrows rows from fx_rows, of source fx_src */
	CORE_FX_DISP_ROW,	/* fx_disp */
	CORE_FX_STATE_ROW,	/* fx_t_ns, fx_pos, fx_vel */
	CORE_FX_CAMPAIGN_STATUS, /* campaign fx_campaign is fx_text, fx_reason */
	CORE_FX_CAMPAIGN_END,	/* the campaign ended fx_text (after its status) */
	CORE_FX_LATCH_SET,	/* a safety stop: fx_reason, trial fx_seq */
	CORE_FX_LATCH_ACK,	/* acknowledged by fx_text */
	/* to the loop */
	CORE_FX_LOAD_CAMPAIGN,	/* no campaign: load the next (core_on_campaign);
				   fx_campaign: the one let go after a refused
				   write, to be read again (else 0) */
	CORE_FX_COMMIT,		/* commit now (a change of state) */
	CORE_FX_LOG,		/* fx_level: 0 info, 1 warning, 2 debug; fx_reason */
	CORE_FX_N
};

/* A force row as recorded (raw N, rig and receive time). */
struct core_force_row {
	uint64_t	fr_seq;
	int64_t		fr_t_ns;
	double		fr_force_n;
	int64_t		fr_rx_ns;
};

/* A displacement field as it arrived (mm, [axial][row] row-major). */
struct core_disp {
	uint64_t	cd_seq;
	int64_t		cd_t_ns;
	double		cd_x_mm[CORE_NGRID];
	double		cd_y_mm[CORE_NGRID];
	int64_t		cd_rx_ns;
	int64_t		cd_src;
};

/* A trial as scheduled. */
struct core_trial_row {
	int	ctr_seq;		/* position in the campaign, from 0 */
	int	ctr_method_idx;
	enum vocab_trial_status ctr_status;
};

/* What a finished trial's analysis and verdict say (see storage/README.md). */
struct core_trial_result {
	int64_t	cr_n_force;
	int64_t	cr_n_disp;
	double	cr_peak_force_n;
	double	cr_work_mj;
	double	cr_x53_peak_mm;
	double	cr_x53_relax_mm;
	double	cr_x53_plateau_mm;
	int64_t	cr_cut_start_ns;	/* -1: not detected */
	int64_t	cr_relax_start_ns;
	int64_t	cr_expected;
	int	cr_complete;
	char	cr_gaps[512];
	char	cr_sha256[65];
	char	cr_flags[160];
};

struct core_fx {
	enum core_fx_kind	 fx_kind;
	int64_t			 fx_campaign;	/* 0: none */
	int			 fx_seq;	/* trial seq in fx_campaign; -1: none */
	uint64_t		 fx_cmd_id;	/* rig commands */
	int			 fx_seg;	/* 0..3, or PLAN_ALL */
	double			 fx_mm, fx_speed;
	uint64_t		 fx_after;
	int64_t			 fx_t_ns;	/* rig time; -1: none */
	double			 fx_value;
	int			 fx_level;
	char			 fx_text[72];
	char			 fx_origin[16];
	char			 fx_reason[1024];
	struct plan_spec	 fx_plan;	/* TRIAL_INSERT */
	double			 fx_hold_s;
	int			 fx_method_idx;
	const struct core_trial_result *fx_result;	/* TRIAL_FINISH */
	const struct core_force_row *fx_rows;		/* FORCE_ROWS */
	size_t			 fx_nrows;
	int64_t			 fx_src;
	const struct core_disp	*fx_disp;		/* DISP_ROW */
	double			 fx_pos[CORE_NSEG], fx_vel[CORE_NSEG];
	size_t			 fx_at;		/* index of fx_rows/fx_disp/fx_result in its arena */
};

/* --- events ------------------------------------------------------------ */

/* What a rig says it can run (mm, mm/s; 0: not stated). */
struct core_limits {
	double		cl_travel_mm;
	double		cl_lead_mm;
	double		cl_speed_mm_s;
};

/* RigStatus, as the adapter saw it. */
struct core_status_ev {
	int64_t		se_t_ns;
	int		se_hardware;
	int		se_ours;		/* of this daemon's session */
	int		se_sample_loaded;
	char		se_sample_id[65];
	int		se_sample_known;	/* the store has this sample id */
	uint64_t	se_last_cmd_id;
	int		se_safety_latched;
	char		se_fault[256];
	struct core_limits se_limits;		/* what it says it can run */
};

/* SegmentState. */
struct core_state_ev {
	int64_t		te_t_ns;
	double		te_pos_mm[CORE_NSEG];
	double		te_vel_mm_s[CORE_NSEG];
	uint64_t	te_completed[CORE_NSEG];	/* zero: not our session */
};

/* Time: rig time complete up to here, and the loop's monotonic clock. */
struct core_tick {
	int64_t		tk_complete_ns;		/* rig time: all data up to it is in */
	int64_t		tk_mono_ns;		/* CLOCK_MONOTONIC, ns */
	double		tk_free_mb;		/* free disk beside the database; <0 unknown */
	int64_t		tk_last_rx_mono_ns;	/* last force sample arrived (mono) */
	int64_t		tk_grant_mono_ns;	/* last time grant sent (mono) */
	int		tk_stalled;		/* the daemon itself just stalled */
};

/* A campaign the adapter loaded from the store. */
struct core_campaign_ev {
	int64_t			 ce_id;
	struct campaign_spec	 ce_spec;
	enum vocab_campaign_status ce_status;	/* queued, running, paused */
	int			 ce_interrupted;	/* trials marked interrupted */
	const struct core_trial_row *ce_trials;	/* as stored */
	int			 ce_ntrials;
};

/* --- commands ------------------------------------------------------------ */

enum core_cmd_kind {
	CORE_CMD_PAUSE = 0,
	CORE_CMD_RESUME,
	CORE_CMD_STOP,
	CORE_CMD_ABORT,
	CORE_CMD_ACK_SAFETY,
	CORE_CMD_SAMPLE,	/* an operator-confirmed sample */
	CORE_CMD_RETRACT,	/* bring the probe out (no trial in motion) */
	CORE_CMD_N
};

struct core_cmd {
	enum core_cmd_kind	cc_kind;
	int64_t			cc_campaign;	/* PAUSE..ABORT: the running one */
	char			cc_actor[64];
	char			cc_sample_id[65];	/* SAMPLE */
	char			cc_sample_props[1024];	/* SAMPLE: its document */
	int			cc_sample_known;	/* SAMPLE: the store has it */
	int			cc_store_error;		/* RESUME: a write failed before */
};

enum core_result {
	CORE_R_DONE = 0,	/* done now */
	CORE_R_ACCEPTED,	/* under way (after the current trial, or retracting) */
	CORE_R_CONFLICT,	/* not in this state */
	CORE_R_NOT_RUNNING,	/* not the campaign this core runs */
	CORE_R_SAFETY_LATCHED,	/* acknowledge the safety stop first */
	CORE_R_RIG_UNAVAILABLE,
	CORE_R_SAMPLE_USED,	/* a sample is never used twice */
	CORE_R_N
};

extern const char *const core_result_names[CORE_R_N];

/* --- the core's state (read-only outside core/) ------------------------- */

struct core_series {
	int64_t	*cs_t_ns;
	double	*cs_v;
	size_t	 cs_n, cs_cap;
};

struct core_trial {
	enum core_trial_state	 tr_state;
	int			 tr_seq;
	int			 tr_method_idx;
	struct plan_spec	 tr_plan;
	double			 tr_hold_s;
	int			 tr_nmoves;
	int			 tr_sent;	/* moves sent */
	int			 tr_done;	/* moves completed */
	uint64_t		*tr_cmd;	/* cmd id of each move */
	uint64_t		 tr_sample_cmd;
	uint64_t		 tr_retract_cmd;
	char			 tr_sample_id[65];
	char			 tr_prev_sample[65];
	int64_t			 tr_t_start_ns, tr_t_insert_ns, tr_t_hold_ns;
	int64_t			 tr_tare_t0_ns;	/* this tare began (a retry: later) */
	int64_t			 tr_t_retract_ns, tr_t_end_ns;
	/*
	 * A hardware rig's retraction done at this rig time (0: none), its
	 * data up to it not all in yet (tr_end_need: CORE_END_FORCE,
	 * CORE_END_DISP): the trial ends once they are, or at a state
	 * CORE_END_WAIT_NS later (core_trial.c trial_retract_done()).
	 */
	int64_t			 tr_end_wait_ns;
	unsigned int		 tr_end_need;
	int64_t			 tr_start_mono_ns;	/* began expecting data */
	double			 tr_tare_sum;
	int64_t			 tr_tare_n;
	double			 tr_tare_n_value;
	int			 tr_recording;
	/*
	 * A pre-flight wait records nothing (it may last hours, and a full
	 * disk is one of its causes): when it began (0: not waiting), the
	 * rig time spent so in earlier waits, and that the next force sample
	 * starts the count afresh (no gap for what was not recorded).
	 */
	int64_t			 tr_pf_t0_ns;
	int64_t			 tr_paused_ns;
	int			 tr_resync;
	int64_t			 tr_nforce;
	struct core_series	 tr_force, tr_probe, tr_x53;
	enum vocab_trial_status	 tr_end_status;	/* RUNNING: not ending yet */
	char			 tr_reason[160];
	unsigned int		 tr_transitions;
	int			 tr_pause_campaign;	/* a rig fault or safety stop */
	char			 tr_preflight[160];	/* what the check found */
	int64_t			 tr_preflight_mono_ns;
	int			 tr_nan_run;
	int			 tr_dup_run;		/* duplicates in a row */
	int64_t			 tr_ndisp;		/* displacement fields recorded */
	uint64_t		 tr_last_disp_seq;	/* the last one's */
	int			 tr_disp_refused;	/* not above it: not recorded */
	double			 tr_retract_mm_s;	/* its retraction's speed */
	uint64_t		 tr_state_done[CORE_NSEG];
	int64_t			 tr_state_rec_ns;
	struct interlock	 tr_il;
	double			 tr_cmd_mm[CORE_NSEG];
	int64_t			 tr_move_start_ns;
	unsigned int		 tr_flags;
	uint64_t		 tr_last_seq;
	int64_t			 tr_last_t_ns;
	int64_t			 tr_max_t_ns;		/* the newest recorded force row's */
	uint64_t		 tr_gap[CORE_MAX_GAPS][2];
	int			 tr_ngaps;
	uint64_t		 tr_missing;
	unsigned int		 tr_nevents[8];
	struct sha256		 tr_sha_force, tr_sha_disp;
	struct core_force_row	 tr_rows[CORE_ROWS];
	size_t			 tr_nrows;
	int64_t			 tr_rows_src;
	struct core_trial_result tr_result;
};

struct core_campaign {
	enum core_camp_state	 cp_state;
	int64_t			 cp_id;
	struct campaign_spec	 cp_spec;
	int			 cp_total;	/* trials it needs */
	int			 cp_done;	/* completed */
	int			 cp_retries;
	int			 cp_done_of[CAMPAIGN_MAX_METHODS];
	struct core_trial_row	*cp_trials;	/* every trial row, by seq */
	int			 cp_ntrials, cp_cap;
	char			 cp_reason[160];
	enum vocab_campaign_status cp_end;	/* how the last one ended */
};

struct core_config {
	double		cf_force_limit_n;	/* tared (N) */
	double		cf_min_free_mb;		/* pre-flight */
	int64_t		cf_lease_ns;		/* rig silence that faults (monotonic) */
};

struct core {
	struct core_config	 co_cfg;
	/* the rig, as last reported */
	int			 co_rig_seen;
	int			 co_rig_hardware;
	unsigned int		 co_rig_alive;
	double			 co_pos_mm[CORE_NSEG];
	uint64_t		 co_done_id[CORE_NSEG];	/* completed, per segment */
	int			 co_state_seen;		/* a state of this rig came */
	int			 co_pos_unknown;	/* the last state had a NaN */
	int64_t			 co_state_max_ns;	/* the newest state's rig time */
	int			 co_back_told;		/* a state went back: said */
	struct core_limits	 co_limits;		/* as the rig states them */
	/* the probe left inside by a stop: retracted before anything else */
	uint64_t		 co_retract_cmd;	/* outstanding CMD_RETRACT */
	int64_t			 co_retract_t0_ns;	/* rig time it was sent */
	int			 co_retract_resends;	/* sent again, not taken (3) */
	int			 co_retract_nstat;	/* rig statuses since, not taking it */
	int64_t			 co_retract_seen_ns;	/* newest rig time seen when sent */
	char			 co_retract_why[160];
	char			 co_retract_failed[200];	/* "": it did not fail */
	char			 co_sample_id[65];
	int64_t			 co_complete_ns;	/* rig time */
	int64_t			 co_mono_ns;		/* the last tick's */
	double			 co_free_mb;
	uint64_t		 co_cmd_id;		/* last command id given */
	double			 co_last_force_n;	/* raw */
	int64_t			 co_last_force_t_ns;
	int64_t			 co_last_disp_t_ns;	/* the newest field's */
	/*
	 * A force sample came since the rig was last lost (a lapse, a
	 * restart): after a lapse DDS matches the rig's writers again one
	 * by one, and what the force writer writes before it is matched is
	 * lost, so a trial starts only once force flows again.
	 */
	int			 co_force_flowing;
	int			 co_force_waiting;	/* a confirmed sample waits for it */
	int64_t			 co_force_wait_mono_ns;	/* since then */
	/* safety */
	int			 co_latched;
	char			 co_latch_reason[160];
	/* a store write failed: nothing moves until resume */
	char			 co_error[300];
	char			 co_duplicate[200];	/* two rigs of one id: why */
	/* an operator-confirmed sample, not yet used */
	char			 co_pending_sample[65];
	char			 co_pending_props[1024];
	int			 co_queue_empty;	/* no unfinished campaign */
	int			 co_loading;		/* LOAD_CAMPAIGN is out */
	int64_t			 co_load_retry_ns;	/* a failed load: not before (monotonic) */
	int			 co_stalled;		/* the daemon stalled: no verdicts */
	int			 co_failed;		/* a campaign did not complete */
	struct core_campaign	 co_camp;
	struct core_trial	 co_trial;
	/* effects of the current call */
	struct core_fx		*co_fx;
	size_t			 co_nfx, co_fxcap;
	struct core_force_row	*co_arena;		/* rows the effects point to */
	size_t			 co_narena, co_arenacap;
	struct core_disp	*co_disp;		/* displacement rows likewise */
	size_t			 co_ndisp, co_dispcap;
	struct core_trial_result *co_results;
	size_t			 co_nresults, co_rescap;
	int			 co_oom;		/* an effect was lost: fault */
};

/* --- lifecycle ------------------------------------------------------------ */

/* Set c up; nothing runs until a campaign is loaded.  @retval 0 */
int	core_init(struct core *c, const struct core_config *cfg);

/* Free what c holds.  Safe on a zeroed struct. */
void	core_free(struct core *c);

/*
 * A safety stop left latched by an earlier run (from the store).
 */
void	core_restore_latch(struct core *c, const char *reason);

/* --- events: each appends effects (core_effects()) -------------------- */

void	core_on_status(struct core *c, const struct core_status_ev *ev);
void	core_on_state(struct core *c, const struct core_state_ev *ev);
void	core_on_force(struct core *c, uint64_t seq, int64_t t_ns,
	    double force_n, int64_t rx_ns, int64_t src);
void	core_on_disp(struct core *c, const struct core_disp *d);
/* After each batch the adapter released: buffered rows go out. */
void	core_on_batch_end(struct core *c);
/* Time advanced (rig time) or the loop turned (monotonic time). */
void	core_on_tick(struct core *c, const struct core_tick *tk);
void	core_on_liveliness(struct core *c, unsigned int alive);
/* A free-running rig missed the deadline of `topic`. */
void	core_on_deadline(struct core *c, const char *topic, int deadline_ms);
/*
 * The daemon itself did not run for ms (its own stall or the machine's,
 * measured by the loop on the monotonic clock): an event, never a rig
 * fault; what DDS says of the rig meanwhile is judged after it.
 */
void	core_on_stall(struct core *c, int64_t ms);
/* A new incarnation of the rig: it restarted.  Its clock starts at t_ns. */
void	core_on_rig_restart(struct core *c);
/* The first RigStatus of a rig: its clock. */
void	core_on_rig_seen(struct core *c, int64_t t_ns, int hardware);
/*
 * A free-running rig's clock went back CORE_BACK_FAULT_NS or more, to t_ns
 * (its next state's time): the trial faults, and the daemon's time goes on
 * from the new clock.  The link re-bases its own time with it.
 */
void	core_on_rig_clock(struct core *c, int64_t t_ns);
/*
 * Two rigs publish under this rig's id (why names both writers): stop,
 * fault the trial, pause, and refuse to resume until one of them is gone
 * (core_on_duplicate_rig(c, NULL)).
 */
void	core_on_duplicate_rig(struct core *c, const char *why);
/*
 * The store refused a write: stop, fault, pause.  The resume then reads the
 * campaign again from the store (core.c (4)): what the core held of it may
 * be more than the store has.
 */
void	core_on_store_failed(struct core *c, const char *why);
/* Answer to CORE_FX_LOAD_CAMPAIGN: a campaign, or none (ev NULL). */
void	core_on_campaign(struct core *c, const struct core_campaign_ev *ev);
/* The daemon is stopping (a signal): stop motion, end the trial. */
void	core_on_shutdown(struct core *c);
/* Something changed in the queue (a submission): look again if idle. */
void	core_on_wake(struct core *c);

/*
 * An operator command.
 * @param[out] detail  a one-line explanation (at least 256 bytes)
 * @retval the result; the effects are in core_effects()
 */
enum core_result core_command(struct core *c, const struct core_cmd *cmd,
	    char *detail, size_t detaillen);

/*
 * The effects appended since the last core_effects_clear(), in order.
 * Pointers inside them stay valid until then.
 */
const struct core_fx *core_effects(const struct core *c, size_t *n);
void	core_effects_clear(struct core *c);

/* --- what the core shows ------------------------------------------------- */

/*
 * Can the rig run this campaign, as far as it stated its limits?
 * @param[out] why  the first limit a method passes (at least 160 bytes)
 * @retval 0 yes (or nothing stated), -1 no
 */
int	core_plan_fits(const struct core_limits *lim,
	    const struct campaign_spec *cs, char *why, size_t len);

/* Is a trial under way (LOADING .. RETRACT)? */
int	core_trial_active(const struct core *c);

/* The daemon state word for /status. */
enum vocab_daemon_state core_state(const struct core *c);

/*
 * Why the core is not running, and what clears it ("" when running):
 * e.g. "acknowledge the safety stop (probectl safety ack), then resume".
 */
void	core_reason(const struct core *c, char *reason, size_t rlen,
	    char *action, size_t alen);

/* The next rig time at which the trial decides something; INT64_MAX none. */
int64_t	core_next_deadline(const struct core *c);

/* May the simulated rig be given time now (lock-step, see loop.c)? */
int	core_wants_time(const struct core *c);

/*
 * May a lock-step rig run horizon_ns of rig time past the data the core
 * has seen, without changing what it records?  Only where nothing the
 * core does next depends on when the rig hears it: in the tare and the
 * hold (their timers' deadlines cut the grants), and in an insertion
 * whose queued moves outlast the horizon and whose hold is longer.  Never
 * while retracting, nor for a hardware rig (it runs free).  See grant.c.
 */
int	core_may_run_ahead(const struct core *c, int64_t horizon_ns);

/* Rig seconds left in the campaign, and the trial's progress 0..1. */
void	core_eta(const struct core *c, double *eta_s, double *trial_frac);

#endif /* CORE_H */
