/*
 * vocab.h -- the experiment's vocabularies and physical limits, each
 * defined once: trial status, campaign status, the daemon's state, a
 * trial's phase, the kinds of recorded event.  Every interface (/status,
 * /metrics, SSE, probectl, the OpenAPI document, the schema's CHECK lists)
 * takes its words from these tables or is tested against them
 * (tests/test_vocab.c), so a new word cannot be missing from one of them.
 *
 * Pure: no I/O, no clock.
 */
#ifndef VOCAB_H
#define VOCAB_H

/* Physical limits of the rig and the protocol (mm, N, mm/s). */
#define VOCAB_SENSOR_MAX_N	14.7	/* force sensor range (paper II.D) */
#define VOCAB_BOX_MM		86.2	/* sample box length: travel limit */
#define VOCAB_PROBE_MM		130.0	/* probe length */
#define VOCAB_FORCE_LIMIT_N	5.0	/* default safety limit, tared */
#define VOCAB_SPEED_MAX_MM_S	20.0	/* the actuators' top speed */
#define VOCAB_SURFACE_MM	0.5	/* "at the surface": |position| below */

/* trials.status */
enum vocab_trial_status {
	VOCAB_TRIAL_PENDING = 0,
	VOCAB_TRIAL_RUNNING,
	VOCAB_TRIAL_COMPLETED,
	VOCAB_TRIAL_FAULTED,
	VOCAB_TRIAL_ABORTED,
	VOCAB_TRIAL_ABORTED_SAFETY,
	VOCAB_TRIAL_INTERRUPTED,
	VOCAB_TRIAL_N
};

/* campaigns.status */
enum vocab_campaign_status {
	VOCAB_CAMPAIGN_QUEUED = 0,
	VOCAB_CAMPAIGN_RUNNING,
	VOCAB_CAMPAIGN_PAUSED,
	VOCAB_CAMPAIGN_COMPLETED,
	VOCAB_CAMPAIGN_FAILED,
	VOCAB_CAMPAIGN_STOPPED,
	VOCAB_CAMPAIGN_ABORTED,
	VOCAB_CAMPAIGN_N
};

/* The daemon's state in /status, SSE and the probed_state gauge. */
enum vocab_daemon_state {
	VOCAB_STATE_STARTING = 0,
	VOCAB_STATE_WAITING_RIG,
	VOCAB_STATE_IDLE,
	VOCAB_STATE_RUNNING,
	VOCAB_STATE_PAUSING,		/* pause requested: after this trial */
	VOCAB_STATE_PAUSED,
	VOCAB_STATE_STOPPING,		/* stop or abort requested */
	VOCAB_STATE_PREFLIGHT_FAILED,	/* a trial waits for its check */
	VOCAB_STATE_SAFETY_STOP,	/* a safety stop awaits its ack */
	VOCAB_STATE_RETRACTING,		/* the probe was left inside: coming out */
	VOCAB_STATE_N
};

/* A trial's phase (trials.phase and /status phase). */
enum vocab_phase {
	VOCAB_PHASE_IDLE = 0,
	VOCAB_PHASE_LOADING,
	VOCAB_PHASE_TARE,
	VOCAB_PHASE_PREFLIGHT,		/* the check failed: waiting */
	VOCAB_PHASE_INSERT,
	VOCAB_PHASE_HOLD,
	VOCAB_PHASE_RETRACT,
	VOCAB_PHASE_DONE,
	VOCAB_PHASE_N
};

/* events.kind */
enum vocab_event {
	VOCAB_EV_CAMPAIGN_QUEUED = 0,
	VOCAB_EV_CAMPAIGN_RUNNING,
	VOCAB_EV_CAMPAIGN_END,
	VOCAB_EV_TRIAL_REPLACEMENT,
	VOCAB_EV_TRIAL_INTERRUPTED,
	VOCAB_EV_TRIAL_START,
	VOCAB_EV_TRIAL_END,
	VOCAB_EV_PHASE,
	VOCAB_EV_PHASE_DETECTED,
	VOCAB_EV_PREFLIGHT_FAILED,
	VOCAB_EV_INTERLOCK,
	VOCAB_EV_SAFETY_STOP,
	VOCAB_EV_FAULT,
	VOCAB_EV_INCOMPLETE,
	VOCAB_EV_SAMPLE_REFUSED,
	VOCAB_EV_NAN_FORCE,
	VOCAB_EV_SEQ_DUPLICATE,
	VOCAB_EV_SEQ_GAP,
	VOCAB_EV_TIME_BACKWARDS,
	VOCAB_EV_FORCE_GAP,
	VOCAB_EV_FOREIGN_RIG,
	VOCAB_EV_FOREIGN_SAMPLE,
	VOCAB_EV_INVALID_SAMPLE,
	VOCAB_EV_DAEMON_STALL,
	VOCAB_EV_RETRACT,
	VOCAB_EV_RETRACT_FAILED,
	VOCAB_EV_CAMPAIGN_SPLIT,	/* a lab's campaign split over its rigs */
	VOCAB_EV_N
};

extern const char *const vocab_trial_status_names[VOCAB_TRIAL_N];
extern const char *const vocab_campaign_status_names[VOCAB_CAMPAIGN_N];
extern const char *const vocab_state_names[VOCAB_STATE_N];
extern const char *const vocab_phase_names[VOCAB_PHASE_N];
extern const char *const vocab_event_names[VOCAB_EV_N];

/*
 * Look a word up in one of the tables above.
 * @retval its index, or -1 if it is not in the table
 */
int	vocab_find(const char *const *names, int n, const char *word);

#endif /* VOCAB_H */
