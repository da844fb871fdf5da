/*
 * topics.h -- the topic contract in code: one table row per topic between
 * the daemon and a rig (name, type, direction, QoS), and the one function
 * both sides use to join the domain and create their readers and writers
 * from it, in the rig's own partition.  protocol-defs/README.md is the same
 * contract in prose.
 */
#ifndef TOPICS_H
#define TOPICS_H

#include <stddef.h>
#include <stdint.h>

#include <dds/dds.h>

#include "probe.h"

/*
 * Every rig's topics live in the DDS partition "probed.rig.<rig_id>"; the
 * per-rig grants of the secure mode are written against it (security/).
 * TOPICS_PARTITION_ANY is the wildcard that matches every rig's partition.
 */
#define TOPICS_PARTITION_PREFIX	"probed.rig."
#define TOPICS_PARTITION_ANY	"probed.rig.*"
#define TOPICS_RIG_ID_MAX	32	/* characters, as the IDL's rig_id */
#define TOPICS_PARTITION_MAX	(sizeof(TOPICS_PARTITION_PREFIX) + TOPICS_RIG_ID_MAX)

enum topics_id {
	TOPIC_COMMAND = 0,	/* probe_SegmentCommand, daemon -> rig */
	TOPIC_HEARTBEAT,	/* probe_Heartbeat, daemon -> rig */
	TOPIC_STATE,		/* probe_SegmentState, rig -> daemon */
	TOPIC_FORCE,		/* probe_ForceBatch, rig -> daemon */
	TOPIC_DISP,		/* probe_DisplacementField, rig -> daemon */
	TOPIC_STATUS,		/* probe_RigStatus, rig -> daemon */
	TOPIC_N
};

enum topics_dir {
	TOPICS_TO_RIG = 0,
	TOPICS_TO_DAEMON = 1
};

/* Which end of the contract a participant is. */
enum topics_side {
	TOPICS_SIDE_DAEMON = 0,	/* writes TO_RIG topics, reads TO_DAEMON ones */
	TOPICS_SIDE_RIG = 1	/* the reverse */
};

struct topics_ent {
	const char			*te_name;
	const dds_topic_descriptor_t	*te_desc;
	enum topics_dir			 te_dir;
	int				 te_keep_all;	/* else keep-last te_depth */
	int				 te_depth;
	int				 te_transient_local; /* else volatile */
	int				 te_liveliness_ms; /* automatic lease; 0: infinite */
	int				 te_deadline_ms;   /* per instance; 0: none */
};

/* The contract: indexed by enum topics_id.  Read-only. */
extern const struct topics_ent topics_tbl[TOPIC_N];

/* One side's entities.  Entities a side does not use are 0. */
struct topics_set {
	dds_entity_t	ts_participant;
	dds_entity_t	ts_topic[TOPIC_N];
	dds_entity_t	ts_reader[TOPIC_N];
	dds_entity_t	ts_writer[TOPIC_N];
};

/*
 * Is id a rig id: 1 to 32 characters of [A-Za-z0-9_.-]?  (A partition
 * name with '*' or '?' would be a wildcard, and the id is also a file
 * name, rig-<id>/, and a certificate's CN.)
 * @retval 1 yes, 0 no
 */
int	topics_rig_id_ok(const char *id);

/*
 * The partition of rig id: "probed.rig.<id>"; NULL or "": the wildcard
 * TOPICS_PARTITION_ANY.
 * @param[out] buf  at least TOPICS_PARTITION_MAX bytes
 * @retval 0 done
 * @retval -1 id is not a rig id (topics_rig_id_ok())
 */
int	topics_partition(char *buf, size_t len, const char *rig_id);

/*
 * Join DDS domain `domain` with the shipped configuration (protocol-defs/
 * cyclonedds.xml, embedded, as changed by topics_net_*(); CYCLONEDDS_URI,
 * if set and no topics_net_*() was called, replaces it) and create a
 * participant: in secure mode with the identity of side (the daemon's, or
 * rig rig_id's: see topics_sec_qos_rig()).
 * @retval the participant (> 0)
 * @retval -1 failed (err says why)
 */
dds_entity_t topics_participant(uint32_t domain, enum topics_side side,
	    const char *rig_id, char *err, size_t errlen);

/*
 * Join the domain (topics_participant()) and create, from topics_tbl,
 * every topic with this side's readers and writers, all in the partition
 * of rig_id (one publisher and one subscriber with that partition).
 * rig_id NULL: readers only, in the wildcard partition (every rig's data;
 * for tools that watch, such as the latency bench); no writer is ever
 * created in a wildcard partition.
 *
 * @param[out] ts      the entities; zeroed first
 * @param[in]  domain  DDS domain id
 * @param[in]  side    daemon or rig
 * @param[in]  rig_id  the rig whose partition to use, or NULL
 * @param[out] err     a one-line reason on failure
 * @param[in]  errlen  size of err
 * @retval 0 done
 * @retval -1 failed; nothing is left created
 */
int	topics_open(struct topics_set *ts, uint32_t domain,
	    enum topics_side side, const char *rig_id, char *err,
	    size_t errlen);

/*
 * As topics_open(), on participant pp (from topics_participant(), of the
 * same side), which ts takes over: topics_close() deletes it, and so does
 * a failure here.
 */
int	topics_open_in(struct topics_set *ts, dds_entity_t pp,
	    enum topics_side side, const char *rig_id, char *err,
	    size_t errlen);

/*
 * Wait until every writer of this side has matched a reader (the other
 * side is up).
 *
 * @param[in] timeout  how long to wait (ns, DDS duration)
 * @retval 0 all matched
 * @retval -1 timed out
 */
int	topics_wait_matched(const struct topics_set *ts, dds_duration_t timeout);

/*
 * Check one serialized sample of a rig-to-daemon topic before it is
 * deserialized: the 4-byte encapsulation header must say plain CDR (XCDR1,
 * either byte order), and Cyclone's validator must accept the payload; the
 * payload is byte-swapped to native order in place.  XCDR2 is refused:
 * Cyclone 0.10.2's validator checks 8-byte values and arrays of them in
 * XCDR2 against 4 bytes per element, so a short XCDR2 sample passes and
 * deserializing it reads past the end of the received data (found by
 * tests/fuzz/fuzz_rig_topics.c).  Our own writers send XCDR1.
 *
 * @param[in]     desc  the topic's type
 * @param[in,out] buf   header and payload, as received
 * @param[in]     len   their length
 * @retval 0 valid: buf + 4, len - 4 is safe to deserialize as XCDR1
 * @retval -1 refused
 */
int	topics_cdr_check(const dds_topic_descriptor_t *desc, void *buf,
	    size_t len);

/*
 * Secure mode: every participant created afterwards authenticates with,
 * and encrypts under, Cyclone's security plugins, with the files in dir
 * (see protocol-defs/README.md, "Security"): the daemon side with
 * dir/daemon/, rig ID with dir/rig-ID/ (its own grant, made by mkcerts
 * --rig ID) or, where that does not exist, the shared dir/rig/.  NULL: no
 * security (default).  Call before topics_open().
 *
 * @retval 0 set
 * @retval -1 a file is missing or unreadable, or dir holds no identity
 *     (err says which)
 */
int	topics_security(const char *dir, char *err, size_t errlen);

/* Is the secure mode on (topics_security() took a directory)?  1 / 0 */
int	topics_secure(void);

/*
 * Rigs on other hosts: the configuration is the shipped one with the
 * interface replaced by addr (an IPv4 address or an interface name) and
 * the peer list (unicast discovery; multicast stays off) replaced by the
 * addresses given, one call each (at most TOPICS_NET_PEERS).  Call before
 * the first topics_participant(); without any call, loopback only.
 * @retval 0 set
 * @retval -1 a malformed address or too many peers (err says why)
 */
#define TOPICS_NET_PEERS	16
int	topics_net_interface(const char *addr, char *err, size_t errlen);
int	topics_net_peer(const char *addr, char *err, size_t errlen);

/*
 * The Cyclone DDS configuration topics_participant() uses: the shipped
 * XML as changed by topics_net_*().  NULL: out of memory, or the shipped
 * XML lacks the elements to change.  The caller frees it.
 */
char	*topics_net_xml(void);

/* A topic's reader and writer QoS, from its row; NULL: out of memory. */
dds_qos_t	*topics_qos(const struct topics_ent *te);

/*
 * The participant QoS of side in secure mode (its identity, the CA, the
 * signed documents, the plugins): the daemon's identity, or rig rig_id's
 * own (dir/rig-<id>/ if it exists, else the shared dir/rig/; rig_id NULL:
 * the shared one).  The caller deletes it.
 * @retval the QoS, or NULL: not secure (err "") or failed (err says why)
 */
dds_qos_t	*topics_sec_qos_rig(enum topics_side side, const char *rig_id,
	    char *err, size_t errlen);

/* Delete the participant and everything under it.  Safe on a zeroed set. */
void	topics_close(struct topics_set *ts);

/*
 * End the process's DDS, last before main returns: every entity and every
 * domain it created (topics_domain() creates domains explicitly, and a
 * participant's deletion leaves them), with Cyclone's threads joined.
 * Without it those threads run on into exit(), beside the libraries'
 * atexit handlers: OpenSSL's cleanup under a running security plugin
 * crashed probesim at SIGTERM.
 */
void	topics_fini(void);

#endif /* TOPICS_H */
