/*
 * topics.c -- the topic contract table and the code that turns a row into
 * a DDS topic with a reader or a writer of the right QoS.
 *
 * Every topic is reliable: commands must not be lost, and the rig's data
 * is recorded with zero loss (keep-all gives back-pressure instead of
 * dropping).  Commands are volatile so that a rig joining late never
 * executes a stale move; the rig status is transient-local so that a
 * daemon joining late learns what the rig holds at once.
 *
 * Secure mode (topics_security()): each participant carries the dds.sec.*
 * QoS properties of its side, so the daemon and an in-process simulator
 * authenticate as two identities, each held to its own grant in the
 * signed permissions (protocol-defs/security/).
 */
#include <sys/stat.h>

#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <dds/dds.h>

#include "ddsconf.h"
#include "topics.h"

/*
 * From dds/ddsi/ddsi_cdrstream.h (Cyclone 0.10, exported by libddsc), which
 * needs GNU C to include: validate, and byte-swap in place, one payload.
 */
extern const uint32_t *dds_stream_normalize_data(char *data, uint32_t *off,
    uint32_t size, bool bswap, uint32_t xcdr_version, const uint32_t *ops);

#define TOPICS_SEC_LIB	"/usr/lib/x86_64-linux-gnu/libddsc0debian/"
#define TOPICS_SEC_PATH	1024

/* The secure mode's files, by side; empty: no security. */
static char topics_sec_dir[TOPICS_SEC_PATH];

const struct topics_ent topics_tbl[TOPIC_N] = {
	/* name			type				direction	keep_all depth transient lease_ms deadline_ms */
	[TOPIC_COMMAND] = { "probe_segment_command", &probe_SegmentCommand_desc,
				TOPICS_TO_RIG,		1,	0,	0,	0,	0 },
	[TOPIC_HEARTBEAT] = { "probe_heartbeat", &probe_Heartbeat_desc,
				TOPICS_TO_RIG,		0,	1,	0,	0,	0 },
	[TOPIC_STATE] = { "probe_segment_state", &probe_SegmentState_desc,
				TOPICS_TO_DAEMON,	1,	0,	0,	250,	250 },
	[TOPIC_FORCE] = { "probe_force", &probe_ForceBatch_desc,
				TOPICS_TO_DAEMON,	1,	0,	0,	250,	250 },
	[TOPIC_DISP] = { "probe_displacement", &probe_DisplacementField_desc,
				TOPICS_TO_DAEMON,	1,	0,	0,	250,	250 },
	[TOPIC_STATUS] = { "probe_rig_status", &probe_RigStatus_desc,
				TOPICS_TO_DAEMON,	0,	1,	1,	250,	0 },
};

dds_qos_t *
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
	/*
	 * A rig in real time writes state, force and displacement at least
	 * every 100 ms: a 250 ms deadline catches one that went quiet.  (A
	 * simulator in lock-step is quiet whenever the daemon grants nothing;
	 * the daemon heeds a missed deadline only from a free-running rig.)
	 */
	if (te->te_deadline_ms > 0)
		dds_qset_deadline(q, DDS_MSECS(te->te_deadline_ms));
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
topics_security(const char *dir, char *err, size_t errlen)
{
	static const char *const files[] = {
		"ca.pem", "governance.p7s", "permissions.p7s",
		"daemon/cert.pem", "daemon/key.pem",
		"rig/cert.pem", "rig/key.pem", NULL
	};
	struct stat	 sb;
	char		 path[TOPICS_SEC_PATH + 32];
	int		 i, sides = 0;

	topics_sec_dir[0] = '\0';
	if (dir == NULL)
		return 0;
	if (*dir != '/' || strlen(dir) >= TOPICS_SEC_PATH ||
	    strpbrk(dir, "<>&\"'") != NULL) {
		snprintf(err, errlen, "dds security: %s: an absolute path "
		    "without XML specials, please", dir);
		return -1;
	}
	for (i = 0; files[i] != NULL; i++) {
		snprintf(path, sizeof(path), "%s/%s", dir, files[i]);
		if (stat(path, &sb) == 0) {
			if (strchr(files[i], '/') != NULL)
				sides++;
			continue;
		}
		/* one side's identity is enough: a rig host has no daemon key */
		if (strchr(files[i], '/') != NULL)
			continue;
		snprintf(err, errlen, "dds security: %s: missing (run "
		    "protocol-defs/security/mkcerts %s)", path, dir);
		return -1;
	}
	if (sides < 2) {
		snprintf(err, errlen, "dds security: %s: neither daemon/ nor "
		    "rig/ holds cert.pem and key.pem", dir);
		return -1;
	}
	snprintf(topics_sec_dir, sizeof(topics_sec_dir), "%s", dir);
	return 0;
}

dds_qos_t *
topics_sec_qos(enum topics_side side)
{
	static const char *const libs[][4] = {
		{ "auth", "libdds_security_auth.so", "init_authentication",
		    "finalize_authentication" },
		{ "access", "libdds_security_ac.so", "init_access_control",
		    "finalize_access_control" },
		{ "crypto", "libdds_security_crypto.so", "init_crypto",
		    "finalize_crypto" },
	};
	const char	*who = side == TOPICS_SIDE_DAEMON ? "daemon" : "rig";
	dds_qos_t	*q;
	char		 name[64], val[TOPICS_SEC_PATH + 64];
	size_t		 i;

	if (topics_sec_dir[0] == '\0' || (q = dds_create_qos()) == NULL)
		return NULL;
	for (i = 0; i < sizeof(libs) / sizeof(libs[0]); i++) {
		snprintf(name, sizeof(name), "dds.sec.%s.library.path", libs[i][0]);
		snprintf(val, sizeof(val), "%s%s", TOPICS_SEC_LIB, libs[i][1]);
		dds_qset_prop(q, name, val);
		snprintf(name, sizeof(name), "dds.sec.%s.library.init", libs[i][0]);
		dds_qset_prop(q, name, libs[i][2]);
		snprintf(name, sizeof(name), "dds.sec.%s.library.finalize",
		    libs[i][0]);
		dds_qset_prop(q, name, libs[i][3]);
	}
	snprintf(val, sizeof(val), "file:%s/ca.pem", topics_sec_dir);
	dds_qset_prop(q, "dds.sec.auth.identity_ca", val);
	dds_qset_prop(q, "dds.sec.access.permissions_ca", val);
	snprintf(val, sizeof(val), "file:%s/%s/cert.pem", topics_sec_dir, who);
	dds_qset_prop(q, "dds.sec.auth.identity_certificate", val);
	snprintf(val, sizeof(val), "file:%s/%s/key.pem", topics_sec_dir, who);
	dds_qset_prop(q, "dds.sec.auth.private_key", val);
	snprintf(val, sizeof(val), "file:%s/governance.p7s", topics_sec_dir);
	dds_qset_prop(q, "dds.sec.access.governance", val);
	snprintf(val, sizeof(val), "file:%s/permissions.p7s", topics_sec_dir);
	dds_qset_prop(q, "dds.sec.access.permissions", val);
	return q;
}

int
topics_cdr_check(const dds_topic_descriptor_t *desc, void *buf, size_t len)
{
	const unsigned char	*p = buf;
	uint32_t		 off = 0;
	int			 bswap;

	/* RTPS encapsulation: 0x0000 CDR_BE, 0x0001 CDR_LE, then options */
	if (len < 4 || len - 4 > UINT32_MAX - 16 || p[0] != 0 || p[1] > 1)
		return -1;
	bswap = (p[1] == 1) != (__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__);
	if (dds_stream_normalize_data((char *)buf + 4, &off,
	    (uint32_t)(len - 4), bswap != 0, 1, desc->m_ops) == NULL)
		return -1;
	return off <= len - 4 ? 0 : -1;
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
	if (topics_sec_dir[0] != '\0' && (q = topics_sec_qos(side)) == NULL) {
		snprintf(err, errlen, "dds: out of memory");
		goto fail;
	}
	ts->ts_participant = dds_create_participant(domain, q, NULL);
	if (q != NULL)
		dds_delete_qos(q);
	q = NULL;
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
