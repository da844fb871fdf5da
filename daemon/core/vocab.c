/*
 * vocab.c -- the string tables of vocab.h, in the order of their enums.
 */
#include <string.h>

#include "vocab.h"

const char *const vocab_trial_status_names[VOCAB_TRIAL_N] = {
	"pending", "running", "completed", "faulted", "aborted",
	"aborted_safety", "interrupted"
};

const char *const vocab_campaign_status_names[VOCAB_CAMPAIGN_N] = {
	"queued", "running", "paused", "completed", "failed", "stopped",
	"aborted"
};

const char *const vocab_state_names[VOCAB_STATE_N] = {
	"starting", "waiting_rig", "idle", "running", "pausing", "paused",
	"stopping", "preflight_failed", "safety_stop", "retracting"
};

const char *const vocab_phase_names[VOCAB_PHASE_N] = {
	"idle", "loading", "tare", "preflight", "insert", "hold", "retract",
	"done"
};

const char *const vocab_event_names[VOCAB_EV_N] = {
	"campaign_queued", "campaign_running", "campaign_end",
	"trial_replacement", "trial_interrupted", "trial_start", "trial_end",
	"phase", "phase_detected", "preflight_failed", "interlock",
	"safety_stop", "fault", "incomplete", "sample_refused", "nan_force",
	"seq_duplicate", "seq_gap", "time_backwards", "force_gap",
	"foreign_rig", "foreign_sample", "invalid_sample", "daemon_stall",
	"retract", "retract_failed", "campaign_split"
};

int
vocab_find(const char *const *names, int n, const char *word)
{
	int	i;

	for (i = 0; i < n; i++)
		if (strcmp(names[i], word) == 0)
			return i;
	return -1;
}
