/*
 * probed.c -- main(): parse the command line, open the store, the rig link,
 * the built-in simulator (--sim) and the HTTP server, queue what was asked,
 * run the main loop, and tear everything down in reverse order.
 *
 * The only place allowed to exit; the only file-scope state is the signal
 * flag, which the handler sets and the main loop reads.
 */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "args.h"
#include "campaign_doc.h"
#include "cmdq.h"
#include "control.h"
#include "core.h"
#include "dbfile.h"
#include "feed.h"
#include "http.h"
#include "interlock.h"
#include "lab.h"
#include "log.h"
#include "loop.h"
#include "probed.h"
#include "record.h"
#include "report.h"
#include "rig.h"
#include "simnode.h"
#include "store.h"
#include "timeline.h"
#include "topics.h"

/* Set by the signal handler; read by the main loop (see loop.c). */
static volatile sig_atomic_t probed_stop;

enum probed_opt_id {
	OPT_SIM = 1, OPT_DB, OPT_HTTP, OPT_SEED, OPT_PACE, OPT_REALTIME,
	OPT_CAMPAIGN, OPT_ONCE, OPT_DOMAIN, OPT_RIG, OPT_RIG_TIMEOUT,
	OPT_TOKEN_FILE, OPT_FORCE_LIMIT, OPT_LEASE, OPT_MIN_FREE, OPT_VERBOSE, OPT_HELP, OPT_VERSION,
	OPT_DDS_SECURITY, OPT_DDS_INTERFACE, OPT_DDS_PEER
};

static const struct probed_opt {
	const char	*po_name;
	int		 po_has_arg;
	int		 po_id;
	const char	*po_arg;
	const char	*po_help;
} probed_opts[] = {
	{ "sim",	 0, OPT_SIM,	     NULL,	"run the built-in simulator as the rig (in this process)" },
	{ "db",		 1, OPT_DB,	     "PATH",	"the SQLite database (default probed.db)" },
	{ "http",	 1, OPT_HTTP,	     "ADDR:PORT", "serve HTTP there (default 127.0.0.1:8080; port 0: any)" },
	{ "seed",	 1, OPT_SEED,	     "N",	"the simulator's seed (default 1)" },
	{ "pace",	 1, OPT_PACE,	     "X",	"run the simulator at X times real time (default: as fast as it can)" },
	{ "realtime",	 0, OPT_REALTIME,    NULL,	"the same as --pace 1" },
	{ "campaign",	 1, OPT_CAMPAIGN,    "FILE",	"queue the campaign in this JSON file" },
	{ "once",	 0, OPT_ONCE,	     NULL,	"queue the paper's campaign if nothing is unfinished, run the queue dry, print the tables, exit" },
	{ "domain",	 1, OPT_DOMAIN,	     "N",	"DDS domain id (default 0)" },
	{ "rig",	 1, OPT_RIG,	     "ID[,ID...]", "command the rig with this id, or each rig of a list at once, or '*': every rig on the domain, up to 16 (default: the first that reports)" },
	{ "dds-security", 1, OPT_DDS_SECURITY, "DIR",	"secure DDS: authenticate, check permissions, encrypt, with DIR from protocol-defs/security/mkcerts" },
	{ "dds-interface", 1, OPT_DDS_INTERFACE, "ADDR", "DDS on this address or interface instead of loopback (rigs on other hosts)" },
	{ "dds-peer",	 1, OPT_DDS_PEER,    "ADDR",	"a rig host to discover (unicast; up to 16 times)" },
	{ "rig-timeout", 1, OPT_RIG_TIMEOUT, "S",	"give up when no rig reports within S seconds (default 30)" },
	{ "token-file",	 1, OPT_TOKEN_FILE,	     "PATH",	"bearer token for changes over HTTP (default: probed.token beside the db; created 0600)" },
	{ "force-limit", 1, OPT_FORCE_LIMIT, "N",	"safety stop above this tared force (default 5 N, at most 14.7)" },
	{ "lease",	 1, OPT_LEASE,	     "S",	"a rig silent this long faults the trial (default 0.25 s of wall time)" },
	{ "min-free-mb", 1, OPT_MIN_FREE,    "MIB",	"pre-flight: start no trial with less free disk beside the db (default 64)" },
	{ "verbose",	 0, OPT_VERBOSE,     NULL,	"log every transition (also -v)" },
	{ "help",	 0, OPT_HELP,	     NULL,	"print this help and exit (also -h)" },
	{ "version",	 0, OPT_VERSION,     NULL,	"print the version and exit" },
	{ NULL,		 0, 0,		     NULL,	NULL }
};

static void
probed_on_signal(int sig)
{
	(void)sig;
	probed_stop = 1;
}

static void
probed_usage(FILE *out)
{
	const struct probed_opt	*o;
	char			 lhs[48];

	fprintf(out, "usage: probed [options]\n"
	    "Run probe-insertion campaigns on a rig over Cyclone DDS, record "
	    "them in SQLite,\nserve them over HTTP.\n\n");
	for (o = probed_opts; o->po_name != NULL; o++) {
		snprintf(lhs, sizeof(lhs), "--%s%s%s", o->po_name,
		    o->po_arg ? " " : "", o->po_arg ? o->po_arg : "");
		fprintf(out, "  %-22s %s\n", lhs, o->po_help);
	}
	fprintf(out, "\nCYCLONEDDS_URI, if set, replaces the shipped DDS "
	    "configuration (loopback only).\n\nexit status:\n"
	    "  0  --help, --version; stopped by SIGTERM/SIGINT; --once: every "
	    "campaign completed\n"
	    "  1  --once: a campaign did not complete; no rig within "
	    "--rig-timeout;\n     DDS or the main loop failed\n"
	    "  2  refused before anything ran: a bad option or value, a bad "
	    "--campaign file,\n     a database that cannot be opened, is in use, "
	    "corrupt or newer, an HTTP\n     address in use\n");
}

/*
 * The option getopt_long() complained about, as the user wrote it: "-x"
 * for an unknown short option (optopt is its character), else the word
 * in argv (a long option's optopt is its id, below ' ').
 */
static const char *
probed_bad_opt(char **argv, char sh[3])
{
	if (optopt > ' ' && optopt < 0x7f) {
		sh[0] = '-';
		sh[1] = (char)optopt;
		sh[2] = '\0';
		return sh;
	}
	return argv[optind - 1];
}

static void
probed_parse_http(struct probed_config *pc, const char *s)
{
	const char	*colon = strrchr(s, ':');
	size_t		 n;

	if (colon == NULL || colon == s)
		args_die("probed", "--http: \"%s\" is not ADDR:PORT", s);
	n = (size_t)(colon - s);
	if (n >= sizeof(pc->pc_http_addr))
		args_die("probed", "--http: address too long");
	memcpy(pc->pc_http_addr, s, n);
	pc->pc_http_addr[n] = '\0';
	pc->pc_http_port = (int)args_u64("probed", "http", colon + 1, 65535);
}

/* --rig ID[,ID...]: the lab's rigs, each id once. */
static void
probed_parse_rigs(struct probed_config *pc, const char *arg)
{
	const char	*p = arg, *comma;
	size_t		 len;
	int		 i, n = 0;

	if (strcmp(arg, "*") == 0) {
		pc->pc_discover = 1;
		pc->pc_nrigs = 0;
		pc->pc_rig_id[0] = '\0';
		return;
	}
	pc->pc_discover = 0;
	for (;;) {
		comma = strchr(p, ',');
		len = comma != NULL ? (size_t)(comma - p) : strlen(p);
		if (n == PROBED_MAX_RIGS)
			args_die("probed", "--rig: at most %d rigs",
			    PROBED_MAX_RIGS);
		if (len >= sizeof(pc->pc_rig_ids[0]))
			args_die("probed", "--rig: id longer than %zu",
			    sizeof(pc->pc_rig_ids[0]) - 1);
		if (len == 0 && (comma != NULL || n > 0))
			args_die("probed", "--rig: an empty id in \"%s\"", arg);
		memcpy(pc->pc_rig_ids[n], p, len);
		pc->pc_rig_ids[n][len] = '\0';
		for (i = 0; i < n; i++)
			if (strcmp(pc->pc_rig_ids[i], pc->pc_rig_ids[n]) == 0)
				args_die("probed", "--rig: \"%s\" twice",
				    pc->pc_rig_ids[n]);
		n++;
		if (comma == NULL)
			break;
		p = comma + 1;
	}
	pc->pc_nrigs = n;
	snprintf(pc->pc_rig_id, sizeof(pc->pc_rig_id), "%s", pc->pc_rig_ids[0]);
}

static void
probed_parse_args(struct probed_config *pc, int argc, char **argv)
{
	struct option	 lo[sizeof(probed_opts) / sizeof(probed_opts[0])];
	char		 err[1200], sh[3];
	size_t		 i;
	int		 c;

	for (i = 0; probed_opts[i].po_name != NULL; i++) {
		lo[i].name = probed_opts[i].po_name;
		lo[i].has_arg = probed_opts[i].po_has_arg ? required_argument :
		    no_argument;
		lo[i].flag = NULL;
		lo[i].val = probed_opts[i].po_id;
	}
	memset(&lo[i], 0, sizeof(lo[i]));
	opterr = 0;
	/* A leading ':' makes a missing value ':' rather than '?'. */
	while ((c = getopt_long(argc, argv, ":hv", lo, NULL)) != -1) {
		switch (c) {
		case OPT_SIM:
			pc->pc_sim = 1;
			break;
		case OPT_DB:
			if (strlen(optarg) >= sizeof(pc->pc_db) || !*optarg)
				args_die("probed", "--db: bad path");
			snprintf(pc->pc_db, sizeof(pc->pc_db), "%s", optarg);
			break;
		case OPT_HTTP:
			probed_parse_http(pc, optarg);
			break;
		case OPT_SEED:
			pc->pc_seed = args_u64("probed", "seed", optarg,
			    UINT64_MAX);
			break;
		case OPT_PACE:
			pc->pc_pace = args_pos("probed", "pace", optarg);
			break;
		case OPT_REALTIME:
			pc->pc_pace = 1.0;
			break;
		case OPT_CAMPAIGN:
			if (strlen(optarg) >= sizeof(pc->pc_campaign_file))
				args_die("probed", "--campaign: path too long");
			snprintf(pc->pc_campaign_file,
			    sizeof(pc->pc_campaign_file), "%s", optarg);
			break;
		case OPT_ONCE:
			pc->pc_once = 1;
			break;
		case OPT_DOMAIN:
			pc->pc_domain = (uint32_t)args_u64("probed", "domain",
			    optarg, 230);
			break;
		case OPT_RIG:
			probed_parse_rigs(pc, optarg);
			break;
		case OPT_DDS_SECURITY:
			if (topics_security(optarg, err, sizeof(err)) == -1)
				args_die("probed", "--dds-security: %s", err);
			break;
		case OPT_DDS_INTERFACE:
		case OPT_DDS_PEER:
			if ((c == OPT_DDS_PEER ? topics_net_peer(optarg, err,
			    sizeof(err)) : topics_net_interface(optarg, err,
			    sizeof(err))) == -1)
				args_die("probed", "%s", err);
			break;
		case OPT_RIG_TIMEOUT:
			pc->pc_rig_timeout_s = args_pos("probed", "rig-timeout",
			    optarg);
			break;
		case OPT_TOKEN_FILE:
			if (strlen(optarg) >= sizeof(pc->pc_token_file) ||
			    !*optarg)
				args_die("probed", "--token-file: bad path");
			snprintf(pc->pc_token_file, sizeof(pc->pc_token_file),
			    "%s", optarg);
			break;
		case OPT_FORCE_LIMIT:
			pc->pc_force_limit_n = args_pos("probed", "force-limit",
			    optarg);
			if (pc->pc_force_limit_n > INTERLOCK_SENSOR_MAX_N)
				args_die("probed", "--force-limit: %s N is above "
				    "the sensor's %.1f N range", optarg,
				    INTERLOCK_SENSOR_MAX_N);
			break;
		case OPT_MIN_FREE:
			pc->pc_min_free_mb = (double)args_u64("probed",
			    "min-free-mb", optarg, UINT64_C(1) << 40);
			break;
		case OPT_LEASE:
			pc->pc_lease_s = args_pos("probed", "lease", optarg);
			break;
		case 'v':
		case OPT_VERBOSE:
			pc->pc_verbose = 1;
			break;
		case 'h':
		case OPT_HELP:
			probed_usage(stdout);
			exit(0);
		case OPT_VERSION:
			printf("probed %s\n", PROBED_VERSION);
			exit(0);
		case ':':
			args_die("probed", "option %s needs a value",
			    probed_bad_opt(argv, sh));
		default:
			args_die("probed", "unknown option %s",
			    probed_bad_opt(argv, sh));
		}
	}
	if (pc->pc_sim && topics_secure())
		args_die("probed", "--dds-security with --sim: Cyclone 0.10 "
		    "refuses the in-process simulator's endpoints; run it as "
		    "probesim --dds-security DIR");
	if (pc->pc_sim && pc->pc_discover)
		args_die("probed", "--rig '*' with --sim: name the simulated rigs "
		    "(--rig a,b,c)");
	if (optind < argc)
		args_die("probed", "unexpected argument \"%s\"", argv[optind]);
}

/* The token file's default: probed.token in the database's directory. */
static void
probed_default_token(struct probed_config *pc)
{
	const char	*slash = strrchr(pc->pc_db, '/');
	int		 dir = slash != NULL ? (int)(slash - pc->pc_db) : 0;

	if (slash == NULL)
		snprintf(pc->pc_token_file, sizeof(pc->pc_token_file),
		    "probed.token");
	else if (snprintf(pc->pc_token_file, sizeof(pc->pc_token_file),
	    "%.*s/probed.token", dir, pc->pc_db) >=
	    (int)sizeof(pc->pc_token_file))
		args_die("probed", "--db: path too long for the token file");
}

/* Read a campaign file and queue it.  @retval 0 / -1 (logged) */
static int
probed_queue_file(struct probed *pd, const char *path)
{
	struct campaign_spec	 cs;
	char			 err[CAMPAIGN_ERR_LEN], *buf = NULL;
	size_t			 n = 0, cap = 0;
	FILE			*f;
	int			 rc = -1;

	if ((f = fopen(path, "r")) == NULL) {
		log_warnx("campaign %s: %s", path, strerror(errno));
		return -1;
	}
	for (;;) {
		if (n == cap) {
			char *nb;

			cap = cap ? cap * 2 : 4096;
			if (cap > 1 << 20 || (nb = realloc(buf, cap)) == NULL) {
				log_warnx("campaign %s: too large", path);
				goto done;
			}
			buf = nb;
		}
		n += fread(buf + n, 1, cap - n, f);
		if (ferror(f)) {
			log_warnx("campaign %s: %s", path, strerror(errno));
			goto done;
		}
		if (feof(f))
			break;
	}
	if (campaign_spec_parse(buf, n, &cs, err) != 0) {
		log_warnx("campaign %s: %s", path, err);
		goto done;
	}
	rc = control_queue(pd, &cs) == -1 ? -1 : 0;
done:
	free(buf);
	fclose(f);
	return rc;
}

/* --once: queue the paper's campaign unless something is unfinished. */
static int
probed_queue_default(struct probed *pd)
{
	struct campaign_spec	 cs;
	char			*spec = NULL, status[16];
	int64_t			 id;
	int			 rc;

	if ((rc = store_campaign_next(pd->pd_store, NULL, &id, &spec, status,
	    NULL)) == -1)
		return -1;
	free(spec);
	if (rc == 1)
		return 0;
	campaign_spec_default(&cs);
	return control_queue(pd, &cs) == -1 ? -1 : 0;
}

int
main(int argc, char **argv)
{
	struct probed		*pd;
	struct core_config	 cf;
	struct sigaction	 sa;
	char			 err[STORE_ERR_LEN];
	int			 i, rc = PROBED_EXIT_FAILED;

	if ((pd = calloc(1, sizeof(*pd))) == NULL) {
		fprintf(stderr, "probed: out of memory\n");
		return 1;
	}
	snprintf(pd->pd_cfg.pc_db, sizeof(pd->pd_cfg.pc_db), "probed.db");
	snprintf(pd->pd_cfg.pc_http_addr, sizeof(pd->pd_cfg.pc_http_addr),
	    "127.0.0.1");
	pd->pd_cfg.pc_http_port = 8080;
	pd->pd_cfg.pc_seed = 1;
	pd->pd_cfg.pc_rig_timeout_s = 30;
	pd->pd_cfg.pc_force_limit_n = INTERLOCK_FORCE_N;
	pd->pd_cfg.pc_lease_s = 0.25;
	pd->pd_cfg.pc_min_free_mb = 64;
	pd->pd_cfg.pc_nrigs = 1;
	probed_parse_args(&pd->pd_cfg, argc, argv);
	if (pd->pd_cfg.pc_token_file[0] == '\0')
		probed_default_token(&pd->pd_cfg);
	log_init(pd->pd_cfg.pc_verbose ? LOG_L_DEBUG : LOG_L_INFO, "probed");
	pd->pd_stop = &probed_stop;
	cf.cf_force_limit_n = pd->pd_cfg.pc_force_limit_n;
	cf.cf_min_free_mb = pd->pd_cfg.pc_min_free_mb;
	cf.cf_lease_ns = (int64_t)(pd->pd_cfg.pc_lease_s * 1e9);
	pd->pd_lab = pd->pd_cfg.pc_nrigs > 1 || pd->pd_cfg.pc_discover;
	pd->pd_lab_settle = pd->pd_lab;	/* lab.c (5): at start-up too */
	if ((pd->pd_rigs = calloc(pd->pd_cfg.pc_discover ? PROBED_MAX_RIGS :
	    (size_t)pd->pd_cfg.pc_nrigs, sizeof(*pd->pd_rigs))) == NULL) {
		log_warnx("out of memory");
		goto out;
	}

	memset(&sa, 0, sizeof(sa));
	sa.sa_handler = probed_on_signal;
	sigemptyset(&sa.sa_mask);
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	signal(SIGPIPE, SIG_IGN);

	if (status_init(&pd->pd_status) == -1 ||
	    cmdq_init(&pd->pd_cmdq) == -1) {
		log_warnx("cannot initialise mutexes");
		goto out;
	}
	status_set_rigs(&pd->pd_status, pd->pd_cfg.pc_nrigs);
	atomic_init(&pd->pd_wake, NULL);
	if (feed_open(&pd->pd_feed, 4096) == -1) {
		log_warnx("cannot allocate the live feed");
		goto out;
	}
	store_library_init();
	/* Refusals at start-up are exit 2, like a bad option (README). */
	if (dbfile_open(&pd->pd_dbfile, pd->pd_cfg.pc_db, err,
	    sizeof(err)) == -1 ||
	    store_open(&pd->pd_store, pd->pd_cfg.pc_db, err) == -1) {
		log_warnx("%s", err);
		rc = PROBED_EXIT_REFUSED;
		goto out;
	}
	if (store_open_note(pd->pd_store) != NULL)
		log_warnx("database %s: %s", pd->pd_cfg.pc_db,
		    store_open_note(pd->pd_store));
	pd->pd_core_cfg = &cf;
	for (i = 0; i < pd->pd_cfg.pc_nrigs; i++)
		if (lab_open_rig(pd, pd->pd_cfg.pc_rig_ids[i]) == -1)
			goto out;
	if (pd->pd_cfg.pc_discover && rig_scan_open(&pd->pd_scan,
	    pd->pd_cfg.pc_domain, err, sizeof(err)) == -1) {
		log_warnx("%s", err);
		goto out;
	}
	if (http_open(&pd->pd_http, pd, pd->pd_cfg.pc_http_addr,
	    pd->pd_cfg.pc_http_port, err, sizeof(err)) == -1) {
		log_warnx("%s", err);
		rc = PROBED_EXIT_REFUSED;
		goto out;
	}
	/* One line that says where everything is (issue 16). */
	log_info("serving http://%s:%d/ database %s token file %s "
	    "DDS domain %u", pd->pd_cfg.pc_http_addr, http_port(pd->pd_http),
	    pd->pd_cfg.pc_db, pd->pd_cfg.pc_token_file,
	    (unsigned)pd->pd_cfg.pc_domain);
	if (store_begin(pd->pd_store) == -1)
		goto out;
	if (pd->pd_cfg.pc_campaign_file[0] != '\0' &&
	    probed_queue_file(pd, pd->pd_cfg.pc_campaign_file) == -1) {
		rc = PROBED_EXIT_REFUSED;	/* a bad value, as an option's */
		goto out;
	}
	if (pd->pd_cfg.pc_once && pd->pd_cfg.pc_campaign_file[0] == '\0' &&
	    probed_queue_default(pd) == -1)
		goto out;
	if (store_commit(pd->pd_store) == -1)
		goto out;
	/* From here the writer thread records (record.h, storage/writer.h). */
	if (record_open(pd) == -1)
		goto out;

	if (loop_run(pd) == -1) {
		/* A DDS or store failure ended the loop: leave the rigs at rest. */
		for (i = 0; i < pd->pd_nrigs; i++)
			(void)rig_stop_all(pd->pd_rigs[i].pr_rig, 0);
		(void)record_close(pd);
		(void)store_commit(pd->pd_store);
		goto out;
	}
	(void)record_close(pd);	/* the report reads what it committed */
	/*
	 * A signal is an orderly end: 0, whatever campaigns ended before.
	 * --once promises 0 only if every campaign it ran completed.
	 */
	rc = PROBED_EXIT_OK;
	if (pd->pd_cfg.pc_once) {
		for (i = 0; i < pd->pd_nran; i++)
			(void)report_campaign(pd->pd_store, pd->pd_ran[i],
			    stdout);
		printf("\ndatabase: %s\n", pd->pd_cfg.pc_db);
		if (probed_stop)
			rc = PROBED_EXIT_FAILED;
		for (i = 0; i < pd->pd_nrigs; i++)
			if (pd->pd_rigs[i].pr_core->co_failed)
				rc = PROBED_EXIT_FAILED;
	}
out:
	cmdq_close(&pd->pd_cmdq);	/* no write waits for a loop that is gone */
	http_close(pd->pd_http);
	for (i = 0; pd->pd_rigs != NULL && i < pd->pd_nrigs; i++)
		lab_close_rig(&pd->pd_rigs[i]);
	rig_scan_close(pd->pd_scan);
	(void)record_close(pd);
	free(pd->pd_rigs);
	store_close(pd->pd_store);
	dbfile_close(pd->pd_dbfile);	/* after the store: see dbfile.h */
	feed_close(pd->pd_feed);
	status_destroy(&pd->pd_status);
	cmdq_destroy(&pd->pd_cmdq);
	free(pd);
	topics_fini();
	return rc;
}
