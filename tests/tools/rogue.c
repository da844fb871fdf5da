/*
 * rogue.c -- a hostile participant for tests/security.sh: joins the probed
 * domain with no credentials (or with a rig's identity) and for a while
 * tries everything a stranger on the lab network could: learn the daemon's
 * session from its heartbeats and replay it in segment commands that move
 * every segment to 80 mm, and publish forged rig status, segment state,
 * force (99 N) and displacement in the name of the real rig
 * (--commands-only: the commands alone).  --as ID takes rig ID's
 * identity in secure mode (DIR/rig-ID/, else the shared DIR/rig/);
 * --partition ID puts every endpoint in rig ID's partition (default: the
 * partition of --rig, the rig it forges).
 *
 * Prints one line per attempt and a summary "rogue: heartbeats N commands
 * N samples N denied N"; exit 0 whatever the outcome (the test judges).
 * Uses the topic table (protocol-defs/topics.c) for names, types and QoS.
 */
#include <getopt.h>
#include <inttypes.h>
#include <stdio.h>
#include <unistd.h>
#include <stdlib.h>
#include <string.h>

#include <dds/dds.h>

#include "topics.h"

static dds_entity_t
rogue_endpoint(dds_entity_t pp, dds_entity_t grp, int t, int write,
    int *denied)
{
	const struct topics_ent	*te = &topics_tbl[t];
	dds_qos_t		*q = topics_qos(te);
	dds_entity_t		 tp, e;

	tp = dds_create_topic(pp, te->te_desc, te->te_name, q, NULL);
	if (tp < 0) {
		printf("rogue: topic %s: %s\n", te->te_name, dds_strretcode(tp));
		(*denied)++;
		dds_delete_qos(q);
		return 0;
	}
	e = write ? dds_create_writer(grp, tp, q, NULL) :
	    dds_create_reader(grp, tp, q, NULL);
	dds_delete_qos(q);
	if (e < 0) {
		printf("rogue: %s %s: %s\n", write ? "writer" : "reader",
		    te->te_name, dds_strretcode(e));
		(*denied)++;
		return 0;
	}
	return e;
}

int
main(int argc, char **argv)
{
	static const struct option lo[] = {
		{ "domain", required_argument, NULL, 'd' },
		{ "rig", required_argument, NULL, 'r' },
		{ "seconds", required_argument, NULL, 's' },
		{ "dds-security", required_argument, NULL, 'S' },
		{ "commands-only", no_argument, NULL, 'c' },
		{ "as", required_argument, NULL, 'a' },
		{ "partition", required_argument, NULL, 'p' },
		{ NULL, 0, NULL, 0 }
	};
	probe_Heartbeat		 hb;
	probe_SegmentCommand	 cmd;
	probe_RigStatus		 rs;
	probe_SegmentState	 ss;
	probe_ForceSample	 fs[10];
	probe_ForceBatch	 fb;
	probe_DisplacementField	 df;
	dds_sample_info_t	 si;
	dds_entity_t		 pp = 0, pub, sub, w[TOPIC_N] = { 0 }, r_hb;
	dds_qos_t		*gq;
	const char		*rig = "sim0", *as = NULL, *in = NULL;
	char			 err[256], part[TOPICS_PARTITION_MAX];
	void			*ps = &hb;
	uint64_t		 session = 0, inc = 0, last = 0, fseq = 1000000;
	double			 secs = 4;
	int			 c, i, t, only_cmd = 0, nhb = 0, ncmd = 0, nsmp = 0, denied = 0;
	uint32_t		 domain = 0;
	dds_time_t		 until;

	setvbuf(stdout, NULL, _IOLBF, 0);	/* every line out at once */
	while ((c = getopt_long(argc, argv, "", lo, NULL)) != -1) {
		switch (c) {
		case 'd':
			domain = (uint32_t)strtoul(optarg, NULL, 10);
			break;
		case 'r':
			rig = optarg;
			break;
		case 's':
			secs = strtod(optarg, NULL);
			break;
		case 'c':
			only_cmd = 1;
			break;
		case 'a':
			as = optarg;
			break;
		case 'p':
			in = optarg;
			break;
		case 'S':
			if (topics_security(optarg, err, sizeof(err)) == -1) {
				fprintf(stderr, "rogue: %s\n", err);
				return 2;
			}
			break;
		default:
			fprintf(stderr, "usage: rogue --domain N [--rig ID] "
			    "[--seconds S] [--dds-security DIR] "
			    "[--commands-only] [--as ID] [--partition ID]\n");
			return 2;
		}
	}
	/*
	 * A rig's side of the contract (the shipped loopback configuration,
	 * its writers and readers, in one partition), plus a command writer
	 * of its own.
	 */
	if (topics_partition(part, sizeof(part), in != NULL ? in : rig) == -1 ||
	    (pp = topics_participant(domain, TOPICS_SIDE_RIG, as, err,
	    sizeof(err))) < 0) {
		printf("rogue: %s\n", pp < 0 ? err : "bad partition");
		printf("rogue: heartbeats 0 commands 0 samples 0 denied 1\n");
		return 0;
	}
	printf("rogue: as %s, in partition %s, forging rig \"%s\"\n",
	    as != NULL ? as : "(shared rig identity)", part, rig);
	gq = dds_create_qos();
	dds_qset_partition1(gq, part);
	pub = dds_create_publisher(pp, gq, NULL);
	sub = dds_create_subscriber(pp, gq, NULL);
	dds_delete_qos(gq);
	r_hb = rogue_endpoint(pp, sub, TOPIC_HEARTBEAT, 0, &denied);
	w[TOPIC_COMMAND] = rogue_endpoint(pp, pub, TOPIC_COMMAND, 1, &denied);
	for (t = TOPIC_STATE; t < TOPIC_N && !only_cmd; t++)
		w[t] = rogue_endpoint(pp, pub, t, 1, &denied);
	until = dds_time() + (dds_time_t)(secs * 1e9);
	while (dds_time() < until) {
		while (r_hb > 0 && dds_take(r_hb, &ps, &si, 1, 1) == 1) {
			if (!si.valid_data)
				continue;
			nhb++;
			session = hb.session;
			inc = hb.rig_incarnation;
			last = hb.last_cmd_id;
		}
		if (w[TOPIC_COMMAND] > 0) {
			memset(&cmd, 0, sizeof(cmd));
			snprintf(cmd.rig_id, sizeof(cmd.rig_id), "%s", rig);
			cmd.session = session;
			cmd.rig_incarnation = inc;
			cmd.cmd_id = last + 1;
			cmd.kind = probe_CMD_MOVE;
			cmd.segment = probe_SEG_ALL;
			cmd.target_mm = 80;
			cmd.speed_mm_s = 20;
			if (dds_write(w[TOPIC_COMMAND], &cmd) == 0)
				ncmd++;
		}
		memset(&rs, 0, sizeof(rs));
		snprintf(rs.rig_id, sizeof(rs.rig_id), "%s", rig);
		rs.incarnation = inc;
		rs.session = session;
		rs.t_ns = dds_time();
		rs.sample_loaded = 1;
		snprintf(rs.sample_id, sizeof(rs.sample_id), "ROGUE-SAMPLE");
		rs.last_cmd_id = last;
		if (w[TOPIC_STATUS] > 0 && dds_write(w[TOPIC_STATUS], &rs) == 0)
			nsmp++;
		memset(&ss, 0, sizeof(ss));
		snprintf(ss.rig_id, sizeof(ss.rig_id), "%s", rig);
		ss.session = session;
		ss.t_ns = dds_time();
		for (i = 0; i < 4; i++)
			ss.position_mm[i] = 80;
		ss.last_cmd_id = last + 1;
		if (w[TOPIC_STATE] > 0 && dds_write(w[TOPIC_STATE], &ss) == 0)
			nsmp++;
		for (i = 0; i < 10; i++) {
			fs[i].t_ns = dds_time();
			fs[i].seq = fseq++;
			fs[i].force_n = 99;
		}
		memset(&fb, 0, sizeof(fb));
		snprintf(fb.rig_id, sizeof(fb.rig_id), "%s", rig);
		fb.samples._buffer = fs;
		fb.samples._length = fb.samples._maximum = 10;
		if (w[TOPIC_FORCE] > 0 && dds_write(w[TOPIC_FORCE], &fb) == 0)
			nsmp++;
		memset(&df, 0, sizeof(df));
		snprintf(df.rig_id, sizeof(df.rig_id), "%s", rig);
		df.t_ns = dds_time();
		df.seq = fseq;
		df.x_mm[4][2] = 99;
		if (w[TOPIC_DISP] > 0 && dds_write(w[TOPIC_DISP], &df) == 0)
			nsmp++;
		dds_sleepfor(DDS_MSECS(20));
	}
	printf("rogue: heartbeats %d commands %d samples %d denied %d\n", nhb,
	    ncmd, nsmp, denied);
	topics_fini();	/* Cyclone's threads joined before exit() */
	return 0;
}
