/*
 * topics.c -- the topic contract table and the code that turns a row into
 * a DDS topic with a reader or a writer of the right QoS.
 *
 * Every topic is reliable: commands must not be lost, and the rig's data
 * is recorded with zero loss (keep-all gives back-pressure instead of
 * dropping).  Commands are volatile so that a rig joining late never
 * executes a stale move; the rig status is transient-local so that a
 * daemon joining late learns what the rig holds at once.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <dds/dds.h>

#include "ddsconf.h"
#include "topics.h"

const struct topics_ent topics_tbl[TOPIC_N] = {
	/* name			type				direction	keep_all depth transient lease_ms */
	[TOPIC_COMMAND] = { "probe_segment_command", &probe_SegmentCommand_desc,
				TOPICS_TO_RIG,		1,	0,	0,	0 },
	[TOPIC_HEARTBEAT] = { "probe_heartbeat", &probe_Heartbeat_desc,
				TOPICS_TO_RIG,		0,	1,	0,	0 },
	[TOPIC_STATE] = { "probe_segment_state", &probe_SegmentState_desc,
				TOPICS_TO_DAEMON,	1,	0,	0,	250 },
	[TOPIC_FORCE] = { "probe_force", &probe_ForceBatch_desc,
				TOPICS_TO_DAEMON,	1,	0,	0,	250 },
	[TOPIC_DISP] = { "probe_displacement", &probe_DisplacementField_desc,
				TOPICS_TO_DAEMON,	1,	0,	0,	250 },
	[TOPIC_STATUS] = { "probe_rig_status", &probe_RigStatus_desc,
				TOPICS_TO_DAEMON,	0,	1,	1,	250 },
};

static dds_qos_t *
topics_qos(const struct topics_ent *te)
{
	dds_qos_t	*q;

	if ((q = dds_create_qos()) == NULL)
		return NULL;
	dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
	if (te->te_keep_all)
		dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
	else
		dds_qset_history(q, DDS_HISTORY_KEEP_LAST, te->te_depth);
	dds_qset_durability(q, te->te_transient_local ?
	    DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
	if (te->te_liveliness_ms > 0)
		dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC,
		    DDS_MSECS(te->te_liveliness_ms));
	return q;
}

/*
 * Join the domain once per process.  With CYCLONEDDS_URI set the library
 * reads that configuration itself; otherwise create the domain from the
 * shipped XML.  A second call (the daemon and the built-in simulator in one
 * process) finds the domain there already, which is fine.
 */
static void
topics_domain(uint32_t domain)
{
	const char	*uri = getenv("CYCLONEDDS_URI");

	if (uri != NULL && *uri != '\0')
		return;
	(void)dds_create_domain(domain, ddsconf_xml);
}

int
topics_open(struct topics_set *ts, uint32_t domain, enum topics_side side,
    char *err, size_t errlen)
{
	const struct topics_ent	*te;
	dds_qos_t		*q = NULL;
	dds_entity_t		 e;
	int			 i, write;

	memset(ts, 0, sizeof(*ts));
	topics_domain(domain);
	ts->ts_participant = dds_create_participant(domain, NULL, NULL);
	if (ts->ts_participant < 0) {
		snprintf(err, errlen, "dds: create participant in domain %u: %s",
		    domain, dds_strretcode(ts->ts_participant));
		ts->ts_participant = 0;
		goto fail;
	}
	for (i = 0; i < TOPIC_N; i++) {
		te = &topics_tbl[i];
		if ((q = topics_qos(te)) == NULL) {
			snprintf(err, errlen, "dds: out of memory");
			goto fail;
		}
		e = dds_create_topic(ts->ts_participant, te->te_desc,
		    te->te_name, q, NULL);
		if (e < 0) {
			snprintf(err, errlen, "dds: create topic %s: %s",
			    te->te_name, dds_strretcode(e));
			goto fail;
		}
		ts->ts_topic[i] = e;
		write = (side == TOPICS_SIDE_DAEMON) == (te->te_dir ==
		    TOPICS_TO_RIG);
		if (write) {
			e = dds_create_writer(ts->ts_participant, e, q, NULL);
			if (e >= 0)
				e = dds_set_status_mask(e,
				    DDS_PUBLICATION_MATCHED_STATUS) < 0 ? -1 : e;
		} else
			e = dds_create_reader(ts->ts_participant, e, q, NULL);
		if (e < 0) {
			snprintf(err, errlen, "dds: create %s for %s: %s",
			    write ? "writer" : "reader", te->te_name,
			    dds_strretcode(e));
			goto fail;
		}
		if (write)
			ts->ts_writer[i] = e;
		else
			ts->ts_reader[i] = e;
		dds_delete_qos(q);
		q = NULL;
	}
	return 0;
fail:
	if (q != NULL)
		dds_delete_qos(q);
	topics_close(ts);
	return -1;
}

int
topics_wait_matched(const struct topics_set *ts, dds_duration_t timeout)
{
	dds_publication_matched_status_t	 st;
	dds_time_t				 until;
	int					 i, ok;

	until = dds_time() + timeout;
	for (;;) {
		ok = 1;
		for (i = 0; i < TOPIC_N; i++) {
			if (ts->ts_writer[i] == 0)
				continue;
			if (dds_get_publication_matched_status(ts->ts_writer[i],
			    &st) < 0 || st.current_count == 0)
				ok = 0;
		}
		if (ok)
			return 0;
		if (dds_time() >= until)
			return -1;
		dds_sleepfor(DDS_MSECS(5));
	}
}

void
topics_close(struct topics_set *ts)
{
	if (ts->ts_participant > 0)
		(void)dds_delete(ts->ts_participant);
	memset(ts, 0, sizeof(*ts));
}
