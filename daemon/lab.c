/*
 * lab.c -- a lab of rigs: which rig a command is for, a campaign split
 * over the rigs that run it, and the split campaign's status summed up
 * from its children's.
 *
 * Runs on the main loop's thread, over the store and the rigs' cores.
 * Design notes:
 * (1) A campaign for several rigs becomes one child campaign per rig
 *     (schema 7: campaigns.parent_id, rig_id), each with an equal share
 *     of every method (repeats / rigs, the remainder to the first rigs):
 *     every rig runs every method equally often, so a rig's bias cannot
 *     pass for a method's effect.  Each child runs on its rig's core as a
 *     campaign of its own, with the whole campaign machine (replacements,
 *     pause, faults) per rig: a fault or safety stop on one rig pauses
 *     that rig's share and no other.
 * (2) The split happens when the first rig asks for work and the campaign
 *     is at the head of the queue, over the rigs it names (or every rig)
 *     that are there and clear (no latch, no fault, no campaign of their
 *     own).  With one such rig it runs whole, as on a one-rig daemon.
 * (3) The parent is never loaded by a core; once no child is live its
 *     status is completed (every child completed), aborted, stopped or
 *     failed, with a reason counting the children.
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "campaign_doc.h"
#include "core.h"
#include "lab.h"
#include "log.h"
#include "probed.h"
#include "rig.h"
#include "store.h"

const char *
lab_rig_name(const struct probed_rig *pr)
{
	const char	*id = rig_id(pr->pr_rig);

	return id[0] != '\0' ? id : pr->pr_pd->pd_cfg.pc_rig_ids[pr->pr_idx];
}

const char *
lab_bound(const struct probed_rig *pr)
{
	return pr->pr_pd->pd_nrigs > 1 ? lab_rig_name(pr) : NULL;
}

struct probed_rig *
lab_find(struct probed *pd, const char *id)
{
	int	i;

	if (id == NULL || id[0] == '\0')
		return pd->pd_nrigs == 1 ? &pd->pd_rigs[0] : NULL;
	for (i = 0; i < pd->pd_nrigs; i++)
		if (strcmp(lab_rig_name(&pd->pd_rigs[i]), id) == 0)
			return &pd->pd_rigs[i];
	return NULL;
}

void
lab_names(const struct probed *pd, char *out, size_t len)
{
	size_t	n = 0;
	int	i;

	out[0] = '\0';
	for (i = 0; i < pd->pd_nrigs && n + 1 < len; i++)
		n += (size_t)snprintf(out + n, len - n, "%s%s", i ? ", " : "",
		    lab_rig_name(&pd->pd_rigs[i]));
}

/* May rig pr take a share of campaign cs now?  (2) */
static int
lab_eligible(const struct probed_rig *pr, const struct campaign_spec *cs)
{
	const struct core	*c = pr->pr_core;
	int			 i;

	if (!pr->pr_link.lk_rig_seen || c->co_latched || c->co_error[0] ||
	    c->co_duplicate[0] || c->co_camp.cp_id != 0)
		return 0;
	if (cs->cs_nrigs == 0)
		return 1;
	for (i = 0; i < cs->cs_nrigs; i++)
		if (strcmp(cs->cs_rigs[i], lab_rig_name(pr)) == 0)
			return 1;
	return 0;
}

int
lab_split(struct probed_rig *asker, int64_t id, const struct campaign_spec *cs)
{
	struct probed		*pd = asker->pr_pd;
	struct probed_rig	*rigs[PROBED_MAX_RIGS];
	struct campaign_spec	 child;
	char			*spec, names[PROBED_MAX_RIGS * 36], why[600];
	size_t			 nn = 0;
	int			 i, k = 0, share;
	int64_t			 cid;

	if (!lab_eligible(asker, cs))
		return cs->cs_nrigs > 0 ? 2 : 0;
	for (i = 0; i < pd->pd_nrigs; i++)
		if (&pd->pd_rigs[i] == asker || lab_eligible(&pd->pd_rigs[i], cs))
			rigs[k++] = &pd->pd_rigs[i];
	if (k < 2)
		return 0;
	names[0] = '\0';
	for (i = 0; i < k; i++) {
		share = cs->cs_repeats / k + (i < cs->cs_repeats % k);
		if (share == 0)
			continue;
		child = *cs;
		child.cs_repeats = share;
		child.cs_nrigs = 0;
		child.cs_order_seed = cs->cs_order_seed + (uint64_t)i;
		snprintf(child.cs_name, sizeof(child.cs_name), "%.90s [rig %s]",
		    cs->cs_name, lab_rig_name(rigs[i]));
		if ((spec = campaign_spec_dump(&child)) == NULL)
			return -1;
		cid = store_campaign_child(pd->pd_store, id, lab_rig_name(rigs[i]),
		    child.cs_name, cs->cs_operator[0] ? cs->cs_operator : NULL,
		    spec);
		free(spec);
		if (cid == -1)
			return -1;
		nn += (size_t)snprintf(names + nn, sizeof(names) - nn,
		    "%s%s (campaign %" PRId64 ", %d of each method)",
		    nn ? ", " : "", lab_rig_name(rigs[i]), cid, share);
		core_on_wake(rigs[i]->pr_core);
	}
	snprintf(why, sizeof(why), "split over %d rigs: %.500s", k, names);
	if (store_campaign_status(pd->pd_store, id, "running", why) == -1)
		return -1;
	(void)store_event(pd->pd_store, id, 0, -1,
	    vocab_event_names[VOCAB_EV_CAMPAIGN_SPLIT], why);
	log_info("campaign %" PRId64 ": %s", id, why);
	return 1;
}

void
lab_campaign_ended(struct probed *pd, int64_t id)
{
	struct store_children	sc;
	const char		*st;
	char			 why[160];
	int64_t			 parent;

	if ((parent = store_campaign_parent(pd->pd_store, id)) <= 0 ||
	    store_campaign_children(pd->pd_store, parent, &sc) == -1 ||
	    sc.sc_live > 0)
		return;
	st = sc.sc_completed == sc.sc_n ? "completed" : sc.sc_aborted > 0 ?
	    "aborted" : sc.sc_stopped > 0 ? "stopped" : "failed";
	snprintf(why, sizeof(why), "%d of %d rigs' shares completed",
	    sc.sc_completed, sc.sc_n);
	if (store_campaign_status(pd->pd_store, parent, st, why) == -1) {
		log_warnx("campaign %" PRId64 ": cannot record its end: %s",
		    parent, store_errmsg(pd->pd_store));
		return;
	}
	log_info("campaign %" PRId64 " %s: %s", parent, st, why);
	if (pd->pd_nran < PROBED_MAX_RAN)
		pd->pd_ran[pd->pd_nran++] = parent;
}
