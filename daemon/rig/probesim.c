/*
 * probesim.c -- main() of the simulator as its own process: the same node
 * that probed --sim runs in a thread, as a separate DDS participant in a
 * separate process, exactly where a hardware bridge would be.
 */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "args.h"
#include "log.h"
#include "simnode.h"
#include "simrig.h"
#include "vocab.h"
#include "topics.h"

/* The node, for the signal handler's simnode_stop() (a guard condition). */
/* Set by the signal handler, polled by simnode_run(); the only static. */
static volatile sig_atomic_t probesim_signalled;

static void
probesim_on_signal(int sig)
{
	(void)sig;
	probesim_signalled = 1;		/* simnode_run() polls it */
}

static void
probesim_usage(FILE *out)
{
	fprintf(out, "usage: probesim [options]\n"
	    "The built-in friction/viscoelastic simulator as a rig on the "
	    "probed DDS topics.\n\n"
	    "  --seed N        the model's seed (default 1)\n"
	    "  --pace X        run at X times real time (default: as fast as "
	    "the daemon grants)\n"
	    "  --realtime      the same as --pace 1\n"
	    "  --domain N      DDS domain id (default 0)\n"
	    "  --rig ID        this rig's id (default sim0)\n"
	    "  --dds-security DIR  secure DDS with this rig's identity, DIR/rig-ID\n"
	    "                  (else DIR/rig; see protocol-defs/security/mkcerts)\n"
	    "  --dds-interface ADDR  DDS on this address or interface instead of\n"
	    "                  loopback (a rig on another host than the daemon)\n"
	    "  --dds-peer ADDR the daemon's host, for discovery (unicast; may be\n"
	    "                  given up to 16 times)\n"
	    "  --hardware-like behave as a real rig: report RIG_HARDWARE, run in\n"
	    "                  real time (x --pace) ignoring time grants, limit\n"
	    "                  acceleration (50 mm/s^2), 20 ms command lag, 0.01 mm\n"
	    "                  encoders; samples are the operator's to confirm\n"
	    "  --data-late MS  (with --hardware-like) write force and displacement\n"
	    "                  MS ms of wall time after the states that count\n"
	    "                  them, as over a slow link (the contract allows\n"
	    "                  up to 1 s of rig time, R21; at most 5000)\n"
	    "  --clock-origin S (with --hardware-like) the rig's clock starts at S\n"
	    "                  seconds (a bridge may count from any epoch, e.g.\n"
	    "                  the Unix epoch: --clock-origin now); default 0\n"
	    "  --force-limit N rig-side safety latch above N newtons (default 5)\n"
	    "  --max-travel MM refuse targets beyond MM (default 88.2, at most 130)\n"
	    "  --max-lead MM   refuse a segment leading another by more than MM\n"
	    "                  (the longest reciprocal stroke; default 10)\n"
	    "  --max-speed MM_S refuse moves faster than MM_S (default 20)\n"
	    "  --fault F       inject a fault, F = KIND@SECONDS[:ARG], SECONDS of\n"
	    "                  rig time after the first move: dropout@S (leave the\n"
	    "                  domain), silent@S, stuck@S:SEG, spike@S:NEWTONS,\n"
	    "                  nan@S, gap@S, dup@S, backwards@S, nostart,\n"
	    "                  latestart@S (no force until S s after the first\n"
	    "                  heartbeat, not the first move), nanpos@S:SEG\n"
	    "                  (SEG's position reads NaN for 1 s), clockback@S[:SEC]\n"
	    "                  (the clock steps back SEC s, default 2), or\n"
	    "                  seqreset@S (the force counter starts again at 0);\n"
	    "                  may be given up to 8 times\n"
	    "  --break WHAT    break the contract as a bad bridge would, to see\n"
	    "                  build/rigcheck fail: retract (CMD_RETRACT ignored),\n"
	    "                  completed (completed_cmd_id never set), backwards\n"
	    "                  (every 10th state 150 ms in the past), travel\n"
	    "                  (moves beyond --max-travel run), staterate (states\n"
	    "                  every 200 ms), watchdog (none), batch (force\n"
	    "                  written 999 samples at a time), overcount (states\n"
	    "                  count 1e9 samples more than written, a counter\n"
	    "                  from another origin), announce (no state at start\n"
	    "                  nor at a new session); may be repeated\n"
	    "  --verbose, -v   log more\n"
	    "  --help, -h      print this help and exit\n");
}

int
main(int argc, char **argv)
{
	static const struct option lo[] = {
		{ "seed", required_argument, NULL, 's' },
		{ "pace", required_argument, NULL, 'p' },
		{ "realtime", no_argument, NULL, 'r' },
		{ "domain", required_argument, NULL, 'd' },
		{ "rig", required_argument, NULL, 'i' },
		{ "dds-security", required_argument, NULL, 'S' },
		{ "dds-interface", required_argument, NULL, 'I' },
		{ "dds-peer", required_argument, NULL, 'P' },
		{ "hardware-like", no_argument, NULL, 'H' },
		{ "data-late", required_argument, NULL, 'D' },
		{ "clock-origin", required_argument, NULL, 'O' },
		{ "force-limit", required_argument, NULL, 'F' },
		{ "max-travel", required_argument, NULL, 'T' },
		{ "max-lead", required_argument, NULL, 'L' },
		{ "max-speed", required_argument, NULL, 'V' },
		{ "fault", required_argument, NULL, 'f' },
		{ "break", required_argument, NULL, 'B' },
		{ "verbose", no_argument, NULL, 'v' },
		{ "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 }
	};
	struct simnode_config	 sc;
	struct sigaction	 sa;
	struct simnode		*node = NULL;
	char			 err[256];
	int			 c, rc;

	memset(&sc, 0, sizeof(sc));
	simnode_config_default(&sc);
	sc.sc_seed = 1;
	snprintf(sc.sc_rig_id, sizeof(sc.sc_rig_id), "sim0");
	opterr = 0;
	while ((c = getopt_long(argc, argv, "hv", lo, NULL)) != -1) {
		switch (c) {
		case 's':
			sc.sc_seed = args_u64("probesim", "seed", optarg, UINT64_MAX);
			break;
		case 'p':
			sc.sc_pace = args_pos("probesim", "pace", optarg);
			break;
		case 'r':
			sc.sc_pace = 1;
			break;
		case 'd':
			sc.sc_domain = (uint32_t)args_u64("probesim", "domain", optarg,
			    230);
			break;
		case 'i':
			if (strlen(optarg) >= sizeof(sc.sc_rig_id) || !*optarg)
				args_die("probesim", "--rig: bad id");
			snprintf(sc.sc_rig_id, sizeof(sc.sc_rig_id), "%s", optarg);
			break;
		case 'S':
			if (topics_security(optarg, err, sizeof(err)) == -1)
				args_die("probesim", "--dds-security: %s", err);
			break;
		case 'I':
			if (topics_net_interface(optarg, err, sizeof(err)) == -1)
				args_die("probesim", "--dds-interface: %s", err);
			break;
		case 'P':
			if (topics_net_peer(optarg, err, sizeof(err)) == -1)
				args_die("probesim", "--dds-peer: %s", err);
			break;
		case 'H':
			sc.sc_hardware_like = 1;
			break;
		case 'O':
			if (strcmp(optarg, "now") == 0) {
				struct timespec	ts;

				clock_gettime(CLOCK_REALTIME, &ts);
				sc.sc_clock0_ns = (int64_t)ts.tv_sec * 1000000000;
			} else {
				double	s0 = args_pos("probesim", "clock-origin",
				    optarg);

				if (s0 > 4e9)	/* room for the run: int64 ns */
					args_die("probesim", "--clock-origin: "
					    "at most 4e9 s");
				sc.sc_clock0_ns = (int64_t)(s0 * 1e9);
			}
			break;
		case 'D':
			sc.sc_data_late_ns = (int64_t)args_u64("probesim",
			    "data-late", optarg, 5000) * 1000000;
			break;
		case 'F':
			sc.sc_force_limit_n = args_pos("probesim", "force-limit",
			    optarg);
			if (sc.sc_force_limit_n > VOCAB_SENSOR_MAX_N)
				args_die("probesim", "--force-limit: above the "
				    "sensor's 14.7 N");
			break;
		case 'T':
			sc.sc_max_travel_mm = args_pos("probesim", "max-travel",
			    optarg);
			if (sc.sc_max_travel_mm > 130)
				args_die("probesim", "--max-travel: beyond the "
				    "probe's 130 mm");
			break;
		case 'L':
			sc.sc_max_lead_mm = args_pos("probesim", "max-lead",
			    optarg);
			break;
		case 'V':
			sc.sc_max_speed_mm_s = args_pos("probesim", "max-speed",
			    optarg);
			break;
		case 'f':
			if (simnode_parse_fault(&sc, optarg, err,
			    sizeof(err)) == -1)
				args_die("probesim", "%s", err);
			break;
		case 'B':
			if (simrig_break_parse(optarg, &sc.sc_breaks) == -1)
				args_die("probesim", "--break: unknown \"%s\"",
				    optarg);
			break;
		case 'v':
			sc.sc_verbose = 1;
			break;
		case 'h':
			probesim_usage(stdout);
			return 0;
		default:
			args_die("probesim", "unknown option or missing value: %s",
			    argv[optind - 1]);
		}
	}
	if (optind < argc)
		args_die("probesim", "unexpected argument \"%s\"", argv[optind]);
	if (sc.sc_data_late_ns > 0 && !sc.sc_hardware_like)
		args_die("probesim", "--data-late needs --hardware-like (a "
		    "lock-step rig's data come with its grant)");
	if (sc.sc_clock0_ns != 0 && !sc.sc_hardware_like)
		args_die("probesim", "--clock-origin needs --hardware-like (a "
		    "lock-step rig's clock is the daemon's grants')");
	log_init(sc.sc_verbose ? LOG_L_DEBUG : LOG_L_INFO, "probesim");
	sc.sc_stop_signal = &probesim_signalled;
	if (simnode_open(&node, &sc, err, sizeof(err)) == -1) {
		log_warnx("%s", err);
		return 1;
	}
	memset(&sa, 0, sizeof(sa));
	sa.sa_handler = probesim_on_signal;
	sigemptyset(&sa.sa_mask);
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	log_info("rig \"%s\" on DDS domain %u, seed %" PRIu64 "%s",
	    sc.sc_rig_id, sc.sc_domain, sc.sc_seed, sc.sc_breaks != 0 ?
	    ", breaking the contract (--break)" : "");
	rc = simnode_run(node) == 0 ? 0 : 1;
	simnode_close(node);
	topics_fini();
	return rc;
}
