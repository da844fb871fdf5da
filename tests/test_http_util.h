/*
 * test_http_util.h -- the harness the HTTP tests share: run a real
 * build/probed --sim child on a temporary database, talk to it over
 * 127.0.0.1 with libcurl, stop it.  Header-only (static inline), included
 * by each tests/test_http*.c.
 *
 * Each test binary uses its own DDS domain and port, so the binaries can
 * run side by side.  The daemon's log goes to <dir>/probed.log; the token
 * file is <dir>/token.
 */
#ifndef TEST_HTTP_UTIL_H
#define TEST_HTTP_UTIL_H

#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <curl/curl.h>
#include <jansson.h>

struct th_daemon {
	pid_t	td_pid;
	int	td_port;
	int	td_domain;
	char	td_dir[256];
	char	td_db[PATH_MAX];
	char	td_bin[PATH_MAX];	/* the build directory */
	char	td_url[64];
	char	td_token[128];
};

struct th_resp {
	long	 tr_status;
	char	*tr_body;
	size_t	 tr_len;
	char	 tr_etag[64];
	char	 tr_ctype[128];
	char	 tr_location[128];
	char	 tr_allow[64];
	double	 tr_secs;
};

static inline void
th_sleep_ms(long ms)
{
	struct timespec	ts = { ms / 1000, (ms % 1000) * 1000000L };

	nanosleep(&ts, NULL);
}

static inline double
th_now(void)
{
	struct timespec	ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* The build directory: the test binary lives in <build>/tests/. */
static inline void
th_build_dir(char out[PATH_MAX])
{
	char	exe[PATH_MAX], *p;
	ssize_t	n;

	n = readlink("/proc/self/exe", exe, sizeof(exe) - 1);
	if (n <= 0) {
		snprintf(out, PATH_MAX, "build");
		return;
	}
	exe[n] = '\0';
	if ((p = strrchr(exe, '/')) != NULL)
		*p = '\0';
	if ((p = strrchr(exe, '/')) != NULL)
		*p = '\0';
	snprintf(out, PATH_MAX, "%s", exe);
}

static inline size_t
th_body_cb(char *ptr, size_t size, size_t nmemb, void *arg)
{
	struct th_resp	*r = arg;
	size_t		 n = size * nmemb;
	char		*nb;

	if ((nb = realloc(r->tr_body, r->tr_len + n + 1)) == NULL)
		return 0;
	memcpy(nb + r->tr_len, ptr, n);
	r->tr_len += n;
	nb[r->tr_len] = '\0';
	r->tr_body = nb;
	return n;
}

static inline void
th_hdr_copy(const char *line, size_t n, const char *name, char *out,
    size_t outlen)
{
	size_t	k = strlen(name);

	if (n <= k || strncasecmp(line, name, k) != 0)
		return;
	line += k;
	n -= k;
	while (n > 0 && *line == ' ') {
		line++;
		n--;
	}
	while (n > 0 && (line[n - 1] == '\r' || line[n - 1] == '\n'))
		n--;
	if (n >= outlen)
		n = outlen - 1;
	memcpy(out, line, n);
	out[n] = '\0';
}

static inline size_t
th_hdr_cb(char *ptr, size_t size, size_t nmemb, void *arg)
{
	struct th_resp	*r = arg;
	size_t		 n = size * nmemb;

	th_hdr_copy(ptr, n, "ETag:", r->tr_etag, sizeof(r->tr_etag));
	th_hdr_copy(ptr, n, "Content-Type:", r->tr_ctype, sizeof(r->tr_ctype));
	th_hdr_copy(ptr, n, "Location:", r->tr_location,
	    sizeof(r->tr_location));
	th_hdr_copy(ptr, n, "Allow:", r->tr_allow, sizeof(r->tr_allow));
	return n;
}

static inline void
th_resp_free(struct th_resp *r)
{
	free(r->tr_body);
	memset(r, 0, sizeof(*r));
}

/*
 * One request.  hdrs: NULL-terminated extra header lines (may be NULL);
 * auth: send the daemon's bearer token; body may be NULL.
 * @retval the HTTP status, or -1 (no answer)
 */
static inline long
th_http(const struct th_daemon *d, const char *method, const char *path,
    const char *const *hdrs, int auth, const char *body, size_t blen,
    struct th_resp *r)
{
	CURL			*c;
	struct curl_slist	*sl = NULL;
	char			 url[1024], h[256];
	double			 t0;
	CURLcode		 rc;
	int			 i;

	memset(r, 0, sizeof(*r));
	if ((c = curl_easy_init()) == NULL)
		return -1;
	snprintf(url, sizeof(url), "%s%s", d->td_url, path);
	curl_easy_setopt(c, CURLOPT_URL, url);
	curl_easy_setopt(c, CURLOPT_CUSTOMREQUEST, method);
	curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, th_body_cb);
	curl_easy_setopt(c, CURLOPT_WRITEDATA, r);
	curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, th_hdr_cb);
	curl_easy_setopt(c, CURLOPT_HEADERDATA, r);
	curl_easy_setopt(c, CURLOPT_TIMEOUT, 30L);
	curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
	if (strcmp(method, "HEAD") == 0)
		curl_easy_setopt(c, CURLOPT_NOBODY, 1L);
	if (body != NULL) {
		curl_easy_setopt(c, CURLOPT_POSTFIELDS, body);
		curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE_LARGE,
		    (curl_off_t)blen);
		sl = curl_slist_append(sl, "Content-Type: application/json");
	}
	sl = curl_slist_append(sl, "Expect:");
	for (i = 0; hdrs != NULL && hdrs[i] != NULL; i++)
		sl = curl_slist_append(sl, hdrs[i]);
	if (auth) {
		snprintf(h, sizeof(h), "Authorization: Bearer %s", d->td_token);
		sl = curl_slist_append(sl, h);
	}
	curl_easy_setopt(c, CURLOPT_HTTPHEADER, sl);
	t0 = th_now();
	rc = curl_easy_perform(c);
	r->tr_secs = th_now() - t0;
	if (rc == CURLE_OK)
		curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &r->tr_status);
	else
		r->tr_status = -1;
	curl_slist_free_all(sl);
	curl_easy_cleanup(c);
	if (r->tr_body == NULL && (r->tr_body = calloc(1, 1)) == NULL)
		return -1;
	return r->tr_status;
}

/* GET path and parse the body as JSON; NULL unless the status is want. */
static inline json_t *
th_get_json(const struct th_daemon *d, const char *path, long want)
{
	struct th_resp	r;
	json_t		*v = NULL;

	if (th_http(d, "GET", path, NULL, 0, NULL, 0, &r) == want)
		v = json_loads(r.tr_body, 0, NULL);
	if (v == NULL)
		fprintf(stderr, "th_get_json %s: status %ld: %.300s\n", path,
		    r.tr_status, r.tr_body != NULL ? r.tr_body : "");
	th_resp_free(&r);
	return v;
}

/* Run argv (a NULL-terminated list) with output to log; the pid. */
static inline pid_t
th_spawn(char *const argv[], const char *log)
{
	pid_t	pid;
	int	fd;

	if ((pid = fork()) != 0)
		return pid;
	if ((fd = open(log, O_WRONLY | O_CREAT | O_APPEND, 0644)) != -1) {
		dup2(fd, 1);
		dup2(fd, 2);
		close(fd);
	}
	execv(argv[0], argv);
	_exit(127);
}

static inline int
th_write_file(const char *path, const char *s)
{
	FILE	*f;

	if ((f = fopen(path, "w")) == NULL)
		return -1;
	fputs(s, f);
	return fclose(f) == 0 ? 0 : -1;
}

/*
 * Fill the daemon's database by running campaign (a JSON document) with
 * --once before the serving daemon starts.  @retval 0 / -1
 */
static inline int
th_populate(struct th_daemon *d, const char *campaign)
{
	char	 prog[PATH_MAX + 16], file[PATH_MAX + 16], dom[16], log[PATH_MAX + 16];
	char	*argv[16];
	int	 st, n = 0;
	pid_t	 pid;

	snprintf(prog, sizeof(prog), "%s/probed", d->td_bin);
	snprintf(file, sizeof(file), "%s/campaign.json", d->td_dir);
	snprintf(log, sizeof(log), "%s/populate.log", d->td_dir);
	snprintf(dom, sizeof(dom), "%d", d->td_domain);
	if (th_write_file(file, campaign) == -1)
		return -1;
	argv[n++] = prog;
	argv[n++] = (char *)"--sim";
	argv[n++] = (char *)"--once";
	argv[n++] = (char *)"--campaign";
	argv[n++] = file;
	argv[n++] = (char *)"--db";
	argv[n++] = d->td_db;
	argv[n++] = (char *)"--http";
	argv[n++] = (char *)"127.0.0.1:0";
	argv[n++] = (char *)"--domain";
	argv[n++] = dom;
	argv[n] = NULL;
	if ((pid = th_spawn(argv, log)) == -1 || waitpid(pid, &st, 0) == -1)
		return -1;
	return WIFEXITED(st) && WEXITSTATUS(st) == 0 ? 0 : -1;
}

/*
 * Make a temporary directory, optionally fill the database, start
 * build/probed --sim serving on 127.0.0.1:port, wait until it answers and
 * sees the rig, read the token.  @retval 0 / -1
 */
static inline int
th_start(struct th_daemon *d, int port, int domain, const char *campaign)
{
	char	 prog[PATH_MAX + 16], http[32], dom[16], log[PATH_MAX + 16];
	char	 tok[PATH_MAX + 16];
	char	*argv[16];
	struct th_resp r;
	FILE	*f;
	int	 i, n = 0;

	memset(d, 0, sizeof(*d));
	curl_global_init(CURL_GLOBAL_DEFAULT);
	d->td_port = port;
	d->td_domain = domain;
	th_build_dir(d->td_bin);
	snprintf(d->td_dir, sizeof(d->td_dir), "/tmp/probed-test-XXXXXX");
	if (mkdtemp(d->td_dir) == NULL)
		return -1;
	snprintf(d->td_db, sizeof(d->td_db), "%s/p.db", d->td_dir);
	snprintf(d->td_url, sizeof(d->td_url), "http://127.0.0.1:%d", port);
	if (campaign != NULL && th_populate(d, campaign) == -1) {
		fprintf(stderr, "th_start: populating %s failed\n", d->td_db);
		return -1;
	}
	snprintf(prog, sizeof(prog), "%s/probed", d->td_bin);
	snprintf(http, sizeof(http), "127.0.0.1:%d", port);
	snprintf(dom, sizeof(dom), "%d", domain);
	snprintf(log, sizeof(log), "%s/probed.log", d->td_dir);
	snprintf(tok, sizeof(tok), "%s/token", d->td_dir);
	argv[n++] = prog;
	argv[n++] = (char *)"--sim";
	argv[n++] = (char *)"--db";
	argv[n++] = d->td_db;
	argv[n++] = (char *)"--http";
	argv[n++] = http;
	argv[n++] = (char *)"--domain";
	argv[n++] = dom;
	argv[n++] = (char *)"--token-file";
	argv[n++] = tok;
	argv[n] = NULL;
	if ((d->td_pid = th_spawn(argv, log)) == -1)
		return -1;
	for (i = 0; i < 1200; i++) {	/* 60 s on a busy machine */
		th_sleep_ms(50);
		if (th_http(d, "GET", "/status", NULL, 0, NULL, 0, &r) == 200 &&
		    strstr(r.tr_body, "\"waiting_rig\"") == NULL &&
		    strstr(r.tr_body, "\"starting\"") == NULL) {
			th_resp_free(&r);
			break;
		}
		th_resp_free(&r);
	}
	if (i == 1200)		/* never came up: fail, do not go on */
		return -1;
	if ((f = fopen(tok, "r")) == NULL)
		return -1;
	if (fgets(d->td_token, sizeof(d->td_token), f) == NULL) {
		fclose(f);
		return -1;
	}
	fclose(f);
	d->td_token[strcspn(d->td_token, "\r\n")] = '\0';
	return 0;
}

/*
 * A test group's setup: th_start(), saying where to look when it fails.
 * @retval 0 / -1 (as cmocka's group setup wants)
 */
static inline int
th_group_start(struct th_daemon *d, int port, int domain, const char *campaign)
{
	if (th_start(d, port, domain, campaign) == -1) {
		fprintf(stderr, "cannot start the daemon (see %s)\n", d->td_dir);
		return -1;
	}
	return 0;
}

/* Stop the daemon (SIGTERM, then SIGKILL) and remove its directory. */
static inline void
th_stop(struct th_daemon *d)
{
	char	cmd[PATH_MAX + 16];
	int	i, st;

	if (d->td_pid > 0) {
		kill(d->td_pid, SIGTERM);
		for (i = 0; i < 600; i++) {	/* 30 s */
			if (waitpid(d->td_pid, &st, WNOHANG) == d->td_pid)
				break;
			th_sleep_ms(50);
		}
		if (i == 600) {
			kill(d->td_pid, SIGKILL);
			waitpid(d->td_pid, &st, 0);
		}
		d->td_pid = 0;
	}
	if (getenv("PROBED_TEST_KEEP") == NULL && d->td_dir[0] != '\0') {
		snprintf(cmd, sizeof(cmd), "rm -rf '%s'", d->td_dir);
		if (system(cmd) != 0)
			fprintf(stderr, "th_stop: cannot remove %s\n", d->td_dir);
	}
	curl_global_cleanup();
}

/* Poll /status until the daemon is idle with no queue; -1 on timeout. */
static inline int
th_wait_idle(const struct th_daemon *d, double timeout_s)
{
	json_t		*v;
	const char	*st;
	double		 t0 = th_now();
	int		 idle;

	while (th_now() - t0 < timeout_s) {
		if ((v = th_get_json(d, "/status", 200)) != NULL) {
			st = json_string_value(json_object_get(v, "state"));
			idle = st != NULL && strcmp(st, "idle") == 0 &&
			    json_integer_value(json_object_get(v,
			    "campaigns_queued")) == 0;
			json_decref(v);
			if (idle)
				return 0;
		}
		th_sleep_ms(100);
	}
	return -1;
}

#endif /* TEST_HTTP_UTIL_H */
