/*
 * http_write.c -- the API's state-changing requests: submit a campaign,
 * pause/resume/stop/abort/delete one, record an operator sample.  Each is
 * validated here, then posted to the main loop with probed_call_async(), whose
 * reply (status, error, detail) becomes ours.
 *
 * Borrows struct http.  Invariants:
 * (1) http.c has already checked the bearer token (401) and the body size
 *     (413); bad input is refused here (400, 422) before anything is posted,
 *     so it changes nothing.
 * (2) The actor for the audit log is the X-Operator header (printable,
 *     < 64 bytes) or "api"; the note is the optional "note" of the body.
 */
#include <ctype.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>
#include <microhttpd.h>

#include "campaign_doc.h"
#include "http_int.h"
#include "log.h"
#include "probed.h"

/* (2) */
static int
http_actor(struct MHD_Connection *c, char actor[64])
{
	const char	*v;
	size_t		 i, n;

	v = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "X-Operator");
	if (v == NULL || *v == '\0') {
		snprintf(actor, 64, "api");
		return 0;
	}
	n = strlen(v);
	if (n >= 64)
		return -1;
	for (i = 0; i < n; i++)
		if (!isprint((unsigned char)v[i]))
			return -1;
	snprintf(actor, 64, "%s", v);
	return 0;
}

/*
 * An optional body {"note": "..."}: absent or empty is fine.
 * @retval 0 ok
 * @retval 400 malformed (err says why)
 */
static int
http_note(const struct http_req *rq, char note[256], char *err, size_t errlen)
{
	json_error_t	 je;
	json_t		*root, *n;
	const char	*k;
	json_t		*v;
	int		 rc = 400;

	note[0] = '\0';
	if (rq->rq_len == 0)
		return 0;
	if ((root = json_loadb(rq->rq_body, rq->rq_len, JSON_REJECT_DUPLICATES,
	    &je)) == NULL) {
		snprintf(err, errlen, "malformed JSON at line %d column %d: %s",
		    je.line, je.column, je.text);
		return 400;
	}
	if (!json_is_object(root)) {
		snprintf(err, errlen, "the body must be a JSON object");
		goto out;
	}
	json_object_foreach(root, k, v) {
		if (strcmp(k, "note") != 0) {
			snprintf(err, errlen, "unknown field \"%.64s\"", k);
			goto out;
		}
	}
	if ((n = json_object_get(root, "note")) != NULL) {
		if (!json_is_string(n) || json_string_length(n) >= 256) {
			snprintf(err, errlen, "note: a string under 256 bytes");
			goto out;
		}
		snprintf(note, 256, "%s", json_string_value(n));
	}
	rc = 0;
out:
	json_decref(root);
	return rc;
}

/* The main loop answered a suspended write, or it was cancelled: resume. */
static void
http_call_done(void *arg)
{
	MHD_resume_connection(arg);
}

/*
 * Post cmd and suspend the connection: no HTTP thread waits for the main
 * loop.  The reply is made by http_call_finish() once the loop answered
 * (after its commit), or once the command was cancelled for not being
 * taken in HTTP_CALL_MS: exactly once, or not at all, and the reply says
 * which.
 */
static enum MHD_Result
http_call(struct http_req *rq, struct MHD_Connection *c,
    struct probed_cmd *cmd, const char *what)
{
	rq->rq_cmd_type = (int)cmd->pcmd_type;
	rq->rq_cmd_id = cmd->pcmd_id;
	rq->rq_what = what;
	rq->rq_conn = c;
	MHD_suspend_connection(c);
	if (probed_call_async(rq->rq_h->h_pd, cmd, http_call_done, c,
	    HTTP_CALL_MS, &rq->rq_call) == -1) {
		MHD_resume_connection(c);
		return http_reply_error(rq, c, 503, "unavailable", "the command "
		    "queue is full; not carried out");
	}
	return MHD_YES;
}

enum MHD_Result
http_call_finish(struct http_req *rq, struct MHD_Connection *c)
{
	struct probed_reply	 r;
	struct MHD_Response	*resp;
	json_t			*o;
	char			 loc[64], *s;

	if (probed_call_result(rq->rq_call, &r) == 1) {
		/* resumed before its answer (cannot happen): wait again */
		MHD_suspend_connection(c);
		return MHD_YES;
	}
	probed_call_release(rq->rq_call);
	rq->rq_call = NULL;
	if (r.pr_status < 200 || r.pr_status > 299)
		return http_reply_error(rq, c, (unsigned int)r.pr_status,
		    r.pr_error[0] != '\0' ? r.pr_error : "error", r.pr_detail);
	if (rq->rq_cmd_type == PROBED_CMD_SUBMIT) {
		snprintf(loc, sizeof(loc), "/campaigns/%" PRId64, r.pr_id);
		o = json_pack("{s:I, s:s, s:s}", "id", (json_int_t)r.pr_id,
		    "status", "queued", "location", loc);
	} else
		o = json_pack("{s:I, s:s, s:s}", "id", (json_int_t)rq->rq_cmd_id,
		    "action", rq->rq_what, "detail", r.pr_detail);
	s = o != NULL ? json_dumps(o, JSON_COMPACT) : NULL;
	json_decref(o);
	if (s == NULL)
		return http_reply_json(rq, c, 500, NULL);
	resp = MHD_create_response_from_buffer(strlen(s), s,
	    MHD_RESPMEM_MUST_FREE);
	if (resp == NULL) {
		free(s);
		return MHD_NO;
	}
	MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE,
	    "application/json");
	if (rq->rq_cmd_type == PROBED_CMD_SUBMIT)
		MHD_add_response_header(resp, MHD_HTTP_HEADER_LOCATION, loc);
	return http_queue(rq, c, (unsigned int)r.pr_status, resp);
}

enum MHD_Result
http_post_campaigns(struct http_req *rq, struct MHD_Connection *c)
{
	struct campaign_spec	cs;
	struct probed_cmd	cmd;
	char			err[CAMPAIGN_ERR_LEN];
	int			rc;

	memset(&cmd, 0, sizeof(cmd));
	if (http_actor(c, cmd.pcmd_actor) == -1)
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "X-Operator: printable, under 64 bytes");
	if (rq->rq_len == 0)
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "the body must be a campaign document "
		    "(JSON; {} is the paper's campaign)");
	if ((rc = campaign_spec_parse(rq->rq_body, rq->rq_len, &cs,
	    err)) != 0)
		return http_reply_error(rq, c, rc == 422 ?
		    MHD_HTTP_UNPROCESSABLE_CONTENT : MHD_HTTP_BAD_REQUEST,
		    rc == 422 ? "out_of_range" : "bad_request", err);
	if (cs.cs_operator[0] == '\0' && strcmp(cmd.pcmd_actor, "api") != 0)
		snprintf(cs.cs_operator, sizeof(cs.cs_operator), "%s",
		    cmd.pcmd_actor);
	cmd.pcmd_type = PROBED_CMD_SUBMIT;
	if ((cmd.pcmd_campaign = malloc(sizeof(cs))) == NULL)
		return http_reply_json(rq, c, 500, NULL);
	*cmd.pcmd_campaign = cs;	/* parsed once; the loop dumps it once */
	return http_call(rq, c, &cmd, "submit");
}

/* ?rig=ID: which rig of a lab a rig command is for ("" if not given). */
static int
http_rig_arg(struct MHD_Connection *c, char out[33])
{
	const char	*v = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND,
			    "rig");

	out[0] = '\0';
	if (v == NULL)
		return 0;
	if (*v == '\0' || strlen(v) > 32)
		return -1;
	snprintf(out, 33, "%s", v);
	return 0;
}

/*
 * pause, resume, stop, abort, delete: one campaign by id; safety ack,
 * retract and the lab-wide stop: no id (rq_id is 0).
 */
static enum MHD_Result
http_campaign_cmd(struct http_req *rq, struct MHD_Connection *c,
    enum probed_cmd_type type, const char *what)
{
	struct probed_cmd	cmd;
	char			err[320];
	int			rc;

	memset(&cmd, 0, sizeof(cmd));
	if (http_actor(c, cmd.pcmd_actor) == -1)
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "X-Operator: printable, under 64 bytes");
	if ((rc = http_note(rq, cmd.pcmd_note, err, sizeof(err))) != 0)
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", err);
	if (http_rig_arg(c, cmd.pcmd_rig) == -1)
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "rig: a rig id, 1..32 characters");
	cmd.pcmd_type = type;
	cmd.pcmd_id = rq->rq_id;
	return http_call(rq, c, &cmd, what);
}

enum MHD_Result
http_post_stop_all(struct http_req *rq, struct MHD_Connection *c)
{
	return http_campaign_cmd(rq, c, PROBED_CMD_STOP_ALL, "stop_all");
}

enum MHD_Result
http_post_pause(struct http_req *rq, struct MHD_Connection *c)
{
	return http_campaign_cmd(rq, c, PROBED_CMD_PAUSE, "pause");
}

enum MHD_Result
http_post_resume(struct http_req *rq, struct MHD_Connection *c)
{
	return http_campaign_cmd(rq, c, PROBED_CMD_RESUME, "resume");
}

enum MHD_Result
http_post_stop(struct http_req *rq, struct MHD_Connection *c)
{
	return http_campaign_cmd(rq, c, PROBED_CMD_STOP, "stop");
}

enum MHD_Result
http_post_abort(struct http_req *rq, struct MHD_Connection *c)
{
	return http_campaign_cmd(rq, c, PROBED_CMD_ABORT, "abort");
}

enum MHD_Result
http_delete_campaign(struct http_req *rq, struct MHD_Connection *c)
{
	return http_campaign_cmd(rq, c, PROBED_CMD_DELETE, "delete");
}

/*
 * Validate an operator sample as far as the wire goes: a JSON object with
 * only the known fields and an "id" of 1..64 of [A-Za-z0-9._-].  The main
 * loop checks the rest (ranges, whether the id was used) before it records
 * anything.
 * @param[out] doc  the document, compact, malloc'ed, on success
 * @retval 0 valid; 400 malformed; 422 out of range (err says why)
 */
static int
http_sample_parse(const struct http_req *rq, char **doc, char *err,
    size_t errlen)
{
	static const char *const keys[] = {
		"id", "recipe", "cast_at", "rest_h", "notes", NULL
	};
	json_error_t	 je;
	json_t		*root, *v;
	const char	*k, *s;
	size_t		 i, n;
	int		 rc = 400, known;

	*doc = NULL;
	if ((root = json_loadb(rq->rq_body != NULL ? rq->rq_body : "",
	    rq->rq_len, JSON_REJECT_DUPLICATES, &je)) == NULL) {
		snprintf(err, errlen, "malformed JSON at line %d column %d: %s",
		    je.line, je.column, je.text);
		return 400;
	}
	if (!json_is_object(root)) {
		snprintf(err, errlen, "the body must be a JSON object");
		goto out;
	}
	json_object_foreach(root, k, v) {
		for (known = 0, i = 0; keys[i] != NULL; i++)
			known |= strcmp(k, keys[i]) == 0;
		if (!known) {
			snprintf(err, errlen, "unknown field \"%.64s\"", k);
			goto out;
		}
	}
	v = json_object_get(root, "id");
	if (!json_is_string(v)) {
		snprintf(err, errlen, "id: the sample's id, a string");
		goto out;
	}
	s = json_string_value(v);
	n = strlen(s);
	for (i = 0; i < n; i++)
		if (!isalnum((unsigned char)s[i]) && strchr("._-", s[i]) ==
		    NULL)
			break;
	if (n == 0 || n > 64 || i < n) {
		snprintf(err, errlen, "id: 1 to 64 of A-Z a-z 0-9 . _ -");
		rc = 422;
		goto out;
	}
	if ((*doc = json_dumps(root, JSON_COMPACT)) == NULL) {
		snprintf(err, errlen, "out of memory");
		goto out;
	}
	rc = 0;
out:
	json_decref(root);
	return rc;
}

enum MHD_Result
http_post_samples(struct http_req *rq, struct MHD_Connection *c)
{
	struct probed_cmd	cmd;
	char			err[320];
	int			rc;

	memset(&cmd, 0, sizeof(cmd));
	if (http_actor(c, cmd.pcmd_actor) == -1)
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "X-Operator: printable, under 64 bytes");
	/* The rig first: nothing is parsed (and held) for a bad one. */
	if (http_rig_arg(c, cmd.pcmd_rig) == -1)
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "rig: a rig id, 1..32 characters");
	if ((rc = http_sample_parse(rq, &cmd.pcmd_spec, err,
	    sizeof(err))) != 0)
		return http_reply_error(rq, c, (unsigned int)rc, rc == 422 ?
		    "out_of_range" : "bad_request", err);
	cmd.pcmd_type = PROBED_CMD_SAMPLE;
	return http_call(rq, c, &cmd, "sample");
}

enum MHD_Result
http_post_ack_safety(struct http_req *rq, struct MHD_Connection *c)
{
	return http_campaign_cmd(rq, c, PROBED_CMD_ACK_SAFETY, "ack_safety");
}

enum MHD_Result
http_post_rig_retract(struct http_req *rq, struct MHD_Connection *c)
{
	return http_campaign_cmd(rq, c, PROBED_CMD_RETRACT, "retract");
}
