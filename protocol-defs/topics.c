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
 * Partitions: each rig's endpoints sit in "probed.rig.<rig_id>", under one
 * publisher and one subscriber that carry it, so that a rig's grant can
 * name the one partition it may use (protocol-defs/security/).
 *
 * Secure mode (topics_security()): each participant carries the dds.sec.*
 * QoS properties of its side, so the daemon and a rig authenticate as two
 * identities, each held to its own grant in the signed permissions; a rig
 * with its own identity (mkcerts --rig ID) only in its own partition.
 *
 * Network (topics_net_*()): the shipped configuration with the interface
 * and the peers replaced, for rigs on other hosts.
 *
 * The file-local configuration (the secure mode's directory, the network
 * options) is one struct, set by main() before the first participant and
 * read-only afterwards.
 */
#include <sys/stat.h>

#include <arpa/inet.h>

#include <ctype.h>
#include <dirent.h>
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

/* Set by main() through topics_security() and topics_net_*(). */
static struct {
	char	sec_dir[TOPICS_SEC_PATH];	/* empty: no security */
	char	net_iface[64];			/* empty: the shipped loopback */
	char	net_peer[TOPICS_NET_PEERS][64];
	int	net_npeers;
} topics_conf;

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

int
topics_rig_id_ok(const char *id)
{
	size_t	i;

	if (id == NULL || id[0] == '\0')
		return 0;
	for (i = 0; id[i] != '\0'; i++)
		if (i >= TOPICS_RIG_ID_MAX || !(isalnum((unsigned char)id[i]) ||
		    id[i] == '_' || id[i] == '.' || id[i] == '-'))
			return 0;
	return 1;
}

int
topics_partition(char *buf, size_t len, const char *rig_id)
{
	if (rig_id == NULL || rig_id[0] == '\0') {
		snprintf(buf, len, "%s", TOPICS_PARTITION_ANY);
		return 0;
	}
	if (!topics_rig_id_ok(rig_id))
		return -1;
	snprintf(buf, len, "%s%s", TOPICS_PARTITION_PREFIX, rig_id);
	return 0;
}

/* An address or a name for the XML: [A-Za-z0-9_.:-], 1..63 characters. */
static int
topics_net_word(const char *s)
{
	size_t	i;

	if (s == NULL || s[0] == '\0' || strlen(s) >= 64)
		return 0;
	for (i = 0; s[i] != '\0'; i++)
		if (!isalnum((unsigned char)s[i]) && strchr("_.:-", s[i]) == NULL)
			return 0;
	return 1;
}

int
topics_net_interface(const char *addr, char *err, size_t errlen)
{
	if (!topics_net_word(addr)) {
		snprintf(err, errlen, "dds interface: \"%s\": an address or an "
		    "interface name, please", addr);
		return -1;
	}
	snprintf(topics_conf.net_iface, sizeof(topics_conf.net_iface), "%s",
	    addr);
	return 0;
}

int
topics_net_peer(const char *addr, char *err, size_t errlen)
{
	if (!topics_net_word(addr)) {
		snprintf(err, errlen, "dds peer: \"%s\": an address or a host "
		    "name, please", addr);
		return -1;
	}
	if (topics_conf.net_npeers >= TOPICS_NET_PEERS) {
		snprintf(err, errlen, "dds peer: at most %d", TOPICS_NET_PEERS);
		return -1;
	}
	snprintf(topics_conf.net_peer[topics_conf.net_npeers++],
	    sizeof(topics_conf.net_peer[0]), "%s", addr);
	return 0;
}

/* Append n bytes of s to the string at *p (room checked by the caller). */
static char *
topics_put(char *p, const char *s, size_t n)
{
	memcpy(p, s, n);
	p[n] = '\0';
	return p + n;
}

char *
topics_net_xml(void)
{
	static const char iface_el[] = "<NetworkInterface address=\"127.0.0.1\"/>";
	static const char peers_open[] = "<Peers>", peers_close[] = "</Peers>";
	const char	*xml = ddsconf_xml, *ifp, *po, *pc;
	char		*out, *p, el[128];
	size_t		 size;
	int		 i;

	ifp = strstr(xml, iface_el);
	po = strstr(xml, peers_open);
	pc = po != NULL ? strstr(po, peers_close) : NULL;
	if (ifp == NULL || po == NULL || pc == NULL || ifp > po)
		return NULL;	/* cyclonedds.xml changed: say so (caller) */
	size = strlen(xml) + 128 + (size_t)(TOPICS_NET_PEERS + 1) * 128;
	if ((out = malloc(size)) == NULL)
		return NULL;
	p = topics_put(out, xml, (size_t)(ifp - xml));
	if (topics_conf.net_iface[0] == '\0')
		p = topics_put(p, iface_el, sizeof(iface_el) - 1);
	else {
		/* an address (IPv4), or else an interface name */
		struct in_addr	a;

		snprintf(el, sizeof(el), "<NetworkInterface %s=\"%s\"/>",
		    inet_pton(AF_INET, topics_conf.net_iface, &a) == 1 ?
		    "address" : "name", topics_conf.net_iface);
		p = topics_put(p, el, strlen(el));
	}
	ifp += sizeof(iface_el) - 1;
	p = topics_put(p, ifp, (size_t)(po - ifp) + sizeof(peers_open) - 1);
	if (topics_conf.net_npeers == 0)
		p = topics_put(p, po + sizeof(peers_open) - 1,
		    (size_t)(pc - po) - (sizeof(peers_open) - 1));
	for (i = 0; i < topics_conf.net_npeers; i++) {
		snprintf(el, sizeof(el), "<Peer address=\"%s\"/>",
		    topics_conf.net_peer[i]);
		p = topics_put(p, el, strlen(el));
	}
	(void)topics_put(p, pc, strlen(pc));
	return out;
}

/*
 * Join the domain once per process.  With CYCLONEDDS_URI set (and no
 * network option) the library reads that configuration itself; otherwise
 * create the domain from the shipped XML, as the network options changed
 * it.  A second call (the daemon and the built-in simulator in one
 * process, or one participant per rig) finds the domain there already,
 * which is fine.
 */
static int
topics_domain(uint32_t domain, char *err, size_t errlen)
{
	const char	*uri = getenv("CYCLONEDDS_URI");
	char		*xml;
	int		 custom = topics_conf.net_iface[0] != '\0' ||
			    topics_conf.net_npeers > 0;

	if (uri != NULL && *uri != '\0' && !custom)
		return 0;
	if (!custom) {
		(void)dds_create_domain(domain, ddsconf_xml);
		return 0;
	}
	if ((xml = topics_net_xml()) == NULL) {
		snprintf(err, errlen, "dds: cannot apply the network options "
		    "to protocol-defs/cyclonedds.xml (its NetworkInterface or "
		    "Peers element changed?)");
		return -1;
	}
	(void)dds_create_domain(domain, xml);
	free(xml);
	return 0;
}

/* Does dir/name/ hold cert.pem and key.pem? */
static int
topics_sec_ident(const char *dir, const char *name)
{
	struct stat	sb;
	char		path[TOPICS_SEC_PATH + 64];

	snprintf(path, sizeof(path), "%s/%s/cert.pem", dir, name);
	if (stat(path, &sb) != 0)
		return 0;
	snprintf(path, sizeof(path), "%s/%s/key.pem", dir, name);
	return stat(path, &sb) == 0;
}

int
topics_security(const char *dir, char *err, size_t errlen)
{
	static const char *const files[] = {
		"ca.pem", "governance.p7s", "permissions.p7s", NULL
	};
	struct dirent	*de;
	struct stat	 sb;
	DIR		*d;
	char		 path[TOPICS_SEC_PATH + 32];
	int		 i, idents = 0;

	topics_conf.sec_dir[0] = '\0';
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
		if (stat(path, &sb) != 0) {
			snprintf(err, errlen, "dds security: %s: missing (run "
			    "protocol-defs/security/mkcerts %s)", path, dir);
			return -1;
		}
	}
	/* one side's identity is enough: a rig host has no daemon key */
	if ((d = opendir(dir)) != NULL) {
		while ((de = readdir(d)) != NULL)
			if ((strcmp(de->d_name, "daemon") == 0 ||
			    strcmp(de->d_name, "rig") == 0 ||
			    strncmp(de->d_name, "rig-", 4) == 0) &&
			    topics_sec_ident(dir, de->d_name))
				idents++;
		closedir(d);
	}
	if (idents == 0) {
		snprintf(err, errlen, "dds security: %s: none of daemon/, rig/, "
		    "rig-ID/ holds cert.pem and key.pem", dir);
		return -1;
	}
	snprintf(topics_conf.sec_dir, sizeof(topics_conf.sec_dir), "%s", dir);
	return 0;
}

int
topics_secure(void)
{
	return topics_conf.sec_dir[0] != '\0';
}

dds_qos_t *
topics_sec_qos_rig(enum topics_side side, const char *rig_id, char *err,
    size_t errlen)
{
	static const char *const libs[][4] = {
		{ "auth", "libdds_security_auth.so", "init_authentication",
		    "finalize_authentication" },
		{ "access", "libdds_security_ac.so", "init_access_control",
		    "finalize_access_control" },
		{ "crypto", "libdds_security_crypto.so", "init_crypto",
		    "finalize_crypto" },
	};
	const char	*dir = topics_conf.sec_dir;
	dds_qos_t	*q;
	char		 who[TOPICS_RIG_ID_MAX + 8], name[64];
	char		 val[TOPICS_SEC_PATH + 64];
	size_t		 i;

	err[0] = '\0';
	if (dir[0] == '\0')
		return NULL;
	/* the daemon; rig ID's own identity; or the shared rig identity */
	snprintf(who, sizeof(who), "%s", side == TOPICS_SIDE_DAEMON ?
	    "daemon" : "rig");
	if (side == TOPICS_SIDE_RIG && rig_id != NULL && rig_id[0] != '\0' &&
	    topics_rig_id_ok(rig_id)) {
		snprintf(who, sizeof(who), "rig-%s", rig_id);
		if (!topics_sec_ident(dir, who))
			snprintf(who, sizeof(who), "rig");
	}
	if (!topics_sec_ident(dir, who)) {
		if (side == TOPICS_SIDE_RIG && rig_id != NULL)
			snprintf(err, errlen, "dds security: %s: neither rig-%s/ "
			    "nor rig/ holds cert.pem and key.pem (run "
			    "protocol-defs/security/mkcerts %s --rig %s)", dir,
			    rig_id, dir, rig_id);
		else
			snprintf(err, errlen, "dds security: %s/%s/: no "
			    "cert.pem and key.pem", dir, who);
		return NULL;
	}
	if ((q = dds_create_qos()) == NULL) {
		snprintf(err, errlen, "dds: out of memory");
		return NULL;
	}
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
	snprintf(val, sizeof(val), "file:%s/ca.pem", dir);
	dds_qset_prop(q, "dds.sec.auth.identity_ca", val);
	dds_qset_prop(q, "dds.sec.access.permissions_ca", val);
	snprintf(val, sizeof(val), "file:%s/%s/cert.pem", dir, who);
	dds_qset_prop(q, "dds.sec.auth.identity_certificate", val);
	snprintf(val, sizeof(val), "file:%s/%s/key.pem", dir, who);
	dds_qset_prop(q, "dds.sec.auth.private_key", val);
	snprintf(val, sizeof(val), "file:%s/governance.p7s", dir);
	dds_qset_prop(q, "dds.sec.access.governance", val);
	snprintf(val, sizeof(val), "file:%s/permissions.p7s", dir);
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

dds_entity_t
topics_participant(uint32_t domain, enum topics_side side,
    const char *rig_id, char *err, size_t errlen)
{
	dds_qos_t	*q = NULL;
	dds_entity_t	 pp;

	if (topics_domain(domain, err, errlen) == -1)
		return -1;
	if (topics_conf.sec_dir[0] != '\0' &&
	    (q = topics_sec_qos_rig(side, rig_id, err, errlen)) == NULL)
		return -1;
	pp = dds_create_participant(domain, q, NULL);
	if (q != NULL)
		dds_delete_qos(q);
	if (pp < 0) {
		snprintf(err, errlen, "dds: create participant in domain %u: %s",
		    domain, dds_strretcode(pp));
		return -1;
	}
	return pp;
}

/* A publisher or subscriber in one partition. */
static dds_entity_t
topics_group(dds_entity_t pp, int publisher, const char *partition)
{
	dds_qos_t	*q;
	dds_entity_t	 e;

	if ((q = dds_create_qos()) == NULL)
		return DDS_RETCODE_OUT_OF_RESOURCES;
	dds_qset_partition1(q, partition);
	e = publisher ? dds_create_publisher(pp, q, NULL) :
	    dds_create_subscriber(pp, q, NULL);
	dds_delete_qos(q);
	return e;
}

int
topics_open(struct topics_set *ts, uint32_t domain, enum topics_side side,
    const char *rig_id, char *err, size_t errlen)
{
	char		part[TOPICS_PARTITION_MAX];
	dds_entity_t	pp;

	memset(ts, 0, sizeof(*ts));
	if (topics_partition(part, sizeof(part), rig_id) == -1) {
		snprintf(err, errlen, "rig id \"%s\": 1 to %d characters of "
		    "A-Z a-z 0-9 _ . -, please", rig_id, TOPICS_RIG_ID_MAX);
		return -1;
	}
	if ((pp = topics_participant(domain, side, rig_id, err, errlen)) < 0)
		return -1;
	return topics_open_in(ts, pp, side, rig_id, err, errlen);
}

int
topics_open_in(struct topics_set *ts, dds_entity_t pp, enum topics_side side,
    const char *rig_id, char *err, size_t errlen)
{
	const struct topics_ent	*te;
	dds_qos_t		*q = NULL;
	dds_entity_t		 e, pub = 0, sub;
	char			 part[TOPICS_PARTITION_MAX];
	int			 i, write;

	memset(ts, 0, sizeof(*ts));
	ts->ts_participant = pp;
	if (topics_partition(part, sizeof(part), rig_id) == -1) {
		snprintf(err, errlen, "rig id \"%s\": 1 to %d characters of "
		    "A-Z a-z 0-9 _ . -, please", rig_id, TOPICS_RIG_ID_MAX);
		goto fail;
	}
	if ((rig_id != NULL && rig_id[0] != '\0' &&
	    (pub = topics_group(ts->ts_participant, 1, part)) < 0) ||
	    (sub = topics_group(ts->ts_participant, 0, part)) < 0) {
		snprintf(err, errlen, "dds: publisher/subscriber in %s: %s",
		    part, dds_strretcode(pub < 0 ? pub : sub));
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
		if (write && pub == 0) {
			dds_delete_qos(q);	/* a wildcard partition: no writer */
			q = NULL;
			continue;
		}
		if (write) {
			e = dds_create_writer(pub, e, q, NULL);
			if (e >= 0)
				e = dds_set_status_mask(e,
				    DDS_PUBLICATION_MATCHED_STATUS) < 0 ? -1 : e;
		} else
			e = dds_create_reader(sub, e, q, NULL);
		if (e < 0) {
			snprintf(err, errlen, "dds: create %s for %s in %s: %s",
			    write ? "writer" : "reader", te->te_name, part,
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

void
topics_fini(void)
{
	(void)dds_delete(DDS_CYCLONEDDS_HANDLE);
}
