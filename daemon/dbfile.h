/*
 * dbfile.h -- hold the database file: exclusively for as long as the daemon
 * runs, and notice when its path no longer names the file held.
 */
#ifndef DBFILE_H
#define DBFILE_H

#include <stddef.h>

struct dbfile;

/*
 * Open (creating if need be) the database file at path and take an
 * exclusive flock(2) on it, before SQLite touches the file.  The OS drops
 * the lock when the process ends however it ends, so nothing is stale
 * after a kill -9.  flock locks are independent of SQLite's fcntl locks.
 *
 * @param[out] out    the held file; NULL on failure
 * @param[in]  path   the database file
 * @param[out] err    a one-line reason naming the file (and the holder's
 *                    pid when another process holds it), on failure
 * @param[in]  errlen bytes of err
 * @retval  0 held
 * @retval -1 cannot open the file, or another process holds it
 */
int	dbfile_open(struct dbfile **out, const char *path, char *err,
	    size_t errlen);

/*
 * Compare the file held with what the path names now (stat(2) of the
 * path against fstat(2) of the descriptor held).
 *
 * @param[in]  df   from dbfile_open()
 * @param[out] why  on -1: "deleted" or "replaced by another file", a sentence
 * @retval  0 the path still names the file held
 * @retval -1 it does not: the file was unlinked, renamed or replaced
 */
int	dbfile_check(const struct dbfile *df, char *why, size_t len);

/*
 * Release the lock and free.  Call after the store is closed: closing a
 * descriptor of the file drops the process's fcntl locks on it, SQLite's
 * included.  Accepts NULL.
 */
void	dbfile_close(struct dbfile *df);

#endif /* DBFILE_H */
