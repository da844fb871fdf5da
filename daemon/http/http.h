/*
 * http.h -- the daemon's HTTP API (libmicrohttpd): one route table, one
 * reply vocabulary.  Handlers run on MHD's threads and never touch the
 * experiment: they read the status snapshot or the database through their
 * own read-only connection, and post commands to the main loop.
 */
#ifndef HTTP_H
#define HTTP_H

#include <stddef.h>

struct probed;
struct http;

/*
 * Listen on addr:port (IPv4 literal; 127.0.0.1 by default).
 * @param[in] pd  borrowed for the status snapshot and the command queue
 * @retval 0 / -1 (err says why)
 */
int	http_open(struct http **out, struct probed *pd, const char *addr,
	    int port, char *err, size_t errlen);

/* Stop serving and free.  NULL is fine. */
void	http_close(struct http *h);

/* The port actually bound (useful with port 0). */
int	http_port(const struct http *h);

#endif /* HTTP_H */
