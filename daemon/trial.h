/*
 * trial.h -- one trial of the testing protocol as a table-driven state
 * machine: a fresh sample, the tare, the insertion, the hold (relaxation),
 * the retraction.
 *
 *      START            SAMPLE_READY          TARE_DONE
 *  IDLE -----> LOADING -------------> TARE -----------> INSERT
 *               |  ^ SAMPLE_USED                          | MOVE_DONE (stay,
 *               +--+ (ask again)                          |  queue next move)
 *                                                         | INSERT_DONE
 *                     RETRACT_DONE             HOLD_DONE  v
 *  DONE <------------------------- RETRACT <---------- HOLD
 *
 *  ABORT in LOADING: stop all, end "aborted" at once (nothing moved).
 *  ABORT in TARE..HOLD: stop all, retract, end "aborted".
 *  SAFETY (over-force) in TARE..HOLD: stop all, retract, end
 *  "aborted_safety"; the daemon latches until an operator acknowledges.
 *  FAULT in any state but IDLE/DONE: stop all, end "faulted".
 *  Any other (state, event) pair is unexpected: logged, and a FAULT.
 *
 * Transition -> function: START -> trial_act_load, SAMPLE_USED ->
 * trial_act_load, SAMPLE_READY -> trial_act_tare, TARE_DONE ->
 * trial_act_insert, MOVE_DONE -> trial_act_next_move, INSERT_DONE ->
 * trial_act_hold, HOLD_DONE -> trial_act_retract, RETRACT_DONE ->
 * trial_act_finish, ABORT -> trial_act_abort (trial_act_abort_idle in
 * LOADING), SAFETY -> trial_act_safety,
 * FAULT -> trial_act_fault.
 */
#ifndef TRIAL_H
#define TRIAL_H

#include <stddef.h>
#include <stdint.h>

#include "interlock.h"
#include "plan.h"
#include "sha256.h"
#include "store.h"

#define TRIAL_TARE_NS		INT64_C(200000000)	/* baseline before contact */
#define TRIAL_RETRACT_MM_S	10.0			/* retraction speed */
#define TRIAL_MAX_GAPS		16			/* gap ranges listed */
#define TRIAL_ROWS		1024			/* force rows buffered */
#define TRIAL_TARE_MAX_N	1.0			/* a plausible baseline at rest */
#define TRIAL_SURFACE_MM	0.5			/* "at the surface" */
#define TRIAL_AT_TARGET_MM	0.05			/* a move reached its target */
#define TRIAL_NAN_RUN		10			/* non-finite readings in a row: blind */
#define TRIAL_STATE_NS		INT64_C(100000000)	/* states recorded at 10 Hz */

/* What a trial's data showed: trial.tr_flags, stored in trials.flags. */
#define TRIAL_F_NAN		0x01	/* NaN or infinite force refused */
#define TRIAL_F_DUPLICATE	0x02	/* a seq came twice */
#define TRIAL_F_GAP		0x04	/* seq numbers missing */
#define TRIAL_F_BACKWARDS	0x08	/* rig time went backwards */
#define TRIAL_F_INCOMPLETE	0x10	/* fewer samples than the time span holds */

enum trial_state {
	TRIAL_S_IDLE = 0,
	TRIAL_S_LOADING,	/* waiting for a fresh sample */
	TRIAL_S_TARE,		/* measuring the baseline, probe at rest */
	TRIAL_S_INSERT,
	TRIAL_S_HOLD,
	TRIAL_S_RETRACT,
	TRIAL_S_DONE,
	TRIAL_S_N
};

enum trial_event {
	TRIAL_EV_START = 0,
	TRIAL_EV_SAMPLE_READY,
	TRIAL_EV_SAMPLE_USED,
	TRIAL_EV_TARE_DONE,
	TRIAL_EV_MOVE_DONE,
	TRIAL_EV_INSERT_DONE,
	TRIAL_EV_HOLD_DONE,
	TRIAL_EV_RETRACT_DONE,
	TRIAL_EV_ABORT,
	TRIAL_EV_FAULT,
	TRIAL_EV_SAFETY,
	TRIAL_EV_N
};

extern const char *const trial_state_names[TRIAL_S_N];
extern const char *const trial_event_names[TRIAL_EV_N];

/* A growable series of (t_ns, value). */
struct trial_series {
	int64_t	*ts_t_ns;
	double	*ts_v;
	size_t	 ts_n, ts_cap;
};

struct probed;

struct trial {
	enum trial_state	 tr_state;
	struct store_trial	 tr_row;	/* as scheduled */
	struct plan_spec	 tr_plan;
	int			 tr_nmoves;
	int			 tr_sent;	/* moves sent */
	int			 tr_done;	/* moves completed */
	uint64_t		*tr_cmd;	/* cmd id of each move */
	uint64_t		 tr_sample_cmd;	/* the NEW_SAMPLE command */
	uint64_t		 tr_retract_cmd;
	char			 tr_sample_id[65];
	char			 tr_prev_sample[65];	/* the sample before ours */
	int64_t			 tr_t_start_ns;	/* tare starts */
	int64_t			 tr_t_insert_ns;
	int64_t			 tr_t_hold_ns;
	int64_t			 tr_t_retract_ns;
	int64_t			 tr_t_end_ns;
	double			 tr_tare_sum;
	int64_t			 tr_tare_n;
	double			 tr_tare_n_value;	/* the baseline (N) */
	int			 tr_recording;
	uint64_t		 tr_force_first_seq;
	int64_t			 tr_nforce;
	struct trial_series	 tr_force;	/* tare subtracted, insert..hold end */
	struct trial_series	 tr_probe;	/* mean segment position */
	struct trial_series	 tr_x53;
	char			 tr_end_status[16];
	char			 tr_reason[160];
	unsigned int		 tr_transitions;
	int			 tr_pause_campaign;	/* a rig fault or safety stop */
	char			 tr_preflight[160];	/* "": passed or not yet; else what failed */
	int64_t			 tr_preflight_wall;	/* when it failed (wall ns) */
	int			 tr_nan_run;		/* non-finite readings in a row */
	uint64_t		 tr_state_done[4];	/* completed ids of the last state */
	int64_t			 tr_state_rec_ns;	/* last state recorded */
	struct interlock	 tr_il;
	double			 tr_cmd_mm[4];		/* commanded positions */
	int64_t			 tr_move_start_ns;	/* the head move began */
	/* plausibility and completeness, see (2) in trial.c */
	unsigned int		 tr_flags;		/* TRIAL_F_* */
	uint64_t		 tr_last_seq;
	int64_t			 tr_last_t_ns;
	uint64_t		 tr_gap[TRIAL_MAX_GAPS][2];	/* missing seq ranges */
	int			 tr_ngaps;
	uint64_t		 tr_missing;		/* seqs missing in all */
	unsigned int		 tr_nevents[8];		/* per interlock_sample kind */
	struct sha256		 tr_sha_force;
	struct sha256		 tr_sha_disp;
	/* accepted force rows not yet handed to the store, see trial_flush() */
	struct store_force_row	 tr_rows[TRIAL_ROWS];
	size_t			 tr_nrows;
	int64_t			 tr_rows_src;
};

/* Reset t to IDLE, freeing its series.  Safe on a zeroed struct. */
void	trial_reset(struct trial *t);

/*
 * Feed an event to the state machine: look up (state, event) in the table,
 * run the action, move to the next state.  An unexpected pair is logged
 * and turned into TRIAL_EV_FAULT.
 * @param[in] t_ns  rig time of the event
 * @retval 0 handled
 * @retval -1 the action failed (the trial is then faulted)
 */
int	trial_fsm(struct probed *pd, struct trial *t, enum trial_event ev,
	    int64_t t_ns);

/* Start the scheduled trial row (START). */
int	trial_start(struct probed *pd, struct trial *t,
	    const struct store_trial *row);

/* What the rig sent, for this trial: record it, raise events. */
void	trial_on_force(struct probed *pd, struct trial *t, uint64_t seq,
	    int64_t t_ns, double force_n, int64_t rx_ns, int64_t source_id);
void	trial_on_disp(struct probed *pd, struct trial *t, uint64_t seq,
	    int64_t t_ns, const double *x_mm, const double *y_mm, /* 30 each */
	    int64_t rx_ns, int64_t source_id);
void	trial_on_state(struct probed *pd, struct trial *t, int64_t t_ns,
	    const double pos_mm[4], const double vel_mm_s[4],
	    const uint64_t completed[4]);
void	trial_on_sample(struct probed *pd, struct trial *t,
	    const char *sample_id, uint64_t last_cmd_id, int64_t t_ns);

/*
 * Hand the buffered force rows to the store (multi-row inserts).  Called
 * after each batch of samples, and before the trial ends.
 */
void	trial_flush(struct probed *pd, struct trial *t);

/*
 * The rig failed (vanished, went silent, faulted): stop, end the trial
 * "faulted" with the reason, keep what was recorded, pause the campaign.
 */
void	trial_rig_fault(struct probed *pd, struct trial *t, int64_t t_ns,
	    const char *reason);

struct probed_reply;

/*
 * An operator confirms a new sample for a hardware rig (HTTP, CLI):
 * {"id", "recipe", "cast_at", "rest_h", "notes"}.  Used at once if a trial
 * waits for one, else by the next trial.  Says how it went in *r (201 used
 * now, 202 held for the next trial, 400/422 bad document, 409 wrong state
 * or a sample id seen before).
 */
void	trial_operator_sample(struct probed *pd, struct trial *t,
	    const char *json, struct probed_reply *r);

/*
 * The pre-flight check that gates the insertion, at the end of the tare:
 * the rig alive and streaming, the sensor tared (a baseline recorded, at
 * rest, plausible), the sample confirmed, the probe at the surface, no
 * safety latch, enough free disk.
 * @param[out] why  what failed (at least 160 bytes)
 * @retval 0 passed
 * @retval -1 failed
 */
int	trial_preflight(struct probed *pd, const struct trial *t, char *why,
	    size_t whylen);

/*
 * While a pre-flight check fails the trial waits in its tare, no time is
 * granted, and the status shows what failed; the main loop calls this
 * every second to check again (and then tares afresh).
 */
void	trial_preflight_retry(struct probed *pd, struct trial *t);

/* Rig time has advanced to t_ns with every sample up to it in: timers. */
void	trial_tick(struct probed *pd, struct trial *t, int64_t t_ns);

/*
 * The next rig time at which this trial must decide something (tare end,
 * hold end), so that a time grant can stop exactly there; INT64_MAX if
 * none.
 */
int64_t	trial_next_deadline(const struct trial *t);

#endif /* TRIAL_H */
