/*
 * fuzz_rig_topics.c -- libFuzzer harness for what a rig sends the daemon:
 * every rig-to-daemon topic (probe_ForceBatch, probe_DisplacementField,
 * probe_SegmentState, probe_RigStatus), without DDS, through
 *   (a) the wire path: topics_cdr_check() (protocol-defs/topics.c) with
 *       Cyclone's own validator, dds_stream_normalize_data(), as the
 *       receive path runs it, then dds_stream_read() builds the C sample;
 *       and
 *   (b) the daemon's handling: the timeline (daemon/rig/timeline.h) that
 *       orders the topics by rig time, and the interlocks' sample
 *       classification and force / travel checks (daemon/core/interlock.h).
 *
 * Input: a message starts with a mode byte: bits 0-1 the topic; bit 2 CDR
 * (a: two length bytes, then header and payload) or the fields straight
 * from the bytes; bit 5 a release up to the next 8 bytes' time.
 * Several messages may follow one another; every held item is released
 * and freed before returning, so a run is deterministic and leak-free.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>

#include "interlock.h"
#include "probe.h"
#include "timeline.h"
#include "topics.h"

int	LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FUZZ_MSGS	16

/* What the daemon tracks per stream while classifying. */
struct fuzz_state {
	struct interlock	fs_il;
	int			fs_first;
	uint64_t		fs_last_seq;
	int64_t			fs_last_t;
	int64_t			fs_last_release;
	size_t			fs_nreleased;
};

struct fuzz_in {
	const uint8_t	*fi_p;
	size_t		 fi_n;
};

static void
fuzz_take(struct fuzz_in *in, void *out, size_t n)
{
	size_t	k = n < in->fi_n ? n : in->fi_n;

	memset(out, 0, n);
	memcpy(out, in->fi_p, k);
	in->fi_p += k;
	in->fi_n -= k;
}

static void
fuzz_str(struct fuzz_in *in, char *out, size_t cap)
{
	uint8_t	len = 0;

	fuzz_take(in, &len, 1);
	len = (uint8_t)(len % cap);
	fuzz_take(in, out, len);
	out[len] = '\0';
}

static void
fuzz_on_force(void *arg, const probe_ForceSample *s, int64_t rx_ns,
    int64_t source_id)
{
	struct fuzz_state	*fs = arg;
	enum interlock_sample	 k;

	(void)rx_ns;
	(void)source_id;
	k = interlock_classify(fs->fs_first, fs->fs_last_seq, fs->fs_last_t,
	    s->seq, s->t_ns, s->force_n);
	if ((unsigned int)k >= INTERLOCK_S_N)
		abort();
	if (k == INTERLOCK_S_NAN && isfinite(s->force_n))
		abort();
	if (k != INTERLOCK_S_NAN && k != INTERLOCK_S_DUPLICATE) {
		(void)interlock_over_force(&fs->fs_il, s->force_n);
		fs->fs_first = 0;
		fs->fs_last_seq = s->seq;
		fs->fs_last_t = s->t_ns;
	}
	if (interlock_over_force(&fs->fs_il, NAN))
		abort();
	fs->fs_nreleased++;
}

static void
fuzz_on_disp(void *arg, const probe_DisplacementField *f, int64_t rx_ns,
    int64_t source_id)
{
	struct fuzz_state	*fs = arg;

	(void)f;
	(void)rx_ns;
	(void)source_id;
	fs->fs_nreleased++;
}

static void
fuzz_on_state(void *arg, const probe_SegmentState *s)
{
	struct fuzz_state	*fs = arg;
	double			 cmd[4];
	char			 why[128];
	int			 i;

	for (i = 0; i < 4; i++)
		cmd[i] = s->position_mm[i];
	for (i = -1; i < 4; i++)
		if (interlock_move_ok(&fs->fs_il, cmd, i, s->velocity_mm_s[0],
		    why, sizeof(why)) == 0 && !(s->velocity_mm_s[0] >= 0 &&
		    s->velocity_mm_s[0] <= INTERLOCK_PROBE_MM))
			abort();
	fs->fs_nreleased++;
}

static void
fuzz_on_batch_end(void *arg)
{
	(void)arg;
}

static const struct timeline_cb fuzz_cb = {
	fuzz_on_force, fuzz_on_disp, fuzz_on_state, fuzz_on_batch_end
};

/*
 * (a): one CDR message of topic t, a 4-byte encapsulation header first, as
 * received: topics_cdr_check() decides, then Cyclone deserializes.
 */
static void
fuzz_cdr(struct timeline *tl, int t, struct fuzz_in *in)
{
	static const dds_topic_descriptor_t *const descs[4] = {
		&probe_ForceBatch_desc, &probe_DisplacementField_desc,
		&probe_SegmentState_desc, &probe_RigStatus_desc
	};
	const dds_topic_descriptor_t	*d = descs[t];
	dds_istream_t			 is;
	uint32_t			 len = 0;
	char				*buf, *sample;

	fuzz_take(in, &len, 2);
	len = len > in->fi_n ? (uint32_t)in->fi_n : len;
	/* exactly len bytes: ASan sees any read past the received data */
	if ((buf = malloc(len > 0 ? len : 1)) == NULL)
		return;
	memcpy(buf, in->fi_p, len);
	in->fi_p += len;
	in->fi_n -= len;
	if (topics_cdr_check(d, buf, len) == -1) {
		free(buf);
		return;
	}
	if ((sample = calloc(1, d->m_size)) == NULL) {
		free(buf);
		return;
	}
	dds_istream_init(&is, len - 4, buf + 4, 1);
	(void)dds_stream_read(&is, sample, d->m_ops);
	dds_istream_fini(&is);
	switch (t) {
	case 0: {
		const probe_ForceBatch	*fb = (const void *)sample;

		if (fb->samples._length > fb->samples._maximum ||
		    fb->samples._length > probe_FORCE_BATCH_MAX ||
		    memchr(fb->rig_id, '\0', sizeof(fb->rig_id)) == NULL)
			abort();
		(void)timeline_force(tl, fb->samples._buffer,
		    fb->samples._length, 0, 1);
		break;
	}
	case 1:
		(void)timeline_disp(tl, (const void *)sample, 0, 1);
		break;
	case 2:
		(void)timeline_state(tl, (const void *)sample);
		break;
	default: {
		const probe_RigStatus	*rs = (const void *)sample;

		if (memchr(rs->sample_id, '\0', sizeof(rs->sample_id)) ==
		    NULL || memchr(rs->fault, '\0', sizeof(rs->fault)) == NULL)
			abort();
		break;
	}
	}
	dds_stream_free_sample(sample, d->m_ops);
	free(sample);
	free(buf);
}

/* (b): one message of topic t, its fields straight from the bytes. */
static void
fuzz_raw(struct timeline *tl, int t, struct fuzz_in *in)
{
	probe_ForceSample		 fsmp[64];
	probe_DisplacementField		 df;
	probe_SegmentState		 ss;
	probe_RigStatus			 rs;
	uint8_t				 n = 0;
	size_t				 i;

	switch (t) {
	case 0:
		fuzz_take(in, &n, 1);
		n %= 64;
		for (i = 0; i < n; i++) {
			fuzz_take(in, &fsmp[i].t_ns, sizeof(fsmp[i].t_ns));
			fuzz_take(in, &fsmp[i].seq, sizeof(fsmp[i].seq));
			fuzz_take(in, &fsmp[i].force_n, sizeof(fsmp[i].force_n));
		}
		(void)timeline_force(tl, fsmp, n, 0, 1);
		break;
	case 1:
		memset(&df, 0, sizeof(df));
		fuzz_str(in, df.rig_id, sizeof(df.rig_id));
		fuzz_take(in, &df.t_ns, sizeof(df.t_ns));
		fuzz_take(in, &df.seq, sizeof(df.seq));
		fuzz_take(in, df.x_mm, sizeof(df.x_mm));
		fuzz_take(in, df.y_mm, sizeof(df.y_mm));
		(void)timeline_disp(tl, &df, 0, 1);
		break;
	case 2:
		memset(&ss, 0, sizeof(ss));
		fuzz_str(in, ss.rig_id, sizeof(ss.rig_id));
		fuzz_take(in, &ss.session, sizeof(ss.session));
		fuzz_take(in, &ss.t_ns, sizeof(ss.t_ns));
		fuzz_take(in, ss.position_mm, sizeof(ss.position_mm));
		fuzz_take(in, ss.velocity_mm_s, sizeof(ss.velocity_mm_s));
		for (i = 0; i < 4; i++) {
			fuzz_take(in, &n, 1);
			ss.moving[i] = n & 1;
		}
		fuzz_take(in, ss.completed_cmd_id, sizeof(ss.completed_cmd_id));
		fuzz_take(in, &ss.last_cmd_id, sizeof(ss.last_cmd_id));
		fuzz_take(in, &ss.force_seq_next, sizeof(ss.force_seq_next));
		fuzz_take(in, &ss.disp_seq_next, sizeof(ss.disp_seq_next));
		(void)timeline_state(tl, &ss);
		break;
	default:
		memset(&rs, 0, sizeof(rs));
		fuzz_str(in, rs.rig_id, sizeof(rs.rig_id));
		fuzz_take(in, &n, 1);
		rs.kind = n & 1 ? probe_RIG_HARDWARE : probe_RIG_SIMULATED;
		fuzz_take(in, &rs.incarnation, sizeof(rs.incarnation));
		fuzz_take(in, &rs.session, sizeof(rs.session));
		fuzz_take(in, &rs.t_ns, sizeof(rs.t_ns));
		fuzz_str(in, rs.sample_id, sizeof(rs.sample_id));
		fuzz_str(in, rs.fault, sizeof(rs.fault));
		/* a rig status restarts the stream: the daemon clears */
		if (n & 2)
			timeline_clear(tl);
		break;
	}
}

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct timeline		*tl;
	struct fuzz_state	 fs;
	struct fuzz_in		 in = { data, size };
	uint8_t			 mode;
	int64_t			 upto;
	int			 i;

	if (timeline_open(&tl) == -1)
		return 0;
	memset(&fs, 0, sizeof(fs));
	fs.fs_il.il_force_limit_n = INTERLOCK_FORCE_N;
	fs.fs_il.il_depth_mm = 70;
	fs.fs_il.il_stroke_mm = 5;
	fs.fs_first = 1;
	for (i = 0; i < FUZZ_MSGS && in.fi_n > 0; i++) {
		fuzz_take(&in, &mode, 1);
		if (mode & 4)
			fuzz_cdr(tl, mode & 3, &in);
		else
			fuzz_raw(tl, mode & 3, &in);
		if (mode & 32) {
			fuzz_take(&in, &upto, sizeof(upto));
			timeline_release(tl, upto, &fuzz_cb, &fs);
		}
	}
	timeline_release(tl, INT64_MAX, &fuzz_cb, &fs);
	if (timeline_held(tl) != 0)
		abort();
	timeline_close(tl);
	return 0;
}
