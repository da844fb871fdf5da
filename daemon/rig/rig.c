/*
 * rig.c -- the daemon side of the topic contract for one rig: a
 * participant, readers with read conditions on one waitset, writers for
 * commands and heartbeats, all in the rig's partition (probed.rig.<id>);
 * and the scan that finds the rigs on a domain (struct rig_scan).
 *
 * Owns struct rig and struct rig_scan; nothing here is global, so any
 * number of each may live in one process.  A struct rig is used by one
 * thread, except rig_wake().  Samples are taken from the read conditions
 * as loans and returned before rig_wait() returns; callbacks must copy
 * what they keep.
 *
 * Design notes:
 * (1) One participant per struct rig (and one per scan).  A rig link is
 *     then whole by itself: opening, closing or reopening one touches no
 *     other, and nothing needs a reference count or a registry.  The cost
 *     is one more participant in discovery per rig (and, in secure mode,
 *     one more authentication handshake with each peer), paid once at
 *     start.  In secure mode every daemon-side participant carries the
 *     same identity, the daemon's (Cyclone 0.10 refuses a second identity
 *     in one process: see probed.c on --sim), and several links to rigs of
 *     their own identities work side by side.
 * (2) The waitset and the wake-up guard condition belong to the library
 *     (DDS_CYCLONEDDS_HANDLE), not to the participant, so they are there
 *     before the link's topics and outlive them.  With rig id "" the scan
 *     runs on the link's own participant, and the topics are made on it
 *     once the scan has found a rig (rig_wait()): no participant comes and
 *     goes in discovery at that moment.
 * (3) The scan reads DCPSPublication, the built-in topic of every writer
 *     on the domain: a rig is there while a probe_rig_status writer sits in
 *     its partition.  Partitions, not sample contents, are what the grants
 *     bind (protocol-defs/README.md, "Security"), so a rig that writes
 *     another's id in its own partition adds nothing to the scan.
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
#define RIG_SCAN_MAX	1024	/* writers on the domain read per poll */

/* Attach values on the waitset besides the topics' (enum topics_id). */
#define RIG_AT_WAKE	(-1)
#define RIG_AT_STATE	(-2)
#define RIG_AT_FORCE	(-3)
#define RIG_AT_SCAN	(-4)

struct rig_scan {
	dds_entity_t		 sc_participant;
	int			 sc_own;	/* the participant is the scan's */
	dds_entity_t		 sc_reader;	/* DCPSPublication */
	dds_entity_t		 sc_rc;		/* its read condition */
	dds_sample_info_t	*sc_info;	/* RIG_SCAN_MAX */
	void			**sc_buf;	/* RIG_SCAN_MAX loans */
};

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
	uint32_t		rg_domain;
	int			rg_bound;	/* rg_ts open in rg_id's partition */
	struct rig_scan		*rg_scan;	/* rig id "": finding the first */
	dds_entity_t		 rg_pp;		/* its participant, until bound */
	char			rg_id[33];
	struct rig_writer	rg_writers[RIG_WRITERS];
	unsigned int		rg_nwriters;	/* total ever cached (ring) */
	unsigned int		rg_alive;	/* alive writers of SegmentState */
	uint64_t		rg_foreign[TOPIC_N];	/* samples refused, per topic */
	uint64_t		rg_invalid[TOPIC_N];	/* malformed samples refused */
	unsigned char		rg_cdr[65536];		/* a sample's CDR, for checking */
	char			rg_foreign_id[TOPIC_N][33];	/* the last refused id */
};

/* A scan on participant pp; own: the scan deletes pp at close. */
static int
rig_scan_init(struct rig_scan **out, dds_entity_t pp, int own, char *err,
    size_t errlen)
{
	struct rig_scan	*sc;

	*out = NULL;
	if ((sc = calloc(1, sizeof(*sc))) == NULL ||
	    (sc->sc_info = calloc(RIG_SCAN_MAX, sizeof(*sc->sc_info))) == NULL ||
	    (sc->sc_buf = calloc(RIG_SCAN_MAX, sizeof(*sc->sc_buf))) == NULL) {
		snprintf(err, errlen, "rig scan: out of memory");
		if (own)
			(void)dds_delete(pp);
		goto fail;
	}
	sc->sc_participant = pp;
	sc->sc_own = own;
	if ((sc->sc_reader = dds_create_reader(sc->sc_participant,
	    DDS_BUILTIN_TOPIC_DCPSPUBLICATION, NULL, NULL)) < 0 ||
	    (sc->sc_rc = dds_create_readcondition(sc->sc_reader,
	    DDS_ANY_STATE)) < 0) {
		snprintf(err, errlen, "rig scan: DCPSPublication reader: %s",
		    dds_strretcode(sc->sc_reader < 0 ? sc->sc_reader :
		    sc->sc_rc));
		goto fail;
	}
	*out = sc;
	return 0;
fail:
	rig_scan_close(sc);
	return -1;
}

int
rig_scan_open(struct rig_scan **out, uint32_t domain, char *err,
    size_t errlen)
{
	dds_entity_t	pp;

	*out = NULL;
	if ((pp = topics_participant(domain, TOPICS_SIDE_DAEMON, NULL, err,
	    errlen)) < 0)
		return -1;
	return rig_scan_init(out, pp, 1, err, errlen);
}

dds_entity_t
rig_scan_condition(const struct rig_scan *sc)
{
	return sc->sc_rc;
}

/* The rig id of a writer's partition list, if it names exactly one rig. */
static int
rig_scan_id(const dds_builtintopic_endpoint_t *ep, char id[33])
{
	static const char	 pre[] = TOPICS_PARTITION_PREFIX;
	char			**ps = NULL;
	uint32_t		 n = 0, i;
	int			 ok = 0;

	if (strcmp(ep->topic_name, topics_tbl[TOPIC_STATUS].te_name) != 0 ||
	    !dds_qget_partition(ep->qos, &n, &ps))
		return 0;
	if (n == 1 && strncmp(ps[0], pre, sizeof(pre) - 1) == 0 &&
	    topics_rig_id_ok(ps[0] + sizeof(pre) - 1)) {
		snprintf(id, 33, "%s", ps[0] + sizeof(pre) - 1);
		ok = 1;
	}
	for (i = 0; i < n; i++)
		dds_free(ps[i]);
	dds_free(ps);
	return ok;
}

static int
rig_scan_cmp(const void *a, const void *b)
{
	return strcmp(a, b);
}

int
rig_scan_poll(struct rig_scan *sc, char ids[][33], int max)
{
	const uint32_t	gone = DDS_ANY_SAMPLE_STATE | DDS_ANY_VIEW_STATE |
			    DDS_NOT_ALIVE_DISPOSED_INSTANCE_STATE |
			    DDS_NOT_ALIVE_NO_WRITERS_INSTANCE_STATE;
	const uint32_t	alive = DDS_ANY_SAMPLE_STATE | DDS_ANY_VIEW_STATE |
			    DDS_ALIVE_INSTANCE_STATE;
	char		id[33];
	int		n, i, j, count = 0;

	/* writers that are gone: drop them, then read those that are there */
	do {
		sc->sc_buf[0] = NULL;
		n = dds_take_mask(sc->sc_reader, sc->sc_buf, sc->sc_info,
		    RIG_SCAN_MAX, RIG_SCAN_MAX, gone);
		if (n > 0)
			(void)dds_return_loan(sc->sc_reader, sc->sc_buf, n);
	} while (n == RIG_SCAN_MAX);
	sc->sc_buf[0] = NULL;
	if (n < 0 || (n = dds_read_mask(sc->sc_reader, sc->sc_buf,
	    sc->sc_info, RIG_SCAN_MAX, RIG_SCAN_MAX, alive)) < 0) {
		log_warnx("rig scan: read: %s", dds_strretcode(n));
		return -1;
	}
	for (i = 0; i < n; i++) {
		if (!sc->sc_info[i].valid_data ||
		    !rig_scan_id(sc->sc_buf[i], id))
			continue;
		for (j = 0; j < count; j++)
			if (strcmp(ids[j], id) == 0)
				break;
		if (j == count && count < max)
			snprintf(ids[count++], 33, "%s", id);
	}
	if (n > 0)
		(void)dds_return_loan(sc->sc_reader, sc->sc_buf, n);
	qsort(ids, (size_t)count, sizeof(ids[0]), rig_scan_cmp);
	return count;
}

void
rig_scan_close(struct rig_scan *sc)
{
	if (sc == NULL)
		return;
	if (sc->sc_own && sc->sc_participant > 0)
		(void)dds_delete(sc->sc_participant);
	else if (sc->sc_reader > 0)
		(void)dds_delete(sc->sc_reader);	/* and its condition */
	free(sc->sc_buf);
	free(sc->sc_info);
	free(sc);
}

/*
 * Open the topics in rig id's partition, on the scan's participant if
 * there is one (rg_pp, taken over), and put them on the waitset.
 */
static int
rig_bind(struct rig *rg, const char *id, char *err, size_t errlen)
{
	static const enum topics_id rd[] = {
		TOPIC_FORCE, TOPIC_DISP, TOPIC_STATE, TOPIC_STATUS
	};
	dds_return_t	rc;
	size_t		i;

	dds_entity_t	pp = rg->rg_pp;

	snprintf(rg->rg_id, sizeof(rg->rg_id), "%s", id);
	rg->rg_pp = 0;
	if ((pp > 0 ? topics_open_in(&rg->rg_ts, pp, TOPICS_SIDE_DAEMON, id,
	    err, errlen) : topics_open(&rg->rg_ts, rg->rg_domain,
	    TOPICS_SIDE_DAEMON, id, err, errlen)) == -1)
		return -1;
	/*
	 * Liveliness of the rig's state writer, and missed deadlines of its
	 * state and force, wake the waitset too.
	 */
	if ((rc = dds_set_status_mask(rg->rg_ts.ts_reader[TOPIC_STATE],
	    DDS_LIVELINESS_CHANGED_STATUS |
	    DDS_REQUESTED_DEADLINE_MISSED_STATUS)) < 0 ||
	    (rc = dds_waitset_attach(rg->rg_ws,
	    rg->rg_ts.ts_reader[TOPIC_STATE], RIG_AT_STATE)) < 0 ||
	    (rc = dds_set_status_mask(rg->rg_ts.ts_reader[TOPIC_FORCE],
	    DDS_REQUESTED_DEADLINE_MISSED_STATUS)) < 0 ||
	    (rc = dds_waitset_attach(rg->rg_ws,
	    rg->rg_ts.ts_reader[TOPIC_FORCE], RIG_AT_FORCE)) < 0) {
		snprintf(err, errlen, "rig: liveliness status: %s",
		    dds_strretcode(rc));
		return -1;
	}
	for (i = 0; i < sizeof(rd) / sizeof(rd[0]); i++) {
		rg->rg_rc[rd[i]] = dds_create_readcondition(
		    rg->rg_ts.ts_reader[rd[i]], DDS_ANY_STATE);
		if (rg->rg_rc[rd[i]] < 0 || (rc = dds_waitset_attach(rg->rg_ws,
		    rg->rg_rc[rd[i]], (dds_attach_t)rd[i])) < 0) {
			snprintf(err, errlen, "rig: read condition for %s: %s",
			    topics_tbl[rd[i]].te_name,
			    dds_strretcode(rg->rg_rc[rd[i]]));
			return -1;
		}
	}
	rg->rg_bound = 1;
	log_info("rig: talking to rig \"%s\" (partition %s%s)", rg->rg_id,
	    TOPICS_PARTITION_PREFIX, rg->rg_id);
	return 0;
}

int
rig_open(struct rig **out, uint32_t domain, const char *id, char *err,
    size_t errlen)
{
	struct rig	*rg;
	dds_return_t	 rc;

	*out = NULL;
	if ((rg = calloc(1, sizeof(*rg))) == NULL) {
		snprintf(err, errlen, "rig: out of memory");
		return -1;
	}
	rg->rg_domain = domain;
	rg->rg_session = ids_random();
	if (id != NULL && id[0] != '\0' && !topics_rig_id_ok(id)) {
		snprintf(err, errlen, "rig id \"%s\": 1 to %d characters of "
		    "A-Z a-z 0-9 _ . -, please", id, TOPICS_RIG_ID_MAX);
		goto fail;
	}
	/* (2): the library's, so that they outlive any participant */
	if ((rg->rg_ws = dds_create_waitset(DDS_CYCLONEDDS_HANDLE)) < 0 ||
	    (rg->rg_gc = dds_create_guardcondition(DDS_CYCLONEDDS_HANDLE)) < 0) {
		snprintf(err, errlen, "rig: create waitset: %s",
		    dds_strretcode(rg->rg_ws < 0 ? rg->rg_ws : rg->rg_gc));
		goto fail;
	}
	if ((rc = dds_waitset_attach(rg->rg_ws, rg->rg_gc, RIG_AT_WAKE)) < 0) {
		snprintf(err, errlen, "rig: attach: %s", dds_strretcode(rc));
		goto fail;
	}
	if (id != NULL && id[0] != '\0') {
		if (rig_bind(rg, id, err, errlen) == -1)
			goto fail;
	} else if ((rg->rg_pp = topics_participant(domain, TOPICS_SIDE_DAEMON,
	    NULL, err, errlen)) < 0 ||
	    rig_scan_init(&rg->rg_scan, rg->rg_pp, 0, err, errlen) == -1 ||
	    (rc = dds_waitset_attach(rg->rg_ws, rg->rg_scan->sc_rc,
	    RIG_AT_SCAN)) < 0) {
		if (rg->rg_pp < 0)
			rg->rg_pp = 0;
		if (rg->rg_scan != NULL)
			snprintf(err, errlen, "rig: attach the scan: %s",
			    dds_strretcode(rc));
		goto fail;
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
	if (rg->rg_scan != NULL)
		(void)dds_waitset_detach(rg->rg_ws, rg->rg_scan->sc_rc);
	rig_scan_close(rg->rg_scan);
	if (rg->rg_pp > 0)
		(void)dds_delete(rg->rg_pp);	/* not bound yet */
	topics_close(&rg->rg_ts);
	if (rg->rg_gc > 0)
		(void)dds_delete(rg->rg_gc);
	if (rg->rg_ws > 0)
		(void)dds_delete(rg->rg_ws);
	free(rg);
}

/*
 * Rig id "": once the scan shows a rig, open in its partition (the first
 * id in rig_scan_poll()'s order).  @retval 0 (bound or not yet) / -1
 */
static int
rig_find(struct rig *rg)
{
	char	ids[1][33], err[256];
	int	n;

	if ((n = rig_scan_poll(rg->rg_scan, ids, 1)) <= 0)
		return n;
	(void)dds_waitset_detach(rg->rg_ws, rg->rg_scan->sc_rc);
	rig_scan_close(rg->rg_scan);
	rg->rg_scan = NULL;
	if (rig_bind(rg, ids[0], err, sizeof(err)) == -1) {
		log_warnx("%s", err);
		return -1;
	}
	return 0;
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
 * Is this sample from our rig?  Everything on our readers comes from our
 * rig's partition; a sample of another rig id there is refused, and said
 * (rc_foreign).
 */
static int
rig_ours(struct rig *rg, const char *id, enum topics_id t,
    const struct rig_cb *cb, void *arg)
{
	uint64_t	n;

	if (strcmp(id, rg->rg_id) == 0)
		return 1;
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
	dds_attach_t	trig[TOPIC_N + 4];
	bool		woken;
	size_t		i;
	int		n, total = 0;

	n = dds_waitset_wait(rg->rg_ws, trig, TOPIC_N + 4, timeout);
	if (n < 0) {
		log_warnx("rig: wait: %s", dds_strretcode(n));
		return -1;
	}
	(void)dds_take_guardcondition(rg->rg_gc, &woken);
	if (rg->rg_scan != NULL && rig_find(rg) == -1)
		return -1;
	if (!rg->rg_bound)
		return 0;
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

	if (!rg->rg_bound)
		return 0;	/* no rig yet: nothing to command */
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

	if (!rg->rg_bound)
		return 0;	/* no rig yet: nobody to beat for */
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
	if (!rg->rg_bound)
		return -1;
	return topics_wait_matched(&rg->rg_ts, timeout);
}
