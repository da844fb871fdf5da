/*
 * rig.c -- the daemon side of the topic contract: a participant, readers
 * with read conditions on one waitset, writers for commands and heartbeats.
 *
 * Owns struct rig.  Used by the main loop's thread only, except rig_wake().
 * Samples are taken from the read conditions as loans and returned before
 * rig_wait() returns; callbacks must copy what they keep.
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

#include "ids.h"
#include "log.h"
#include "rig.h"
#include "topics.h"

#define RIG_TAKE_MAX	64
#define RIG_WRITERS	16	/* writer GUIDs remembered */

/* A publication handle and its writer's GUID in hex. */
struct rig_writer {
	dds_instance_handle_t	rw_handle;
	char			rw_guid[33];
};

struct rig {
	struct topics_set	rg_ts;
	dds_entity_t		rg_ws;
	dds_entity_t		rg_rc[TOPIC_N];
	dds_entity_t		rg_gc;
	uint64_t		rg_session;	/* random, per daemon start */
	uint64_t		rg_incarnation;	/* of the rig we talk to */
	uint64_t		rg_cmd_id;	/* last sent */
	uint64_t		rg_hb_seq;
	int			rg_fixed_id;	/* rig id given, not learnt */
	char			rg_id[33];
	struct rig_writer	rg_writers[RIG_WRITERS];
	unsigned int		rg_nwriters;	/* total ever cached (ring) */
	unsigned int		rg_alive;	/* alive writers of SegmentState */
	uint64_t		rg_foreign[TOPIC_N];	/* samples refused, per topic */
	uint64_t		rg_invalid[TOPIC_N];	/* malformed samples refused */
	unsigned char		rg_cdr[65536];		/* a sample's CDR, for checking */
	char			rg_foreign_id[TOPIC_N][33];	/* the last refused id */
};

int
rig_open(struct rig **out, uint32_t domain, const char *id, char *err,
    size_t errlen)
{
	static const enum topics_id rd[] = {
		TOPIC_FORCE, TOPIC_DISP, TOPIC_STATE, TOPIC_STATUS
	};
	struct rig	*rg;
	dds_return_t	 rc;
	size_t		 i;

	*out = NULL;
	if ((rg = calloc(1, sizeof(*rg))) == NULL) {
		snprintf(err, errlen, "rig: out of memory");
		return -1;
	}
	snprintf(rg->rg_id, sizeof(rg->rg_id), "%s", id != NULL ? id : "");
	rg->rg_fixed_id = rg->rg_id[0] != '\0';
	rg->rg_session = ids_random();
	if (topics_open(&rg->rg_ts, domain, TOPICS_SIDE_DAEMON, err,
	    errlen) == -1)
		goto fail;
	if ((rg->rg_ws = dds_create_waitset(rg->rg_ts.ts_participant)) < 0 ||
	    (rg->rg_gc = dds_create_guardcondition(
	    rg->rg_ts.ts_participant)) < 0) {
		snprintf(err, errlen, "rig: create waitset: %s",
		    dds_strretcode(rg->rg_ws < 0 ? rg->rg_ws : rg->rg_gc));
		goto fail;
	}
	if ((rc = dds_waitset_attach(rg->rg_ws, rg->rg_gc, -1)) < 0) {
		snprintf(err, errlen, "rig: attach: %s", dds_strretcode(rc));
		goto fail;
	}
	/*
	 * Liveliness of the rig's state writer, and missed deadlines of its
	 * state and force, wake the waitset too.
	 */
	if ((rc = dds_set_status_mask(rg->rg_ts.ts_reader[TOPIC_STATE],
	    DDS_LIVELINESS_CHANGED_STATUS |
	    DDS_REQUESTED_DEADLINE_MISSED_STATUS)) < 0 ||
	    (rc = dds_waitset_attach(rg->rg_ws,
	    rg->rg_ts.ts_reader[TOPIC_STATE], -2)) < 0 ||
	    (rc = dds_set_status_mask(rg->rg_ts.ts_reader[TOPIC_FORCE],
	    DDS_REQUESTED_DEADLINE_MISSED_STATUS)) < 0 ||
	    (rc = dds_waitset_attach(rg->rg_ws,
	    rg->rg_ts.ts_reader[TOPIC_FORCE], -3)) < 0) {
		snprintf(err, errlen, "rig: liveliness status: %s",
		    dds_strretcode(rc));
		goto fail;
	}
	for (i = 0; i < sizeof(rd) / sizeof(rd[0]); i++) {
		rg->rg_rc[rd[i]] = dds_create_readcondition(
		    rg->rg_ts.ts_reader[rd[i]], DDS_ANY_STATE);
		if (rg->rg_rc[rd[i]] < 0 || (rc = dds_waitset_attach(rg->rg_ws,
		    rg->rg_rc[rd[i]], (dds_attach_t)rd[i])) < 0) {
			snprintf(err, errlen, "rig: read condition for %s: %s",
			    topics_tbl[rd[i]].te_name,
			    dds_strretcode(rg->rg_rc[rd[i]]));
			goto fail;
		}
	}
	*out = rg;
	return 0;
fail:
	rig_close(rg);
	return -1;
}

void
rig_close(struct rig *rg)
{
	if (rg == NULL)
		return;
	topics_close(&rg->rg_ts);
	free(rg);
}

const char *
rig_id(const struct rig *rg)
{
	return rg->rg_id;
}

void
rig_wake(struct rig *rg)
{
	if (rg != NULL)		/* no rig link yet: the loop polls */
		(void)dds_set_guardcondition(rg->rg_gc, true);
}

/* A sample that failed its check: refused, and said once per 1000. */
static void
rig_invalid(struct rig *rg, enum topics_id t, const char *why,
    const struct rig_cb *cb, void *arg)
{
	uint64_t	n = ++rg->rg_invalid[t];

	if (n % 1000 != 1)
		return;
	log_warnx("rig: a %s sample on %s refused (%llu so far)", why,
	    topics_tbl[t].te_name, (unsigned long long)n);
	if (cb->rc_invalid != NULL)
		cb->rc_invalid(arg, topics_tbl[t].te_name, why, n);
}

/*
 * Is this sample from our rig?  Learns the id from the first status.  A
 * sample of another rig is refused, and said (rc_foreign).
 */
static int
rig_ours(struct rig *rg, const char *id, enum topics_id t,
    const struct rig_cb *cb, void *arg)
{
	uint64_t	n;

	if (rg->rg_id[0] == '\0' && !rg->rg_fixed_id &&
	    t == TOPIC_STATUS) {
		snprintf(rg->rg_id, sizeof(rg->rg_id), "%s", id);
		log_info("rig: talking to rig \"%s\"", rg->rg_id);
	}
	if (strcmp(id, rg->rg_id) == 0)
		return 1;
	if (rg->rg_id[0] == '\0')
		return 0;	/* no rig chosen yet: nothing to refuse */
	n = ++rg->rg_foreign[t];
	if (strcmp(rg->rg_foreign_id[t], id) != 0 || n % 1000 == 1) {
		snprintf(rg->rg_foreign_id[t], sizeof(rg->rg_foreign_id[t]),
		    "%s", id);
		if (cb->rc_foreign != NULL)
			cb->rc_foreign(arg, topics_tbl[t].te_name, id, n);
	}
	return 0;
}

/* The GUID of the writer of a sample, from the reader's matched writers. */
static const char *
rig_writer_guid(struct rig *rg, dds_entity_t reader, dds_instance_handle_t h)
{
	dds_builtintopic_endpoint_t	*ep;
	struct rig_writer		*w;
	unsigned int			 i, n;

	n = rg->rg_nwriters < RIG_WRITERS ? rg->rg_nwriters : RIG_WRITERS;
	for (i = 0; i < n; i++)
		if (rg->rg_writers[i].rw_handle == h)
			return rg->rg_writers[i].rw_guid;
	w = &rg->rg_writers[rg->rg_nwriters++ % RIG_WRITERS];
	w->rw_handle = h;
	snprintf(w->rw_guid, sizeof(w->rw_guid), "unknown");
	if ((ep = dds_get_matched_publication_data(reader, h)) != NULL) {
		for (i = 0; i < 16; i++)
			snprintf(w->rw_guid + 2 * i, 3, "%02x", ep->key.v[i]);
		dds_builtintopic_free_endpoint(ep);
	}
	return w->rw_guid;
}

/* Hand one valid, decoded sample to its callback. */
static void
rig_dispatch(struct rig *rg, enum topics_id t, const void *sample,
    const dds_sample_info_t *info, const struct rig_cb *cb, void *arg,
    struct rig_src *src)
{
	switch (t) {
	case TOPIC_FORCE: {
		const probe_ForceBatch *fb = sample;

		if (!rig_ours(rg, fb->rig_id, t, cb, arg) || cb->rc_force == NULL)
			break;
		src->rs_rig_id = fb->rig_id;
		src->rs_writer = rig_writer_guid(rg, rg->rg_ts.ts_reader[t],
		    info->publication_handle);
		cb->rc_force(arg, fb->samples._buffer, fb->samples._length, src);
		break;
	}
	case TOPIC_DISP: {
		const probe_DisplacementField *df = sample;

		if (!rig_ours(rg, df->rig_id, t, cb, arg) || cb->rc_disp == NULL)
			break;
		src->rs_rig_id = df->rig_id;
		src->rs_writer = rig_writer_guid(rg, rg->rg_ts.ts_reader[t],
		    info->publication_handle);
		cb->rc_disp(arg, df, src);
		break;
	}
	case TOPIC_STATE: {
		const probe_SegmentState *ss = sample;

		if (rig_ours(rg, ss->rig_id, t, cb, arg) && cb->rc_state != NULL)
			cb->rc_state(arg, ss);
		break;
	}
	case TOPIC_STATUS: {
		const probe_RigStatus *rs = sample;

		if (!rig_ours(rg, rs->rig_id, t, cb, arg) || cb->rc_status == NULL)
			break;
		src->rs_rig_id = rs->rig_id;
		src->rs_writer = rig_writer_guid(rg, rg->rg_ts.ts_reader[t],
		    info->publication_handle);
		cb->rc_status(arg, rs, src);
		break;
	}
	default:
		break;
	}
}

/*
 * Take and dispatch everything on one topic.  Samples are taken in their
 * serialized form and checked (topics_cdr_check(): Cyclone 0.10.2's own
 * check lets a short XCDR2 sample through, whose decoding then reads past
 * the received data) before they are decoded; a sample that fails is
 * refused and said (rc_invalid).
 */
static int
rig_take_topic(struct rig *rg, enum topics_id t, const struct rig_cb *cb,
    void *arg)
{
	const dds_topic_descriptor_t	*desc = topics_tbl[t].te_desc;
	struct ddsi_serdata		*sd[RIG_TAKE_MAX];
	dds_sample_info_t		 info[RIG_TAKE_MAX];
	struct rig_src			 src;
	uint32_t			 size;
	void				*sample;
	int				 n, i, total = 0;

	src.rs_rx_ns = dds_time();
	if ((sample = calloc(1, desc->m_size)) == NULL)
		return -1;
	do {
		n = dds_takecdr(rg->rg_rc[t], sd, RIG_TAKE_MAX, info,
		    DDS_ANY_STATE);
		if (n < 0) {
			log_warnx("rig: take %s: %s", topics_tbl[t].te_name,
			    dds_strretcode(n));
			free(sample);
			return -1;
		}
		for (i = 0; i < n; i++) {
			if (!info[i].valid_data) {
				ddsi_serdata_unref(sd[i]);
				continue;
			}
			size = ddsi_serdata_size(sd[i]);
			if (size > sizeof(rg->rg_cdr)) {
				rig_invalid(rg, t, "too large", cb, arg);
				ddsi_serdata_unref(sd[i]);
				continue;
			}
			ddsi_serdata_to_ser(sd[i], 0, size, rg->rg_cdr);
			if (topics_cdr_check(desc, rg->rg_cdr, size) == -1 ||
			    !ddsi_serdata_to_sample(sd[i], sample, NULL, NULL)) {
				rig_invalid(rg, t, "malformed", cb, arg);
				ddsi_serdata_unref(sd[i]);
				continue;
			}
			rig_dispatch(rg, t, sample, &info[i], cb, arg, &src);
			dds_sample_free(sample, desc, DDS_FREE_CONTENTS);
			ddsi_serdata_unref(sd[i]);
			total++;
		}
	} while (n == RIG_TAKE_MAX);
	free(sample);
	return total;
}

int
rig_wait(struct rig *rg, dds_duration_t timeout, const struct rig_cb *cb,
    void *arg)
{
	static const enum topics_id order[] = {
		TOPIC_STATUS, TOPIC_FORCE, TOPIC_DISP, TOPIC_STATE
	};
	dds_attach_t	trig[TOPIC_N + 1];
	bool		woken;
	size_t		i;
	int		n, total = 0;

	n = dds_waitset_wait(rg->rg_ws, trig, TOPIC_N + 1, timeout);
	if (n < 0) {
		log_warnx("rig: wait: %s", dds_strretcode(n));
		return -1;
	}
	(void)dds_take_guardcondition(rg->rg_gc, &woken);
	{
		dds_liveliness_changed_status_t	ls;

		if (dds_get_liveliness_changed_status(
		    rg->rg_ts.ts_reader[TOPIC_STATE], &ls) == 0 &&
		    ls.alive_count != rg->rg_alive) {
			rg->rg_alive = ls.alive_count;
			if (cb->rc_liveliness != NULL)
				cb->rc_liveliness(arg, ls.alive_count);
		}
	}
	for (i = 0; i < 2; i++) {
		dds_requested_deadline_missed_status_t	ds;
		enum topics_id				dt = i ? TOPIC_FORCE :
							    TOPIC_STATE;

		if (dds_get_requested_deadline_missed_status(
		    rg->rg_ts.ts_reader[dt], &ds) == 0 &&
		    ds.total_count_change > 0 && cb->rc_deadline != NULL)
			cb->rc_deadline(arg, topics_tbl[dt].te_name);
	}
	for (i = 0; i < sizeof(order) / sizeof(order[0]); i++) {
		if ((n = rig_take_topic(rg, order[i], cb, arg)) == -1)
			return -1;
		total += n;
	}
	return total;
}

/* Send c with id cmd_id (0: the next after the last one sent). */
static uint64_t
rig_send(struct rig *rg, probe_SegmentCommand *c, uint64_t cmd_id)
{
	dds_return_t	rc;

	snprintf(c->rig_id, sizeof(c->rig_id), "%s", rg->rg_id);
	c->session = rg->rg_session;
	c->rig_incarnation = rg->rg_incarnation;
	c->cmd_id = cmd_id != 0 ? cmd_id : rg->rg_cmd_id + 1;
	if ((rc = dds_write(rg->rg_ts.ts_writer[TOPIC_COMMAND], c)) < 0) {
		log_warnx("rig: write command: %s", dds_strretcode(rc));
		return 0;
	}
	if (c->cmd_id > rg->rg_cmd_id)
		rg->rg_cmd_id = c->cmd_id;
	return c->cmd_id;
}

uint64_t
rig_move(struct rig *rg, uint64_t cmd_id, int seg, double target_mm,
    double speed_mm_s, uint64_t after_cmd_id)
{
	probe_SegmentCommand	c;

	memset(&c, 0, sizeof(c));
	c.kind = probe_CMD_MOVE;
	c.segment = (int16_t)seg;
	c.target_mm = target_mm;
	c.speed_mm_s = speed_mm_s;
	c.after_cmd_id = after_cmd_id;
	return rig_send(rg, &c, cmd_id);
}

/* A command with no move in it: stop-all, new sample, acknowledge. */
static uint64_t
rig_plain(struct rig *rg, uint64_t cmd_id, probe_CommandKind kind)
{
	probe_SegmentCommand	c;

	memset(&c, 0, sizeof(c));
	c.kind = kind;
	c.segment = probe_SEG_ALL;
	return rig_send(rg, &c, cmd_id);
}

uint64_t
rig_stop_all(struct rig *rg, uint64_t cmd_id)
{
	return rig_plain(rg, cmd_id, probe_CMD_STOP_ALL);
}

uint64_t
rig_ack_safety(struct rig *rg, uint64_t cmd_id)
{
	return rig_plain(rg, cmd_id, probe_CMD_ACK_SAFETY);
}

uint64_t
rig_retract(struct rig *rg, uint64_t cmd_id)
{
	return rig_plain(rg, cmd_id, probe_CMD_RETRACT);
}

uint64_t
rig_new_sample(struct rig *rg, uint64_t cmd_id)
{
	return rig_plain(rg, cmd_id, probe_CMD_NEW_SAMPLE);
}

int
rig_heartbeat(struct rig *rg, int64_t grant_until_ns)
{
	probe_Heartbeat	hb;
	dds_return_t	rc;

	memset(&hb, 0, sizeof(hb));
	snprintf(hb.rig_id, sizeof(hb.rig_id), "%s", rg->rg_id);
	hb.session = rg->rg_session;
	hb.rig_incarnation = rg->rg_incarnation;
	hb.seq = ++rg->rg_hb_seq;
	hb.last_cmd_id = rg->rg_cmd_id;
	hb.grant_until_ns = grant_until_ns;
	hb.watchdog_ms = 1000;
	if ((rc = dds_write(rg->rg_ts.ts_writer[TOPIC_HEARTBEAT], &hb)) < 0) {
		log_warnx("rig: write heartbeat: %s", dds_strretcode(rc));
		return -1;
	}
	return 0;
}

void
rig_set_incarnation(struct rig *rg, uint64_t incarnation)
{
	rg->rg_incarnation = incarnation;
}

uint64_t
rig_session(const struct rig *rg)
{
	return rg->rg_session;
}

uint64_t
rig_last_cmd_id(const struct rig *rg)
{
	return rg->rg_cmd_id;
}

int
rig_wait_matched(const struct rig *rg, dds_duration_t timeout)
{
	return topics_wait_matched(&rg->rg_ts, timeout);
}
