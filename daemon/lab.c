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
 *     status is completed (every child completed, or handed over its
 *     rest), aborted, stopped or failed, with a reason counting them.
 * (4) A rig that faults or trips mid campaign (its share paused by the
 *     core, not by an operator) hands the rest of its share to the other
 *     rigs that are clear: per method, the trials it still owes go round
 *     the other rigs one by one, each as a child for that rig and method;
 *     its own share ends "stopped" (handed over).  With no other rig clear
 *     the share stays paused on its rig, resumed there.
 * (5) (3) is one query, not a note taken when the last child ends: after
 *     every child's end (in the same turn) and at start-up the loop sums
 *     up every parent whose children all ended (lab_settle()), and once a
 *     second again while the store refuses it (locked, full, the
 *     transaction rolled back), so no parent stays running for good.
 */
#include <inttypes.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "campaign_doc.h"
#include "control.h"
#include "core.h"
#include "lab.h"
#include "log.h"
#include "loop.h"
#include "probed.h"
#include "rig.h"
#include "simnode.h"
#include "store.h"
#include "timeline.h"

#define LAB_SCAN_NS	INT64_C(1000000000)	/* lab_discover(): how often */

int
lab_open_rig(struct probed *pd, const char *id)
{
	struct probed_rig	*pr = &pd->pd_rigs[pd->pd_nrigs];
	const struct core_config *cf = pd->pd_core_cfg;
	struct simnode_config	 sc;
	char			 err[STORE_ERR_LEN];
	int			 i = pd->pd_nrigs;

	pd->pd_nrigs++;		/* closed by lab_close_rig(), whatever it opened */
	pr->pr_pd = pd;
	pr->pr_idx = i;
	pr->pr_link.lk_npend = 0;
	pr->pr_link.lk_pace = -1;
	if ((pr->pr_core = calloc(1, sizeof(*pr->pr_core))) == NULL ||
	    core_init(pr->pr_core, cf) == -1 ||
	    timeline_open(&pr->pr_timeline) == -1) {
		log_warnx("out of memory");
		return -1;
	}
	if (rig_open(&pr->pr_rig, pd->pd_cfg.pc_domain, id, err,
	    sizeof(err)) == -1) {
		log_warnx("%s", err);
		return -1;
	}
	if (i == 0)
		atomic_store(&pd->pd_wake, pr->pr_rig);
	if (!pd->pd_cfg.pc_sim)
		return 0;
	memset(&sc, 0, sizeof(sc));
	simnode_config_default(&sc);
	sc.sc_domain = pd->pd_cfg.pc_domain;
	sc.sc_seed = pd->pd_cfg.pc_seed + (uint64_t)i;
	sc.sc_pace = pd->pd_cfg.pc_pace;
	snprintf(sc.sc_rig_id, sizeof(sc.sc_rig_id), "%s", id[0] ? id : "sim0");
	if (simnode_open(&pr->pr_sim, &sc, err, sizeof(err)) == -1 ||
	    simnode_start_thread(pr->pr_sim) == -1) {
		log_warnx("%s", err);
		return -1;
	}
	return 0;
}

void
lab_close_rig(struct probed_rig *pr)
{
	simnode_close(pr->pr_sim);
	rig_close(pr->pr_rig);
	if (pr->pr_core != NULL)
		core_free(pr->pr_core);
	free(pr->pr_core);
	free(pr->pr_link.lk_trial_ids);
	timeline_close(pr->pr_timeline);
}

/* --rig '*': open a link for every rig the scan finds, once a second. */
void
lab_discover(struct probed *pd, int64_t mono_ns)
{
	char	ids[PROBED_MAX_RIGS][33];
	int	i, k, n;

	if (pd->pd_scan == NULL || mono_ns - pd->pd_scan_mono < LAB_SCAN_NS)
		return;
	pd->pd_scan_mono = mono_ns;
	if ((n = rig_scan_poll(pd->pd_scan, ids, PROBED_MAX_RIGS)) <= 0)
		return;
	for (k = 0; k < n && pd->pd_nrigs < PROBED_MAX_RIGS; k++) {
		for (i = 0; i < pd->pd_nrigs; i++)
			if (strcmp(lab_rig_name(&pd->pd_rigs[i]), ids[k]) == 0)
				break;
		if (i < pd->pd_nrigs)
			continue;
		snprintf(pd->pd_cfg.pc_rig_ids[pd->pd_nrigs],
		    sizeof(pd->pd_cfg.pc_rig_ids[0]), "%.32s", ids[k]);
		if (lab_open_rig(pd, ids[k]) == -1) {
			/* Not half a rig: the loop would use its NULL link. */
			struct probed_rig *pr = &pd->pd_rigs[--pd->pd_nrigs];

			log_warnx("lab: cannot open rig \"%s\" (tried again "
			    "at the next scan)", ids[k]);
			if (atomic_load(&pd->pd_wake) == pr->pr_rig)
				atomic_store(&pd->pd_wake, NULL);
			lab_close_rig(pr);
			memset(pr, 0, sizeof(*pr));
			continue;
		}
		status_set_rigs(&pd->pd_status, pd->pd_nrigs);
		log_info("lab: found rig \"%s\" (%d rigs)", ids[k], pd->pd_nrigs);
		control_restore_latch(&pd->pd_rigs[pd->pd_nrigs - 1]);
		loop_effects(&pd->pd_rigs[pd->pd_nrigs - 1]);
	}
}

const char *
lab_rig_name(const struct probed_rig *pr)
{
	const char	*id = rig_id(pr->pr_rig);

	return id[0] != '\0' ? id : pr->pr_pd->pd_cfg.pc_rig_ids[pr->pr_idx];
}

const char *
lab_bound(const struct probed_rig *pr)
{
	return pr->pr_pd->pd_lab ? lab_rig_name(pr) : NULL;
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

/* Is rig pr there and clear: seen, alive, no latch, fault or duplicate? */
static int
lab_clear(const struct probed_rig *pr)
{
	const struct core	*c = pr->pr_core;

	return pr->pr_link.lk_rig_seen && c->co_rig_alive > 0 &&
	    !c->co_latched && c->co_error[0] == '\0' &&
	    c->co_duplicate[0] == '\0';
}

/* May rig pr take a share of campaign cs now?  (2) */
static int
lab_eligible(const struct probed_rig *pr, const struct campaign_spec *cs)
{
	const struct core	*c = pr->pr_core;
	int			 i;

	if (!lab_clear(pr) || c->co_camp.cp_id != 0)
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

/*
 * Sum parent up if all its children ended.
 * @retval 0 done or not yet due, -1 the store refused
 */
static int
lab_parent_end(struct probed *pd, int64_t parent)
{
	struct store_children	sc;
	const char		*st;
	char			 why[160];

	if (store_campaign_children(pd->pd_store, parent, &sc) == -1)
		return -1;
	if (sc.sc_n == 0 || sc.sc_live > 0)
		return 0;
	st = sc.sc_completed > 0 && sc.sc_completed + sc.sc_handed == sc.sc_n ?
	    "completed" : sc.sc_aborted > 0 ? "aborted" : sc.sc_stopped > 0 ?
	    "stopped" : "failed";
	if (sc.sc_handed > 0)
		snprintf(why, sizeof(why), "%d of %d shares completed, %d handed "
		    "over to other rigs", sc.sc_completed, sc.sc_n, sc.sc_handed);
	else
		snprintf(why, sizeof(why), "%d of %d rigs' shares completed",
		    sc.sc_completed, sc.sc_n);
	if (store_campaign_status(pd->pd_store, parent, st, why) == -1) {
		log_warnx("campaign %" PRId64 ": cannot record its end: %s",
		    parent, store_errmsg(pd->pd_store));
		return -1;
	}
	log_info("campaign %" PRId64 " %s: %s", parent, st, why);
	if (pd->pd_nran < PROBED_MAX_RAN)
		pd->pd_ran[pd->pd_nran++] = parent;
	return 0;
}

int
lab_settle(struct probed *pd)
{
	int64_t	ids[16];
	int	i, n;

	if ((n = store_campaign_unsettled(pd->pd_store, ids, 16)) == -1)
		return -1;
	for (i = 0; i < n; i++)
		if (lab_parent_end(pd, ids[i]) == -1)
			return -1;
	return 0;
}

/* Queue n trials of method m of share `from` for rig `to`.  @retval 0 / -1 */
static int
lab_hand(struct probed_rig *from, struct probed_rig *to, int64_t parent, int m,
    int n)
{
	struct probed		*pd = from->pr_pd;
	struct campaign_spec	 cs = from->pr_core->co_camp.cp_spec;
	char			*spec;
	int64_t			 cid;

	cs.cs_methods[0] = cs.cs_methods[m];
	cs.cs_nmethods = 1;
	cs.cs_repeats = n;
	snprintf(cs.cs_name, sizeof(cs.cs_name), "%.70s [rig %s, from rig %s]",
	    from->pr_core->co_camp.cp_spec.cs_name, lab_rig_name(to),
	    lab_rig_name(from));
	if ((spec = campaign_spec_dump(&cs)) == NULL)
		return -1;
	cid = store_campaign_child(pd->pd_store, parent, lab_rig_name(to),
	    cs.cs_name, cs.cs_operator[0] ? cs.cs_operator : NULL, spec);
	free(spec);
	if (cid == -1)
		return -1;
	log_info("campaign %" PRId64 ": rig %s takes %d %s trial(s) of rig %s's "
	    "share (campaign %" PRId64 ")", parent, lab_rig_name(to), n,
	    campaign_method_name(cs.cs_methods[0].cm_method), lab_rig_name(from),
	    cid);
	core_on_wake(to->pr_core);
	return 0;
}

void
lab_handover(struct probed_rig *pr)
{
	struct probed			*pd = pr->pr_pd;
	const struct core_campaign	*cp = &pr->pr_core->co_camp;
	struct probed_rig		*to[PROBED_MAX_RIGS];
	struct core_cmd			 cc;
	int				 owed[CAMPAIGN_MAX_METHODS][PROBED_MAX_RIGS];
	char				 detail[256];
	int64_t				 parent;
	int				 i, m, k = 0, next = 0, rest;

	if (pd->pd_nrigs < 2 || cp->cp_state != CORE_C_PAUSED ||
	    (parent = store_campaign_parent(pd->pd_store, cp->cp_id)) <= 0)
		return;
	for (i = 0; i < pd->pd_nrigs; i++)
		if (&pd->pd_rigs[i] != pr && lab_clear(&pd->pd_rigs[i]))
			to[k++] = &pd->pd_rigs[i];
	if (k == 0) {
		log_info("campaign %" PRId64 ": no other rig is clear; rig %s's "
		    "share waits there", cp->cp_id, lab_rig_name(pr));
		return;
	}
	/* (4): what the share still owes, per method, round the others */
	memset(owed, 0, sizeof(owed));
	for (m = 0; m < cp->cp_spec.cs_nmethods; m++)
		for (rest = cp->cp_spec.cs_repeats - cp->cp_done_of[m];
		    rest > 0; rest--)
			owed[m][next++ % k]++;
	for (m = 0; m < cp->cp_spec.cs_nmethods; m++)
		for (i = 0; i < k; i++)
			if (owed[m][i] > 0 &&
			    lab_hand(pr, to[i], parent, m, owed[m][i]) == -1) {
				log_warnx("campaign %" PRId64 ": handing over: %s",
				    parent, store_errmsg(pd->pd_store));
				return;
			}
	memset(&cc, 0, sizeof(cc));
	cc.cc_kind = CORE_CMD_STOP;
	cc.cc_campaign = cp->cp_id;
	snprintf(cc.cc_actor, sizeof(cc.cc_actor), "the lab: handed over");
	(void)core_command(pr->pr_core, &cc, detail, sizeof(detail));
}
