/*
 * probectl.c -- the command-line client of probed's HTTP API (libcurl):
 * status, campaigns, trials, exports, summaries and operator samples.
 *
 * Owns nothing but its own process.  Design notes:
 * (1) Options are one table (probectl_opts[]) and may appear anywhere on
 *     the line; what is left are the command words and their arguments,
 *     matched against the command table (probectl_cmds[]).
 * (2) The exit status says what went wrong (see probectl_usage()): the
 *     HTTP status classes map to distinct codes so scripts can branch.
 * (3) The token comes from --token-file, else $PROBED_TOKEN, else
 *     ./probed.token, else /var/lib/probed/probed.token (the systemd
 *     service's); it is only sent, never printed.  A 401 says where it
 *     looked (pctl_token_tried()).
 * (4) status --watch polls /status with If-None-Match, so an unchanged
 *     daemon costs a 304; on a terminal it redraws a progress bar, else it
 *     prints one line per state change.
 * (5) The ETA in /status is rig seconds.  It is shown as wall time only at
 *     a known pace: /status's "pace" (rig seconds per wall second) when the
 *     daemon states it, else, in --watch, the pace measured between two
 *     snapshots (sensor_t_ns against the wall clock); otherwise it is
 *     printed as "rig-s", never as plain seconds.
 * (6) One numbering of trials: a trial is named by its id (what `trial
 *     show` takes) and placed by its 1-based position in the campaign
 *     ("trial 14, 3 of 18"), as the daemon's log does; the API's "seq" is
 *     that position minus one.
 * (7) /status's "reason", "next_action" and "pausing" are printed when the
 *     daemon sends them; without them a state that needs the operator
 *     (safety_stop, preflight_failed, paused, a hardware rig's loading)
 *     gets the command that clears it.
 */
#include <sys/ioctl.h>

#include <ctype.h>
#include <errno.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <curl/curl.h>
#include <jansson.h>

#define PCTL_OK		0
#define PCTL_USAGE	1
#define PCTL_CONNECT	2
#define PCTL_REJECTED	3
#define PCTL_NOTFOUND	4
#define PCTL_CONFLICT	5
#define PCTL_AUTH	6
#define PCTL_SERVER	7
#define PCTL_IO		8

#define PCTL_MAXPOS	8
#define PCTL_MAXPROPS	16

#define PCTL_URL_DEFAULT	"http://127.0.0.1:8080"
#define PCTL_TOKEN_LOCAL	"./probed.token"
#define PCTL_TOKEN_SERVICE	"/var/lib/probed/probed.token"

struct pctl {
	const char	*pc_url;
	const char	*pc_token_file;
	const char	*pc_operator;
	const char	*pc_note;
	const char	*pc_rig;	/* --rig: which rig of a lab */
	const char	*pc_out;
	const char	*pc_campaign, *pc_method, *pc_status;
	const char	*pc_limit, *pc_offset;
	const char	*pc_from, *pc_to, *pc_points, *pc_series;
	const char	*pc_props[PCTL_MAXPROPS];
	int		 pc_nprops;
	int		 pc_json;
	int		 pc_csv;
	int		 pc_watch;
	int		 pc_verbose;
	char		 pc_token[128];
	char		 pc_token_from[PATH_MAX + 32];	/* where it came from */
	char		 pc_token_tried[3 * PATH_MAX];	/* (3) where it looked */
	double		 pc_pace_seen;	/* (5) measured rig s per wall s; 0 */
	double		 pc_last_wall;	/* wall clock of the last snapshot */
	int64_t		 pc_last_rig_ns;	/* its sensor_t_ns */
	char		*pc_pos[PCTL_MAXPOS];
	int		 pc_npos;
};

struct pctl_resp {
	const struct pctl *pr_pc;	/* who asked: for a 401's explanation */
	long	 pr_status;
	char	*pr_body;
	size_t	 pr_len;
	FILE	*pr_out;	/* stream the body here instead */
	char	 pr_etag[64];
};

/* (1) */
enum pctl_opt_kind { PO_STR, PO_FLAG, PO_PROP };

static const struct pctl_opt {
	const char		*po_name;
	enum pctl_opt_kind	 po_kind;
	size_t			 po_off;
	const char		*po_help;
} pctl_opts[] = {
	{ "url",	PO_STR,	 offsetof(struct pctl, pc_url),	"URL of the daemon (else $PROBED_URL, else " PCTL_URL_DEFAULT ")" },
	{ "token-file",	PO_STR,	 offsetof(struct pctl, pc_token_file), "bearer token file (see \"token\" below)" },
	{ "operator",	PO_STR,	 offsetof(struct pctl, pc_operator), "who is acting (X-Operator, for the audit log)" },
	{ "note",	PO_STR,	 offsetof(struct pctl, pc_note), "a note for the audit log (pause, resume, stop, abort, delete, safety ack, rig retract); a sample's notes" },
	{ "rig",	PO_STR,	 offsetof(struct pctl, pc_rig),	"safety ack, rig retract, sample confirm: the rig of a lab (see \"rigs\")" },
	{ "out",	PO_STR,	 offsetof(struct pctl, pc_out),	"write an export to this file (default stdout)" },
	{ "campaign",	PO_STR,	 offsetof(struct pctl, pc_campaign), "trials list, audit: only this campaign" },
	{ "method",	PO_STR,	 offsetof(struct pctl, pc_method), "trials list: direct | reciprocal" },
	{ "status",	PO_STR,	 offsetof(struct pctl, pc_status), "trials/campaign list: only this status" },
	{ "limit",	PO_STR,	 offsetof(struct pctl, pc_limit), "lists: at most this many (1..1000)" },
	{ "offset",	PO_STR,	 offsetof(struct pctl, pc_offset), "lists: skip this many" },
	{ "series",	PO_STR,	 offsetof(struct pctl, pc_series), "trial export: force | displacement | segments (default force)" },
	{ "from",	PO_STR,	 offsetof(struct pctl, pc_from), "trial export: from this many seconds after the trial's start" },
	{ "to",		PO_STR,	 offsetof(struct pctl, pc_to),	"trial export: up to this many seconds after the start" },
	{ "points",	PO_STR,	 offsetof(struct pctl, pc_points), "trial export: decimate to at most this many rows" },
	{ "prop",	PO_PROP, 0,				"sample confirm: recipe=, cast_at= or rest_h= (repeatable)" },
	{ "csv",	PO_FLAG, offsetof(struct pctl, pc_csv),	"trial export: CSV" },
	{ "json",	PO_FLAG, offsetof(struct pctl, pc_json), "print the API's JSON as it is (exports: JSON)" },
	{ "watch",	PO_FLAG, offsetof(struct pctl, pc_watch), "status: follow until the daemon is idle" },
	{ "verbose",	PO_FLAG, offsetof(struct pctl, pc_verbose), "print each request on stderr" },
	{ NULL,		PO_FLAG, 0,				NULL }
};

typedef int (*pctl_fn)(struct pctl *);

static int	pctl_status(struct pctl *);
static int	pctl_campaign_submit(struct pctl *);
static int	pctl_campaign_list(struct pctl *);
static int	pctl_campaign_show(struct pctl *);
static int	pctl_campaign_cmd(struct pctl *);
static int	pctl_trials_list(struct pctl *);
static int	pctl_trial_show(struct pctl *);
static int	pctl_trial_export(struct pctl *);
static int	pctl_summary(struct pctl *);
static int	pctl_sample_confirm(struct pctl *);
static int	pctl_sample_list(struct pctl *);
static int	pctl_audit(struct pctl *);
static int	pctl_safety_ack(struct pctl *);
static int	pctl_rig_retract(struct pctl *);
static int	pctl_rigs(struct pctl *);
static int	pctl_stop_all(struct pctl *);

static const struct pctl_cmd {
	const char	*cc_w1, *cc_w2;	/* command words (w2 NULL: one word) */
	int		 cc_nargs;	/* arguments after the words */
	pctl_fn		 cc_fn;
	const char	*cc_usage;
} pctl_cmds[] = {
	{ "status",	NULL,	  0, pctl_status,	   "status [--watch]" },
	{ "campaign",	"submit", 1, pctl_campaign_submit, "campaign submit FILE|-" },
	{ "campaign",	"list",	  0, pctl_campaign_list,   "campaign list [--status S]" },
	{ "campaign",	"show",	  1, pctl_campaign_show,   "campaign show ID" },
	{ "campaign",	"pause",  1, pctl_campaign_cmd,	   "campaign pause ID [--note TEXT]" },
	{ "campaign",	"resume", 1, pctl_campaign_cmd,	   "campaign resume ID" },
	{ "campaign",	"stop",	  1, pctl_campaign_cmd,	   "campaign stop ID" },
	{ "campaign",	"abort",  1, pctl_campaign_cmd,	   "campaign abort ID" },
	{ "campaign",	"delete", 1, pctl_campaign_cmd,	   "campaign delete ID (queued only)" },
	{ "trials",	"list",	  0, pctl_trials_list,	   "trials list [--campaign ID] [--method M] [--status S]" },
	{ "trial",	"show",	  1, pctl_trial_show,	   "trial show ID" },
	{ "trial",	"export", 1, pctl_trial_export,	   "trial export ID --csv|--json [--out FILE] [--series S]" },
	{ "summary",	NULL,	  1, pctl_summary,	   "summary ID" },
	{ "sample",	"confirm", 1, pctl_sample_confirm, "sample confirm SAMPLE_ID [--prop K=V]... [--note TEXT]" },
	{ "sample",	"list",	  0, pctl_sample_list,	   "sample list" },
	{ "audit",	NULL,	  0, pctl_audit,	   "audit [--campaign ID]" },
	{ "safety",	"ack",	  0, pctl_safety_ack,	   "safety ack [--note TEXT]   acknowledge a safety stop (then resume)" },
	{ "rig",	"retract", 0, pctl_rig_retract,	   "rig retract [--note TEXT]  pull the probe out (POST /rig/retract)" },
	{ "rigs",	NULL,	  0, pctl_rigs,		   "rigs                       the rigs of the lab, each with its state (GET /rigs)" },
	{ "stop-all",	NULL,	  0, pctl_stop_all,	   "stop-all [--note TEXT]     the lab-wide stop: every rig stops and retracts" },
	{ NULL,		NULL,	  0, NULL,		   NULL }
};

static void
pctl_usage(FILE *out)
{
	const struct pctl_cmd	*c;
	const struct pctl_opt	*o;
	char			 lhs[40];

	fprintf(out, "usage: probectl [options] COMMAND [ARGS]\n\ncommands:\n");
	for (c = pctl_cmds; c->cc_w1 != NULL; c++)
		fprintf(out, "  %s\n", c->cc_usage);
	fprintf(out, "\noptions:\n");
	for (o = pctl_opts; o->po_name != NULL; o++) {
		snprintf(lhs, sizeof(lhs), "--%s%s", o->po_name,
		    o->po_kind == PO_FLAG ? "" : " X");
		fprintf(out, "  %-18s %s\n", lhs, o->po_help);
	}
	fprintf(out, "  %-18s %s\n", "--help", "print this help");
	fprintf(out, "\nenvironment:\n"
	    "  PROBED_URL    the daemon's URL when --url is not given (default "
	    PCTL_URL_DEFAULT ")\n"
	    "  PROBED_TOKEN  the bearer token itself, when --token-file is not "
	    "given\n"
	    "\ntoken (sent only with commands that change something), the first "
	    "found of:\n"
	    "  1. --token-file FILE\n"
	    "  2. $PROBED_TOKEN\n"
	    "  3. " PCTL_TOKEN_LOCAL " (probed's default: beside its database, "
	    "run from there)\n"
	    "  4. " PCTL_TOKEN_SERVICE " (the systemd service's)\n"
	    "\ntrials are named by id (trial show ID) and placed by position "
	    "in their campaign, 1-based (\"3 of 18\").\n"
	    "ETA: wall seconds at the daemon's current pace when it is known, "
	    "else rig seconds (\"rig-s\").\n");
	fprintf(out, "\nexit status:\n"
	    "  0  done\n"
	    "  1  bad command line\n"
	    "  2  no answer from the daemon (not running? --url?)\n"
	    "  3  the daemon refused the input (400, 413, 422)\n"
	    "  4  no such campaign, trial or sample, or the daemon lacks the "
	    "route (404)\n"
	    "  5  not in this state (409), e.g. deleting a running campaign\n"
	    "  6  not authorised (401): no or wrong token\n"
	    "  7  the daemon failed (5xx)\n"
	    "  8  a local file could not be read or written\n");
}

static int __attribute__((format(printf, 1, 2)))
pctl_fail(const char *fmt, ...)
{
	va_list	ap;

	fprintf(stderr, "probectl: ");
	va_start(ap, fmt);
	vfprintf(stderr, fmt, ap);
	va_end(ap);
	fprintf(stderr, "\n");
	return PCTL_USAGE;
}

/* (2) */
static int
pctl_exit_of(long status)
{
	if (status < 0)
		return PCTL_CONNECT;
	if (status < 400)
		return PCTL_OK;
	switch (status) {
	case 401:
	case 403:
		return PCTL_AUTH;
	case 404:
		return PCTL_NOTFOUND;
	case 409:
		return PCTL_CONFLICT;
	default:
		return status >= 500 ? PCTL_SERVER : PCTL_REJECTED;
	}
}

static size_t
pctl_body_cb(char *ptr, size_t size, size_t nmemb, void *arg)
{
	struct pctl_resp	*r = arg;
	size_t			 n = size * nmemb;
	char			*nb;

	if (r->pr_out != NULL && r->pr_status == 0)
		return fwrite(ptr, 1, n, r->pr_out) == n ? n : 0;
	if ((nb = realloc(r->pr_body, r->pr_len + n + 1)) == NULL)
		return 0;
	memcpy(nb + r->pr_len, ptr, n);
	r->pr_len += n;
	nb[r->pr_len] = '\0';
	r->pr_body = nb;
	return n;
}

static size_t
pctl_hdr_cb(char *ptr, size_t size, size_t nmemb, void *arg)
{
	struct pctl_resp	*r = arg;
	size_t			 n = size * nmemb, k;
	long			 code;

	/* the status line: errors are collected, not streamed to --out */
	if (n > 9 && strncmp(ptr, "HTTP/", 5) == 0 &&
	    sscanf(ptr, "HTTP/%*s %ld", &code) == 1 && code >= 400)
		r->pr_status = code;
	if (n > 5 && strncasecmp(ptr, "ETag:", 5) == 0) {
		for (k = 5; k < n && ptr[k] == ' '; k++)
			continue;
		snprintf(r->pr_etag, sizeof(r->pr_etag), "%.*s",
		    (int)(n - k), ptr + k);
		r->pr_etag[strcspn(r->pr_etag, "\r\n")] = '\0';
	}
	return n;
}

/*
 * One request.  auth: send the token; body may be NULL; out: stream a
 * successful body there.  @retval the HTTP status, or -1 (no answer)
 */
static long
pctl_http(struct pctl *pc, const char *method, const char *path, int auth,
    const char *body, const char *etag, FILE *out, struct pctl_resp *r)
{
	CURL			*c;
	struct curl_slist	*sl = NULL;
	char			 url[2048], h[256];
	CURLcode		 rc;

	memset(r, 0, sizeof(*r));
	r->pr_pc = pc;
	r->pr_out = out;
	if ((c = curl_easy_init()) == NULL)
		return -1;
	snprintf(url, sizeof(url), "%s%s", pc->pc_url, path);
	if (pc->pc_verbose)
		fprintf(stderr, "probectl: %s %s\n", method, url);
	curl_easy_setopt(c, CURLOPT_URL, url);
	curl_easy_setopt(c, CURLOPT_CUSTOMREQUEST, method);
	curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, pctl_body_cb);
	curl_easy_setopt(c, CURLOPT_WRITEDATA, r);
	curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, pctl_hdr_cb);
	curl_easy_setopt(c, CURLOPT_HEADERDATA, r);
	curl_easy_setopt(c, CURLOPT_CONNECTTIMEOUT, 5L);
	curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
	sl = curl_slist_append(sl, "Expect:");
	if (body != NULL) {
		curl_easy_setopt(c, CURLOPT_POSTFIELDS, body);
		sl = curl_slist_append(sl, "Content-Type: application/json");
	}
	if (etag != NULL && etag[0] != '\0') {
		snprintf(h, sizeof(h), "If-None-Match: %s", etag);
		sl = curl_slist_append(sl, h);
	}
	if (pc->pc_operator != NULL) {
		snprintf(h, sizeof(h), "X-Operator: %s", pc->pc_operator);
		sl = curl_slist_append(sl, h);
	}
	if (auth && pc->pc_token[0] != '\0') {
		snprintf(h, sizeof(h), "Authorization: Bearer %s", pc->pc_token);
		sl = curl_slist_append(sl, h);
		explicit_bzero(h, sizeof(h));
	}
	curl_easy_setopt(c, CURLOPT_HTTPHEADER, sl);
	rc = curl_easy_perform(c);
	if (rc == CURLE_OK)
		curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &r->pr_status);
	else {
		fprintf(stderr, "probectl: %s: %s\n", url,
		    curl_easy_strerror(rc));
		r->pr_status = -1;
	}
	curl_slist_free_all(sl);
	curl_easy_cleanup(c);
	return r->pr_status;
}

/* Print the error envelope of a failed request; the exit status. */
static int
pctl_report(const struct pctl_resp *r)
{
	json_t	*v;

	if (r->pr_status < 0)
		return PCTL_CONNECT;
	if (r->pr_status < 400)
		return PCTL_OK;
	v = r->pr_body != NULL ? json_loads(r->pr_body, 0, NULL) : NULL;
	if (v != NULL)
		fprintf(stderr, "probectl: %ld %s: %s\n", r->pr_status,
		    json_string_value(json_object_get(v, "error")),
		    json_string_value(json_object_get(v, "detail")));
	else
		fprintf(stderr, "probectl: HTTP %ld\n", r->pr_status);
	json_decref(v);
	/* (3) */
	if (r->pr_status == 401 && r->pr_pc != NULL) {
		if (r->pr_pc->pc_token[0] == '\0')
			fprintf(stderr, "probectl: no token found; looked at %s\n",
			    r->pr_pc->pc_token_tried);
		else
			fprintf(stderr, "probectl: the token from %s was refused "
			    "(see probectl --help, \"token\")\n",
			    r->pr_pc->pc_token_from);
	}
	return pctl_exit_of(r->pr_status);
}

/* GET path as JSON into *out; the exit status. */
static int
pctl_get_json(struct pctl *pc, const char *path, json_t **out)
{
	struct pctl_resp	r;
	int			rc;

	*out = NULL;
	pctl_http(pc, "GET", path, 0, NULL, NULL, NULL, &r);
	if ((rc = pctl_report(&r)) == PCTL_OK) {
		if (pc->pc_json)
			printf("%s\n", r.pr_body != NULL ? r.pr_body : "");
		if ((*out = json_loads(r.pr_body != NULL ? r.pr_body : "", 0,
		    NULL)) == NULL)
			rc = PCTL_SERVER;
	}
	free(r.pr_body);
	return rc;
}

/* A positive id argument, or -1. */
static long long
pctl_id(const char *s)
{
	char		*end;
	long long	 v;

	errno = 0;
	v = strtoll(s, &end, 10);
	if (*s == '\0' || *end != '\0' || errno != 0 || v <= 0)
		return -1;
	return v;
}

static const char *
pctl_str(json_t *o, const char *k)
{
	const char	*s = json_string_value(json_object_get(o, k));

	return s != NULL ? s : "-";
}

/* A number or "-". */
static const char *
pctl_num(json_t *o, const char *k, int prec, char *buf, size_t len)
{
	json_t	*v = json_object_get(o, k);

	if (!json_is_number(v))
		return "-";
	snprintf(buf, len, "%.*f", prec, json_number_value(v));
	return buf;
}

/* --- status ------------------------------------------------------------- */

static double
pctl_wall(void)
{
	struct timespec	ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/*
 * (5) Measure the pace from two snapshots at least a second apart while a
 * campaign runs: rig nanoseconds against wall seconds.
 */
static void
pctl_pace_note(struct pctl *pc, json_t *s)
{
	json_t	*t = json_object_get(s, "sensor_t_ns");
	double	 now = pctl_wall(), dw;
	int64_t	 rig;

	if (!json_is_integer(t) || strcmp(pctl_str(s, "state"), "running") != 0) {
		pc->pc_last_wall = 0;
		return;
	}
	rig = json_integer_value(t);
	if (pc->pc_last_wall == 0 || rig < pc->pc_last_rig_ns) {
		pc->pc_last_wall = now;
		pc->pc_last_rig_ns = rig;
		return;
	}
	if ((dw = now - pc->pc_last_wall) < 1.0)
		return;
	pc->pc_pace_seen = (double)(rig - pc->pc_last_rig_ns) / 1e9 / dw;
	pc->pc_last_wall = now;
	pc->pc_last_rig_ns = rig;
}

/* (5) " eta ..." into buf: wall seconds at a known pace, else rig-s. */
static void
pctl_eta(const struct pctl *pc, json_t *s, char *buf, size_t len)
{
	json_t	*e = json_object_get(s, "eta_s"), *p = json_object_get(s, "pace");
	double	 rig, pace = 0;

	buf[0] = '\0';
	if (!json_is_number(e))
		return;
	rig = json_number_value(e);
	if (json_is_number(p) && json_number_value(p) > 0)
		pace = json_number_value(p);
	else if (pc->pc_pace_seen > 0.01)
		pace = pc->pc_pace_seen;
	if (pace > 0)
		snprintf(buf, len, " eta %.0f s (%.0f rig-s at pace %.3g)",
		    rig / pace, rig, pace);
	else
		snprintf(buf, len, " eta %.0f rig-s", rig);
}

/*
 * (7) The reason for a state that is not plain running, and the action
 * that clears it: the daemon's "reason"/"next_action" when it sends them,
 * else what probectl knows of the state.  Empty strings when none applies.
 */
static void
pctl_why(json_t *s, char *why, size_t wlen, char *next, size_t nlen)
{
	const char	*st = pctl_str(s, "state");
	json_t		*camp = json_object_get(s, "campaign");
	json_t		*trial = json_object_get(s, "trial");
	json_t		*rig = json_object_get(s, "rig");
	json_int_t	 cid = json_integer_value(json_object_get(camp, "id"));
	const char	*r = json_string_value(json_object_get(s, "reason"));
	const char	*n = json_string_value(json_object_get(s,
			    "next_action"));

	why[0] = next[0] = '\0';
	if (strcmp(st, "safety_stop") == 0) {
		snprintf(why, wlen, "a safety stop is latched (force over the "
		    "limit)");
		snprintf(next, nlen, "probectl safety ack, then probectl "
		    "campaign resume %" JSON_INTEGER_FORMAT, cid);
	} else if (strcmp(st, "preflight_failed") == 0) {
		snprintf(why, wlen, "a pre-flight check failed (the daemon's "
		    "log names it)");
		snprintf(next, nlen, "fix the cause: the check is retried "
		    "every second");
	} else if (strcmp(st, "paused") == 0) {
		snprintf(why, wlen, "paused by an operator or after a fault");
		snprintf(next, nlen, "probectl campaign resume %"
		    JSON_INTEGER_FORMAT, cid);
	} else if (strcmp(st, "waiting_rig") == 0) {
		snprintf(why, wlen, "no rig reports on the DDS domain");
		snprintf(next, nlen, "start the rig (probesim or the hardware "
		    "bridge) on the daemon's domain");
	} else if (strcmp(pctl_str(trial, "phase"), "loading") == 0 &&
	    strcmp(pctl_str(rig, "kind"), "hardware") == 0) {
		snprintf(why, wlen, "trial %" JSON_INTEGER_FORMAT " waits for "
		    "a new sample", json_integer_value(json_object_get(trial,
		    "id")));
		snprintf(next, nlen, "put a fresh sample in the box, then "
		    "probectl sample confirm SAMPLE_ID [--prop recipe=...]");
	}
	if (r != NULL && *r != '\0')
		snprintf(why, wlen, "%s", r);
	if (n != NULL && *n != '\0')
		snprintf(next, nlen, "%s", n);
}

static void
pctl_status_line(struct pctl *pc, json_t *s, int bar, FILE *out)
{
	json_t		*camp = json_object_get(s, "campaign");
	json_t		*trial = json_object_get(s, "trial");
	json_t		*prog = json_object_get(s, "progress");
	json_t		*last = json_object_get(s, "last_campaign");
	json_int_t	 done = json_integer_value(json_object_get(prog, "done"));
	json_int_t	 total = json_integer_value(json_object_get(prog,
			    "total"));
	char		 eta[96], trialbuf[128] = "", hashes[41], state[48];
	char		 why[256], next[256], tail[560] = "";
	double		 f;
	int		 i, n;

	pctl_eta(pc, s, eta, sizeof(eta));
	snprintf(state, sizeof(state), "%s%s", pctl_str(s, "state"),
	    json_is_true(json_object_get(s, "pausing")) ?
	    " (pausing after this trial)" : "");
	/* (6) */
	if (json_is_object(trial))
		snprintf(trialbuf, sizeof(trialbuf), " trial %"
		    JSON_INTEGER_FORMAT ", %" JSON_INTEGER_FORMAT " of %"
		    JSON_INTEGER_FORMAT " %s %s",
		    json_integer_value(json_object_get(trial, "id")),
		    json_integer_value(json_object_get(trial, "seq")) + 1,
		    total, pctl_str(trial, "method"),
		    pctl_str(trial, "phase"));
	pctl_why(s, why, sizeof(why), next, sizeof(next));
	if (why[0] != '\0' || next[0] != '\0')
		snprintf(tail, sizeof(tail), bar ? " -- %s%s%s" :
		    "\n  why: %s%s%s", why, next[0] != '\0' ? bar ? "; " :
		    "\n  next: " : "", next);
	if (!json_is_object(camp)) {
		fprintf(out, "%s%s", bar ? "\r" : "", state);
		if (json_is_object(last))
			fprintf(out, "; last campaign %" JSON_INTEGER_FORMAT
			    " \"%s\" %s", json_integer_value(json_object_get(
			    last, "id")), pctl_str(last, "name"),
			    pctl_str(last, "status"));
		fprintf(out, "%s%s", tail, bar ? "\033[K" : "\n");
		return;
	}
	f = total > 0 ? (double)done / (double)total : 0;
	if (bar) {
		n = (int)lround(f * 40);
		for (i = 0; i < 40; i++)
			hashes[i] = i < n ? '#' : '.';
		hashes[40] = '\0';
		fprintf(out, "\r%s campaign %" JSON_INTEGER_FORMAT " [%s] %"
		    JSON_INTEGER_FORMAT "/%" JSON_INTEGER_FORMAT " done%s%s%s"
		    "\033[K", state, json_integer_value(json_object_get(camp,
		    "id")), hashes, done, total, trialbuf, eta, tail);
	} else
		fprintf(out, "%s campaign %" JSON_INTEGER_FORMAT " \"%s\" %"
		    JSON_INTEGER_FORMAT "/%" JSON_INTEGER_FORMAT " trials done"
		    "%s%s%s\n", state, json_integer_value(json_object_get(camp,
		    "id")), pctl_str(camp, "name"), done, total, trialbuf, eta,
		    tail);
}

static int
pctl_status(struct pctl *pc)
{
	struct pctl_resp	 r;
	struct timespec		 ts = { 0, 250000000L };
	json_t			*s;
	char			 etag[64] = "";
	int			 rc, tty = isatty(STDOUT_FILENO), idle, seen = 0;

	for (;;) {
		pctl_http(pc, "GET", "/status", 0, NULL, etag, NULL, &r);
		if (r.pr_status == 304) {
			free(r.pr_body);
			nanosleep(&ts, NULL);
			continue;
		}
		if ((rc = pctl_report(&r)) != PCTL_OK) {
			free(r.pr_body);
			return rc;
		}
		snprintf(etag, sizeof(etag), "%s", r.pr_etag);
		if (pc->pc_json && !pc->pc_watch)
			printf("%s\n", r.pr_body);
		s = json_loads(r.pr_body, 0, NULL);
		free(r.pr_body);
		if (s == NULL)
			return PCTL_SERVER;
		pctl_pace_note(pc, s);
		if (!pc->pc_json || pc->pc_watch)
			pctl_status_line(pc, s, tty && pc->pc_watch, stdout);
		fflush(stdout);
		idle = strcmp(pctl_str(s, "state"), "idle") == 0 &&
		    json_integer_value(json_object_get(s,
		    "campaigns_queued")) == 0;
		json_decref(s);
		/* watch: until idle, once something ran or nothing will */
		if (!pc->pc_watch || (idle && seen) || (idle && !seen &&
		    etag[0] == '\0'))
			break;
		if (idle)
			break;
		seen = 1;
		nanosleep(&ts, NULL);
	}
	if (tty && pc->pc_watch)
		printf("\n");
	return PCTL_OK;
}

/* --- campaigns ---------------------------------------------------------- */

static int
pctl_campaign_submit(struct pctl *pc)
{
	struct pctl_resp	 r;
	const char		*file = pc->pc_pos[2];
	FILE			*f;
	json_t			*v;
	char			*buf = NULL;
	size_t			 len = 0, cap = 0, n;
	int			 rc;

	f = strcmp(file, "-") == 0 ? stdin : fopen(file, "r");
	if (f == NULL) {
		fprintf(stderr, "probectl: %s: %s\n", file, strerror(errno));
		return PCTL_IO;
	}
	for (;;) {
		if (len + 4096 + 1 > cap) {
			char *nb = realloc(buf, cap = cap * 2 + 8192);

			if (nb == NULL) {
				free(buf);
				return PCTL_IO;
			}
			buf = nb;
		}
		if ((n = fread(buf + len, 1, cap - len - 1, f)) == 0)
			break;
		len += n;
	}
	buf[len] = '\0';
	if (f != stdin)
		fclose(f);
	pctl_http(pc, "POST", "/campaigns", 1, buf, NULL, NULL, &r);
	free(buf);
	if ((rc = pctl_report(&r)) == PCTL_OK) {
		v = json_loads(r.pr_body, 0, NULL);
		if (pc->pc_json)
			printf("%s\n", r.pr_body);
		else
			printf("campaign %" JSON_INTEGER_FORMAT " queued\n",
			    json_integer_value(json_object_get(v, "id")));
		json_decref(v);
	}
	free(r.pr_body);
	return rc;
}

static int
pctl_campaign_list(struct pctl *pc)
{
	json_t	*v, *a, *o;
	char	 path[256];
	size_t	 i;
	int	 rc;

	snprintf(path, sizeof(path), "/campaigns?limit=%s&offset=%s%s%s",
	    pc->pc_limit != NULL ? pc->pc_limit : "1000",
	    pc->pc_offset != NULL ? pc->pc_offset : "0",
	    pc->pc_status != NULL ? "&status=" : "",
	    pc->pc_status != NULL ? pc->pc_status : "");
	if ((rc = pctl_get_json(pc, path, &v)) != PCTL_OK || pc->pc_json) {
		json_decref(v);
		return rc;
	}
	a = json_object_get(v, "campaigns");
	printf("%-5s %-10s %-7s %-24s %s\n", "id", "status", "trials",
	    "created", "name");
	json_array_foreach(a, i, o) {
		char	tr[24];

		snprintf(tr, sizeof(tr), "%" JSON_INTEGER_FORMAT "/%"
		    JSON_INTEGER_FORMAT, json_integer_value(json_object_get(o,
		    "trials_completed")), json_integer_value(json_object_get(o,
		    "trials_total")));
		printf("%-5" JSON_INTEGER_FORMAT " %-10s %-7s %-24s %s\n",
		    json_integer_value(json_object_get(o, "id")),
		    pctl_str(o, "status"), tr, pctl_str(o, "created_at"),
		    pctl_str(o, "name"));
	}
	json_decref(v);
	return PCTL_OK;
}

/*
 * One row of a trial table, or its header.  Every cell has its own buffer:
 * pctl_num() returns the buffer it was given, and two cells sharing one
 * printed the stroke in the X53 column.  "#" is the 1-based position in the
 * campaign (6).
 */
static void
pctl_trial_row(json_t *o, int header)
{
	char	stroke[32], peak[32], work[32], x53[32], speed[32];

	if (header) {
		printf("%-5s %-5s %-4s %-10s %6s %6s %-14s %9s %9s %9s\n", "id",
		    "camp", "#", "method", "mm/s", "stroke", "status",
		    "peak N", "work mJ", "X53 mm");
		return;
	}
	printf("%-5" JSON_INTEGER_FORMAT " %-5" JSON_INTEGER_FORMAT " %-4"
	    JSON_INTEGER_FORMAT " %-10s %6s %6s %-14s %9s %9s %9s\n",
	    json_integer_value(json_object_get(o, "id")),
	    json_integer_value(json_object_get(o, "campaign_id")),
	    json_integer_value(json_object_get(o, "seq")) + 1,
	    pctl_str(o, "method"),
	    pctl_num(o, "speed_mm_s", 2, speed, sizeof(speed)),
	    pctl_num(o, "stroke_mm", 1, stroke, sizeof(stroke)),
	    pctl_str(o, "status"),
	    pctl_num(o, "peak_force_n", 4, peak, sizeof(peak)),
	    pctl_num(o, "work_mj", 3, work, sizeof(work)),
	    pctl_num(o, "x53_peak_mm", 3, x53, sizeof(x53)));
}

static int
pctl_campaign_show(struct pctl *pc)
{
	json_t		*v, *o;
	char		 path[64], *spec;
	long long	 id = pctl_id(pc->pc_pos[2]);
	size_t		 i;
	int		 rc;

	if (id < 0)
		return pctl_fail("%s: not a campaign id", pc->pc_pos[2]);
	snprintf(path, sizeof(path), "/campaigns/%lld", id);
	if ((rc = pctl_get_json(pc, path, &v)) != PCTL_OK || pc->pc_json) {
		json_decref(v);
		return rc;
	}
	printf("campaign %lld \"%s\": %s", id, pctl_str(v, "name"),
	    pctl_str(v, "status"));
	if (json_is_string(json_object_get(v, "reason")))
		printf(" (%s)", pctl_str(v, "reason"));
	printf("\ncreated %s, started %s, ended %s\n",
	    pctl_str(v, "created_at"), pctl_str(v, "started_at"),
	    pctl_str(v, "ended_at"));
	spec = json_dumps(json_object_get(v, "spec"), JSON_INDENT(2));
	printf("spec: %s\n", spec != NULL ? spec : "-");
	free(spec);
	pctl_trial_row(NULL, 1);
	json_array_foreach(json_object_get(v, "trials"), i, o)
		pctl_trial_row(o, 0);
	json_decref(v);
	return PCTL_OK;
}

static int
pctl_campaign_cmd(struct pctl *pc)
{
	struct pctl_resp	 r;
	json_t			*body = NULL, *v;
	char			 path[96], *s = NULL;
	const char		*verb = pc->pc_pos[1], *method = "POST";
	long long		 id = pctl_id(pc->pc_pos[2]);
	int			 rc;

	if (id < 0)
		return pctl_fail("%s: not a campaign id", pc->pc_pos[2]);
	if (strcmp(verb, "delete") == 0) {
		method = "DELETE";
		snprintf(path, sizeof(path), "/campaigns/%lld", id);
	} else
		snprintf(path, sizeof(path), "/campaigns/%lld/%s", id, verb);
	if (pc->pc_note != NULL) {
		body = json_pack("{s:s}", "note", pc->pc_note);
		s = json_dumps(body, JSON_COMPACT);
		json_decref(body);
	}
	pctl_http(pc, method, path, 1, s, NULL, NULL, &r);
	free(s);
	if ((rc = pctl_report(&r)) == PCTL_OK) {
		if (pc->pc_json)
			printf("%s\n", r.pr_body);
		else {
			v = json_loads(r.pr_body, 0, NULL);
			printf("campaign %lld: %s\n", id, v != NULL ?
			    pctl_str(v, "detail") : verb);
			json_decref(v);
		}
	}
	free(r.pr_body);
	return rc;
}

/* --- trials ------------------------------------------------------------- */

/* Append &name=value (escaped) to path. */
static void
pctl_qarg(char *path, size_t len, const char *name, const char *value)
{
	char	*e;
	size_t	 n = strlen(path);

	if (value == NULL)
		return;
	e = curl_easy_escape(NULL, value, 0);
	snprintf(path + n, len - n, "%s%s=%s", strchr(path, '?') ? "&" : "?",
	    name, e != NULL ? e : "");
	curl_free(e);
}

static int
pctl_trials_list(struct pctl *pc)
{
	json_t	*v, *o;
	char	 path[512] = "/trials";
	size_t	 i;
	int	 rc;

	pctl_qarg(path, sizeof(path), "campaign", pc->pc_campaign);
	pctl_qarg(path, sizeof(path), "method", pc->pc_method);
	pctl_qarg(path, sizeof(path), "status", pc->pc_status);
	pctl_qarg(path, sizeof(path), "limit", pc->pc_limit != NULL ?
	    pc->pc_limit : "1000");
	pctl_qarg(path, sizeof(path), "offset", pc->pc_offset);
	if ((rc = pctl_get_json(pc, path, &v)) != PCTL_OK || pc->pc_json) {
		json_decref(v);
		return rc;
	}
	pctl_trial_row(NULL, 1);
	json_array_foreach(json_object_get(v, "trials"), i, o)
		pctl_trial_row(o, 0);
	json_decref(v);
	return PCTL_OK;
}

static int
pctl_trial_show(struct pctl *pc)
{
	json_t		*v;
	char		 path[64], *s;
	long long	 id = pctl_id(pc->pc_pos[2]);
	int		 rc;

	if (id < 0)
		return pctl_fail("%s: not a trial id", pc->pc_pos[2]);
	snprintf(path, sizeof(path), "/trials/%lld", id);
	if ((rc = pctl_get_json(pc, path, &v)) != PCTL_OK || pc->pc_json) {
		json_decref(v);
		return rc;
	}
	s = json_dumps(v, JSON_INDENT(2) | JSON_PRESERVE_ORDER);
	printf("%s\n", s != NULL ? s : "");
	free(s);
	json_decref(v);
	return PCTL_OK;
}

static int
pctl_trial_export(struct pctl *pc)
{
	struct pctl_resp	 r;
	const char		*series = pc->pc_series != NULL ?
				    pc->pc_series : "force";
	long long		 id = pctl_id(pc->pc_pos[2]);
	char			 path[512];
	FILE			*out = stdout;
	int			 rc;

	if (id < 0)
		return pctl_fail("%s: not a trial id", pc->pc_pos[2]);
	if (pc->pc_csv == pc->pc_json)
		return pctl_fail("trial export: give --csv or --json");
	if (strcmp(series, "force") != 0 && strcmp(series, "displacement") !=
	    0 && strcmp(series, "segments") != 0)
		return pctl_fail("--series: force, displacement or segments");
	snprintf(path, sizeof(path), "/trials/%lld/%s?format=%s", id, series,
	    pc->pc_csv ? "csv" : "json");
	pctl_qarg(path, sizeof(path), "from_s", pc->pc_from);
	pctl_qarg(path, sizeof(path), "to_s", pc->pc_to);
	pctl_qarg(path, sizeof(path), "points", pc->pc_points);
	if (pc->pc_out != NULL && (out = fopen(pc->pc_out, "w")) == NULL) {
		fprintf(stderr, "probectl: %s: %s\n", pc->pc_out,
		    strerror(errno));
		return PCTL_IO;
	}
	pctl_http(pc, "GET", path, 0, NULL, NULL, out, &r);
	rc = pctl_report(&r);
	free(r.pr_body);
	if (out != stdout && fclose(out) != 0 && rc == PCTL_OK) {
		fprintf(stderr, "probectl: %s: %s\n", pc->pc_out,
		    strerror(errno));
		rc = PCTL_IO;
	}
	if (rc != PCTL_OK && out != stdout)
		unlink(pc->pc_out);
	return rc;
}

/* --- summary ------------------------------------------------------------ */

static int
pctl_summary(struct pctl *pc)
{
	static const char *const figs[] = {
		"peak_force_n", "work_mj", "x53_peak_mm", "x53_relax_mm",
		"x53_plateau_mm"
	};
	static const char *const heads[] = {
		"peak N", "work mJ", "X[5,3] peak", "X[5,3] relax",
		"X[5,3] plateau"
	};
	json_t		*v, *m, *f, *chg;
	long long	 id = pctl_id(pc->pc_pos[1]);
	char		 path[64], cell[48];
	size_t		 i;
	int		 k, rc;

	if (id < 0)
		return pctl_fail("%s: not a campaign id", pc->pc_pos[1]);
	snprintf(path, sizeof(path), "/campaigns/%lld/summary", id);
	if ((rc = pctl_get_json(pc, path, &v)) != PCTL_OK || pc->pc_json) {
		json_decref(v);
		return rc;
	}
	printf("%-28s %3s", "method", "n");
	for (k = 0; k < 5; k++)
		printf(" %17s", heads[k]);
	printf("\n");
	json_array_foreach(json_object_get(v, "methods"), i, m) {
		printf("%-28s %3" JSON_INTEGER_FORMAT, pctl_str(m, "label"),
		    json_integer_value(json_object_get(m, "n")));
		for (k = 0; k < 5; k++) {
			f = json_object_get(json_object_get(m, "figures"),
			    figs[k]);
			if (!json_is_number(json_object_get(f, "mean")))
				snprintf(cell, sizeof(cell), "-");
			else if (!json_is_number(json_object_get(f, "sd")))
				snprintf(cell, sizeof(cell), "%.3f",
				    json_number_value(json_object_get(f,
				    "mean")));
			else
				snprintf(cell, sizeof(cell), "%.3f +- %.3f",
				    json_number_value(json_object_get(f,
				    "mean")), json_number_value(
				    json_object_get(f, "sd")));
			printf(" %17s", cell);
		}
		printf("\n");
		chg = json_object_get(m, "change_vs_direct_pct");
		if (!json_is_number(json_object_get(chg, "peak_force_n")))
			continue;
		printf("%-28s %3s", "  vs direct", "");
		for (k = 0; k < 5; k++) {
			json_t *c = json_object_get(chg, figs[k]);

			if (json_is_number(c))
				snprintf(cell, sizeof(cell), "%+.1f %%",
				    json_number_value(c));
			else
				snprintf(cell, sizeof(cell), "-");
			printf(" %17s", cell);
		}
		printf("\n");
	}
	json_decref(v);
	return PCTL_OK;
}

/* --- samples ------------------------------------------------------------ */

static int
pctl_sample_confirm(struct pctl *pc)
{
	struct pctl_resp	 r;
	json_t			*body, *props;
	char			*s, key[64], url[128];
	const char		*eq, *val;
	char			*end;
	double			 d;
	int			 i, rc;

	props = json_object();
	for (i = 0; i < pc->pc_nprops; i++) {
		if ((eq = strchr(pc->pc_props[i], '=')) == NULL ||
		    eq == pc->pc_props[i] ||
		    (size_t)(eq - pc->pc_props[i]) >= sizeof(key)) {
			json_decref(props);
			return pctl_fail("--prop %s: KEY=VALUE", pc->pc_props[i]);
		}
		snprintf(key, sizeof(key), "%.*s", (int)(eq - pc->pc_props[i]),
		    pc->pc_props[i]);
		val = eq + 1;
		errno = 0;
		d = strtod(val, &end);
		json_object_set_new(props, key, *val != '\0' && *end == '\0' &&
		    errno == 0 && isfinite(d) ? json_real(d) :
		    json_string(val));
	}
	/* the sample document: {"id", "recipe", "cast_at", "rest_h", "notes"} */
	body = props;
	json_object_set_new(body, "id", json_string(pc->pc_pos[2]));
	if (pc->pc_note != NULL)
		json_object_set_new(body, "notes", json_string(pc->pc_note));
	props = NULL;
	json_decref(props);
	s = json_dumps(body, JSON_COMPACT);
	json_decref(body);
	if (pc->pc_rig != NULL)
		snprintf(url, sizeof(url), "/samples?rig=%s", pc->pc_rig);
	pctl_http(pc, "POST", pc->pc_rig != NULL ? url : "/samples", 1, s,
	    NULL, NULL, &r);
	free(s);
	if ((rc = pctl_report(&r)) == PCTL_OK)
		printf(pc->pc_json ? "%s\n" : "sample %s recorded\n",
		    pc->pc_json ? r.pr_body : pc->pc_pos[2]);
	free(r.pr_body);
	return rc;
}

static int
pctl_sample_list(struct pctl *pc)
{
	json_t	*v, *o;
	char	 path[256] = "/samples";
	size_t	 i;
	int	 rc;

	pctl_qarg(path, sizeof(path), "limit", pc->pc_limit != NULL ?
	    pc->pc_limit : "1000");
	pctl_qarg(path, sizeof(path), "offset", pc->pc_offset);
	if ((rc = pctl_get_json(pc, path, &v)) != PCTL_OK || pc->pc_json) {
		json_decref(v);
		return rc;
	}
	printf("%-32s %-10s %-8s %-6s %s\n", "id", "source", "rig", "trial",
	    "created");
	json_array_foreach(json_object_get(v, "samples"), i, o) {
		char	t[24] = "-";

		if (json_is_integer(json_object_get(o, "trial_id")))
			snprintf(t, sizeof(t), "%" JSON_INTEGER_FORMAT,
			    json_integer_value(json_object_get(o, "trial_id")));
		printf("%-32s %-10s %-8s %-6s %s\n", pctl_str(o, "id"),
		    pctl_str(o, "source"), pctl_str(o, "rig_id"), t,
		    pctl_str(o, "created_at"));
	}
	json_decref(v);
	return PCTL_OK;
}

static int
pctl_audit(struct pctl *pc)
{
	json_t	*v, *o;
	char	 path[256] = "/audit", c[24], t[24];
	size_t	 i;
	int	 rc;

	pctl_qarg(path, sizeof(path), "campaign", pc->pc_campaign);
	pctl_qarg(path, sizeof(path), "limit", pc->pc_limit != NULL ?
	    pc->pc_limit : "1000");
	pctl_qarg(path, sizeof(path), "offset", pc->pc_offset);
	if ((rc = pctl_get_json(pc, path, &v)) != PCTL_OK || pc->pc_json) {
		json_decref(v);
		return rc;
	}
	printf("%-24s %-12s %-10s %-5s %-5s %s\n", "at", "actor", "action",
	    "camp", "trial", "result");
	json_array_foreach(json_object_get(v, "audit"), i, o) {
		snprintf(c, sizeof(c), "%s", "-");
		snprintf(t, sizeof(t), "%s", "-");
		if (json_is_integer(json_object_get(o, "campaign_id")))
			snprintf(c, sizeof(c), "%" JSON_INTEGER_FORMAT,
			    json_integer_value(json_object_get(o, "campaign_id")));
		if (json_is_integer(json_object_get(o, "trial_id")))
			snprintf(t, sizeof(t), "%" JSON_INTEGER_FORMAT,
			    json_integer_value(json_object_get(o, "trial_id")));
		printf("%-24s %-12s %-10s %-5s %-5s %s%s%s\n",
		    pctl_str(o, "at"), pctl_str(o, "actor"),
		    pctl_str(o, "action"), c, t, pctl_str(o, "result"),
		    json_is_string(json_object_get(o, "note")) ? " -- " : "",
		    json_is_string(json_object_get(o, "note")) ?
		    pctl_str(o, "note") : "");
	}
	json_decref(v);
	return PCTL_OK;
}

/* --- safety and the rig ------------------------------------------------ */

/*
 * POST path with the --note as the body; print the daemon's detail or
 * "what: done".  missing: a line for a 404, which here means the daemon
 * has no such route (NULL: the usual report).  @retval the exit status
 */
static int
pctl_action(struct pctl *pc, const char *path, const char *what,
    const char *missing)
{
	struct pctl_resp	 r;
	json_t			*body, *v;
	char			*b = NULL, url[160];
	int			 rc;

	if (pc->pc_note != NULL) {
		body = json_pack("{s:s}", "note", pc->pc_note);
		b = json_dumps(body, JSON_COMPACT);
		json_decref(body);
	}
	if (pc->pc_rig != NULL) {
		snprintf(url, sizeof(url), "%s?rig=%s", path, pc->pc_rig);
		path = url;
	}
	pctl_http(pc, "POST", path, 1, b, NULL, NULL, &r);
	free(b);
	if (r.pr_status == 404 && missing != NULL && pc->pc_rig == NULL) {
		fprintf(stderr, "probectl: %s\n", missing);
		free(r.pr_body);
		return PCTL_NOTFOUND;
	}
	if ((rc = pctl_report(&r)) == PCTL_OK) {
		if (pc->pc_json)
			printf("%s\n", r.pr_body != NULL ? r.pr_body : "");
		else {
			v = r.pr_body != NULL ? json_loads(r.pr_body, 0, NULL) :
			    NULL;
			printf("%s: %s\n", what, v != NULL &&
			    json_is_string(json_object_get(v, "detail")) ?
			    pctl_str(v, "detail") : "done");
			json_decref(v);
		}
	}
	free(r.pr_body);
	return rc;
}

static int
pctl_safety_ack(struct pctl *pc)
{
	int	rc;

	if ((rc = pctl_action(pc, "/safety/ack", "safety stop acknowledged",
	    NULL)) == PCTL_OK && !pc->pc_json)
		printf("next: probectl campaign resume ID (the paused "
		    "campaign)\n");
	return rc;
}

static int
pctl_rig_retract(struct pctl *pc)
{
	return pctl_action(pc, "/rig/retract", "rig retract", "this daemon "
	    "has no POST /rig/retract (an older probed); `probectl campaign "
	    "abort ID` stops motion and retracts");
}

static int
pctl_stop_all(struct pctl *pc)
{
	return pctl_action(pc, "/stop-all", "stop all", "this daemon has no "
	    "POST /stop-all (an older probed); abort each campaign and `probectl "
	    "rig retract`");
}

static int
pctl_rigs(struct pctl *pc)
{
	struct pctl_resp	 r;
	json_t			*v, *a, *o, *rig;
	size_t			 i;
	int			 rc;

	pctl_http(pc, "GET", "/rigs", 0, NULL, NULL, NULL, &r);
	if (r.pr_status == 404) {
		/* an older daemon: the one rig it commands, from /status */
		free(r.pr_body);
		if ((rc = pctl_get_json(pc, "/status", &v)) != PCTL_OK ||
		    pc->pc_json) {
			json_decref(v);
			return rc;
		}
		rig = json_object_get(v, "rig");
		fprintf(stderr, "probectl: this daemon has no GET /rigs; the "
		    "rig from /status:\n");
		printf("%-16s %-10s\n", "id", "kind");
		if (json_is_string(json_object_get(rig, "id")) &&
		    *pctl_str(rig, "id") != '\0')
			printf("%-16s %-10s\n", pctl_str(rig, "id"),
			    pctl_str(rig, "kind"));
		json_decref(v);
		return PCTL_OK;
	}
	if ((rc = pctl_report(&r)) != PCTL_OK || pc->pc_json) {
		if (rc == PCTL_OK)
			printf("%s\n", r.pr_body != NULL ? r.pr_body : "");
		free(r.pr_body);
		return rc;
	}
	v = json_loads(r.pr_body != NULL ? r.pr_body : "", 0, NULL);
	free(r.pr_body);
	if (v == NULL)
		return PCTL_SERVER;
	a = json_is_array(v) ? v : json_object_get(v, "rigs");
	printf("%-16s %-10s %-14s %9s %-12s %8s %s\n", "id", "kind", "state",
	    "campaign", "phase", "probe_mm", "latched");
	json_array_foreach(a, i, o)
		printf("%-16s %-10s %-14s %9" JSON_INTEGER_FORMAT " %-12s %8.2f "
		    "%s\n", pctl_str(o, "id"), pctl_str(o, "kind"),
		    json_is_string(json_object_get(o, "state")) ?
		    pctl_str(o, "state") : "-",
		    json_integer_value(json_object_get(o, "campaign_id")),
		    *pctl_str(o, "phase") ? pctl_str(o, "phase") : "-",
		    json_number_value(json_object_get(o, "probe_mm")),
		    json_is_true(json_object_get(o, "safety_latched")) ?
		    "yes" : "no");
	json_decref(v);
	return PCTL_OK;
}

/* --- main --------------------------------------------------------------- */

/* Note one place looked at for the token, and what was there. */
static void
pctl_token_tried(struct pctl *pc, const char *where, const char *what)
{
	size_t	n = strlen(pc->pc_token_tried);

	snprintf(pc->pc_token_tried + n, sizeof(pc->pc_token_tried) - n,
	    "%s%s (%s)", n > 0 ? ", " : "", where, what);
}

/*
 * Read the first word of a token file into pc_token.
 * @retval 0 read (pc_token may be empty), -1 cannot open (errno)
 */
static int
pctl_token_read(struct pctl *pc, const char *path)
{
	FILE	*f;

	if ((f = fopen(path, "r")) == NULL)
		return -1;
	if (fgets(pc->pc_token, sizeof(pc->pc_token), f) == NULL)
		pc->pc_token[0] = '\0';
	fclose(f);
	pc->pc_token[strcspn(pc->pc_token, "\r\n \t")] = '\0';
	snprintf(pc->pc_token_from, sizeof(pc->pc_token_from), "%s", path);
	return 0;
}

/* (3) @retval 0, or -1 when the named --token-file cannot be read */
static int
pctl_load_token(struct pctl *pc)
{
	static const char *const files[] = { PCTL_TOKEN_LOCAL,
	    PCTL_TOKEN_SERVICE };
	const char	*env = getenv("PROBED_TOKEN");
	size_t		 i;

	if (pc->pc_token_file != NULL) {
		if (pctl_token_read(pc, pc->pc_token_file) == -1) {
			fprintf(stderr, "probectl: %s: %s\n",
			    pc->pc_token_file, strerror(errno));
			return -1;
		}
		if (pc->pc_token[0] == '\0')
			pctl_token_tried(pc, pc->pc_token_file, "empty");
		return 0;
	}
	pctl_token_tried(pc, "--token-file", "not given");
	if (env != NULL && *env != '\0') {
		snprintf(pc->pc_token, sizeof(pc->pc_token), "%s", env);
		snprintf(pc->pc_token_from, sizeof(pc->pc_token_from),
		    "$PROBED_TOKEN");
		return 0;
	}
	pctl_token_tried(pc, "$PROBED_TOKEN", "unset");
	for (i = 0; i < sizeof(files) / sizeof(files[0]); i++) {
		if (pctl_token_read(pc, files[i]) == -1)
			pctl_token_tried(pc, files[i], strerror(errno));
		else if (pc->pc_token[0] != '\0')
			return 0;
		else
			pctl_token_tried(pc, files[i], "empty");
	}
	return 0;	/* no token: the daemon will say 401, and where we looked */
}

static int
pctl_parse(struct pctl *pc, int argc, char **argv)
{
	const struct pctl_opt	*o;
	const char		*name, *val;
	size_t			 n;
	int			 i;

	for (i = 1; i < argc; i++) {
		if (strncmp(argv[i], "--", 2) != 0 || argv[i][2] == '\0') {
			if (pc->pc_npos == PCTL_MAXPOS)
				return pctl_fail("too many arguments");
			pc->pc_pos[pc->pc_npos++] = argv[i];
			continue;
		}
		name = argv[i] + 2;
		if (strcmp(name, "help") == 0) {
			pctl_usage(stdout);
			exit(PCTL_OK);
		}
		val = strchr(name, '=');
		n = val != NULL ? (size_t)(val - name) : strlen(name);
		for (o = pctl_opts; o->po_name != NULL; o++)
			if (strlen(o->po_name) == n &&
			    strncmp(o->po_name, name, n) == 0)
				break;
		if (o->po_name == NULL)
			return pctl_fail("unknown option --%.*s (see --help)",
			    (int)n, name);
		if (o->po_kind == PO_FLAG) {
			if (val != NULL)
				return pctl_fail("--%s takes no value",
				    o->po_name);
			*(int *)(void *)((char *)pc + o->po_off) = 1;
			continue;
		}
		if (val != NULL)
			val++;
		else if (i + 1 < argc)
			val = argv[++i];
		else
			return pctl_fail("--%s needs a value", o->po_name);
		if (o->po_kind == PO_PROP) {
			if (pc->pc_nprops == PCTL_MAXPROPS)
				return pctl_fail("too many --prop");
			pc->pc_props[pc->pc_nprops++] = val;
		} else
			*(const char **)(void *)((char *)pc + o->po_off) = val;
	}
	return PCTL_OK;
}

int
main(int argc, char **argv)
{
	const struct pctl_cmd	*c;
	struct pctl		 pc;
	int			 rc, words;

	memset(&pc, 0, sizeof(pc));
	if ((rc = pctl_parse(&pc, argc, argv)) != PCTL_OK)
		return rc;
	if (pc.pc_url == NULL)
		pc.pc_url = getenv("PROBED_URL") != NULL &&
		    *getenv("PROBED_URL") != '\0' ? getenv("PROBED_URL") :
		    PCTL_URL_DEFAULT;
	if (pc.pc_npos == 0) {
		pctl_usage(stderr);
		return PCTL_USAGE;
	}
	for (c = pctl_cmds; c->cc_w1 != NULL; c++) {
		if (strcmp(c->cc_w1, pc.pc_pos[0]) != 0)
			continue;
		if (c->cc_w2 != NULL && (pc.pc_npos < 2 ||
		    strcmp(c->cc_w2, pc.pc_pos[1]) != 0))
			continue;
		break;
	}
	if (c->cc_w1 == NULL)
		return pctl_fail("unknown command \"%s%s%s\" (see --help)",
		    pc.pc_pos[0], pc.pc_npos > 1 ? " " : "",
		    pc.pc_npos > 1 ? pc.pc_pos[1] : "");
	words = c->cc_w2 != NULL ? 2 : 1;
	if (pc.pc_npos != words + c->cc_nargs)
		return pctl_fail("usage: probectl %s", c->cc_usage);
	if (pctl_load_token(&pc) == -1)
		return PCTL_IO;
	if (curl_global_init(CURL_GLOBAL_DEFAULT) != 0)
		return PCTL_CONNECT;
	rc = c->cc_fn(&pc);
	curl_global_cleanup();
	explicit_bzero(pc.pc_token, sizeof(pc.pc_token));
	return rc;
}
