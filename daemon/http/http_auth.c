/*
 * http_auth.c -- the bearer token that guards every state-changing request:
 * load it from its file (creating the file with a fresh random token, mode
 * 0600, if there is none) and check a request's Authorization header in
 * constant time.
 *
 * Invariants: the token is never logged, never echoed in a reply, and is
 * wiped from the stack buffers that held a copy.
 */
#include <sys/random.h>
#include <sys/stat.h>

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include <microhttpd.h>

#include "http_int.h"
#include "log.h"

static int
http_auth_create(const char *path, char *err, size_t errlen)
{
	static const char	 hex[] = "0123456789abcdef";
	unsigned char		 raw[HTTP_TOKEN_LEN / 2];
	char			 tok[HTTP_TOKEN_LEN + 1];
	size_t			 i;
	ssize_t			 n;
	int			 fd, rc = -1;

	if (getrandom(raw, sizeof(raw), 0) != (ssize_t)sizeof(raw)) {
		snprintf(err, errlen, "http: getrandom: %s", strerror(errno));
		return -1;
	}
	for (i = 0; i < sizeof(raw); i++) {
		tok[2 * i] = hex[raw[i] >> 4];
		tok[2 * i + 1] = hex[raw[i] & 15];
	}
	tok[HTTP_TOKEN_LEN] = '\n';
	fd = open(path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
	if (fd == -1) {
		/* lost a race with another creator: read theirs */
		if (errno == EEXIST)
			rc = 0;
		else
			snprintf(err, errlen, "http: token file %s: %s", path,
			    strerror(errno));
		goto out;
	}
	n = write(fd, tok, sizeof(tok));
	if (n != (ssize_t)sizeof(tok) || fsync(fd) == -1) {
		snprintf(err, errlen, "http: token file %s: write: %s", path,
		    strerror(errno));
		close(fd);
		unlink(path);
		goto out;
	}
	close(fd);
	log_info("http: created a new bearer token in %s (mode 0600)", path);
	rc = 0;
out:
	explicit_bzero(raw, sizeof(raw));
	explicit_bzero(tok, sizeof(tok));
	return rc;
}

int
http_auth_load(const char *path, char tok[HTTP_TOKEN_LEN + 1], char *err,
    size_t errlen)
{
	struct stat	 sb;
	char		 buf[256];
	ssize_t		 n;
	size_t		 len;
	int		 fd = -1, rc = -1;

	if (path == NULL || path[0] == '\0') {
		snprintf(err, errlen, "http: no token file configured");
		return -1;
	}
	if (access(path, F_OK) == -1 && http_auth_create(path, err,
	    errlen) == -1)
		return -1;
	if ((fd = open(path, O_RDONLY | O_CLOEXEC)) == -1 ||
	    fstat(fd, &sb) == -1) {
		snprintf(err, errlen, "http: token file %s: %s", path,
		    strerror(errno));
		goto out;
	}
	if ((sb.st_mode & 077) != 0)
		log_warnx("http: token file %s is readable by others "
		    "(mode %03o); chmod 600 it", path,
		    (unsigned int)(sb.st_mode & 0777));
	n = read(fd, buf, sizeof(buf) - 1);
	if (n < 0) {
		snprintf(err, errlen, "http: token file %s: %s", path,
		    strerror(errno));
		goto out;
	}
	len = (size_t)n;
	while (len > 0 && (buf[len - 1] == '\n' || buf[len - 1] == '\r' ||
	    buf[len - 1] == ' ' || buf[len - 1] == '\t'))
		len--;
	if (len < 16 || len > HTTP_TOKEN_LEN) {
		snprintf(err, errlen, "http: token file %s: the token must be "
		    "16 to %d characters on one line", path, HTTP_TOKEN_LEN);
		goto out;
	}
	memset(tok, 0, HTTP_TOKEN_LEN + 1);
	memcpy(tok, buf, len);
	rc = 0;
out:
	explicit_bzero(buf, sizeof(buf));
	if (fd != -1)
		close(fd);
	return rc;
}

int
http_auth_check(const struct http *h, struct MHD_Connection *c)
{
	const char	*v;
	size_t		 i, n, want;
	unsigned int	 diff;

	v = MHD_lookup_connection_value(c, MHD_HEADER_KIND,
	    MHD_HTTP_HEADER_AUTHORIZATION);
	if (v == NULL || strncasecmp(v, "Bearer ", 7) != 0)
		return 0;
	v += 7;
	while (*v == ' ')
		v++;
	n = strnlen(v, HTTP_TOKEN_LEN + 1);
	want = strlen(h->h_token);
	/* Constant time in the token: every byte is compared. */
	diff = (unsigned int)(n ^ want);
	for (i = 0; i < want; i++)
		diff |= (unsigned char)h->h_token[i] ^
		    (unsigned char)(i < n ? v[i] : 0);
	return diff == 0;
}
