/*
 * schema.sql.h -- the SQL schema, version by version.  Included by store.c
 * only.  Migration N takes a database from user_version N-1 to N; a new
 * database runs them all.  Never edit a released migration: add one.
 */
#ifndef SCHEMA_SQL_H
#define SCHEMA_SQL_H

/* One axial x row column list, [a,r] as in the paper: x_1_1 .. x_5_6. */
#define GRID_COLS(p) \
	p "_1_1 REAL," p "_1_2 REAL," p "_1_3 REAL," p "_1_4 REAL," p "_1_5 REAL," p "_1_6 REAL," \
	p "_2_1 REAL," p "_2_2 REAL," p "_2_3 REAL," p "_2_4 REAL," p "_2_5 REAL," p "_2_6 REAL," \
	p "_3_1 REAL," p "_3_2 REAL," p "_3_3 REAL," p "_3_4 REAL," p "_3_5 REAL," p "_3_6 REAL," \
	p "_4_1 REAL," p "_4_2 REAL," p "_4_3 REAL," p "_4_4 REAL," p "_4_5 REAL," p "_4_6 REAL," \
	p "_5_1 REAL," p "_5_2 REAL," p "_5_3 REAL," p "_5_4 REAL," p "_5_5 REAL," p "_5_6 REAL,"

#define NOW "(strftime('%Y-%m-%dT%H:%M:%fZ','now'))"

static const char *const schema_migrations[] = {
	/* 1: the first schema */
	"CREATE TABLE campaigns ("
	"  id INTEGER PRIMARY KEY,"
	"  name TEXT NOT NULL,"
	"  operator TEXT,"
	"  status TEXT NOT NULL DEFAULT 'queued' CHECK (status IN"
	"    ('queued','running','paused','completed','failed','stopped','aborted')),"
	"  reason TEXT,"
	"  spec TEXT NOT NULL,"
	"  created_at TEXT NOT NULL DEFAULT " NOW ","
	"  started_at TEXT,"
	"  ended_at TEXT);"
	"CREATE TABLE samples ("
	"  id TEXT PRIMARY KEY,"
	"  rig_id TEXT NOT NULL,"
	"  source TEXT NOT NULL CHECK (source IN ('simulator','operator')),"
	"  properties TEXT,"
	"  loaded_t_ns INTEGER,"
	"  created_at TEXT NOT NULL DEFAULT " NOW ");"
	"CREATE TABLE trials ("
	"  id INTEGER PRIMARY KEY,"
	"  campaign_id INTEGER NOT NULL REFERENCES campaigns(id) ON DELETE CASCADE,"
	"  seq INTEGER NOT NULL,"
	"  method_idx INTEGER NOT NULL,"
	"  sample_id TEXT UNIQUE REFERENCES samples(id),"
	"  method TEXT NOT NULL CHECK (method IN ('direct','reciprocal')),"
	"  speed_mm_s REAL NOT NULL,"
	"  stroke_mm REAL,"
	"  depth_mm REAL NOT NULL,"
	"  hold_s REAL NOT NULL,"
	"  status TEXT NOT NULL DEFAULT 'pending' CHECK (status IN"
	"    ('pending','running','completed','faulted','aborted','aborted_safety',"
	"     'interrupted')),"
	"  phase TEXT,"
	"  reason TEXT,"
	"  rig_id TEXT,"
	"  tare_n REAL,"
	"  t_start_ns INTEGER,"
	"  t_insert_ns INTEGER,"
	"  t_hold_ns INTEGER,"
	"  t_retract_ns INTEGER,"
	"  t_end_ns INTEGER,"
	"  n_force INTEGER,"
	"  peak_force_n REAL,"
	"  work_mj REAL,"
	"  x53_peak_mm REAL,"
	"  x53_relax_mm REAL,"
	"  x53_plateau_mm REAL,"
	"  t_cut_ns INTEGER,"
	"  t_relax_ns INTEGER,"
	"  started_at TEXT,"
	"  ended_at TEXT,"
	"  UNIQUE (campaign_id, seq));"
	"CREATE TABLE force_samples ("
	"  trial_id INTEGER NOT NULL REFERENCES trials(id) ON DELETE CASCADE,"
	"  seq INTEGER NOT NULL,"
	"  t_ns INTEGER NOT NULL,"
	"  force_n REAL NOT NULL,"
	"  PRIMARY KEY (trial_id, seq)) WITHOUT ROWID;"
	"CREATE TABLE displacement_fields ("
	"  trial_id INTEGER NOT NULL REFERENCES trials(id) ON DELETE CASCADE,"
	"  seq INTEGER NOT NULL,"
	"  t_ns INTEGER NOT NULL,"
	GRID_COLS("x") GRID_COLS("y")
	"  PRIMARY KEY (trial_id, seq)) WITHOUT ROWID;"
	"CREATE TABLE segment_states ("
	"  trial_id INTEGER NOT NULL REFERENCES trials(id) ON DELETE CASCADE,"
	"  t_ns INTEGER NOT NULL,"
	"  pos_0_mm REAL, pos_1_mm REAL, pos_2_mm REAL, pos_3_mm REAL,"
	"  vel_0_mm_s REAL, vel_1_mm_s REAL, vel_2_mm_s REAL, vel_3_mm_s REAL);"
	"CREATE INDEX segment_states_trial ON segment_states (trial_id, t_ns);"
	"CREATE TABLE events ("
	"  id INTEGER PRIMARY KEY,"
	"  at TEXT NOT NULL DEFAULT " NOW ","
	"  t_ns INTEGER,"
	"  campaign_id INTEGER REFERENCES campaigns(id) ON DELETE SET NULL,"
	"  trial_id INTEGER REFERENCES trials(id) ON DELETE SET NULL,"
	"  kind TEXT NOT NULL,"
	"  detail TEXT);"
	"CREATE INDEX events_trial ON events (trial_id);"
	"CREATE VIEW force_net AS"
	"  SELECT f.trial_id, f.seq, f.t_ns, f.force_n - coalesce(t.tare_n, 0) AS force_n"
	"  FROM force_samples f JOIN trials t ON t.id = f.trial_id;",
	/* 2: the operators' audit log */
	"CREATE TABLE audit ("
	"  id INTEGER PRIMARY KEY,"
	"  at TEXT NOT NULL DEFAULT " NOW ","
	"  actor TEXT NOT NULL,"
	"  action TEXT NOT NULL,"
	"  campaign_id INTEGER REFERENCES campaigns(id) ON DELETE SET NULL,"
	"  trial_id INTEGER REFERENCES trials(id) ON DELETE SET NULL,"
	"  note TEXT,"
	"  result TEXT NOT NULL);"
	"CREATE INDEX audit_campaign ON audit (campaign_id);",
	/* 3: provenance of every sample, completeness and integrity of trials */
	"CREATE TABLE sources ("
	"  id INTEGER PRIMARY KEY,"
	"  rig_id TEXT NOT NULL,"
	"  writer TEXT NOT NULL,"
	"  first_seen_at TEXT NOT NULL DEFAULT " NOW ","
	"  UNIQUE (rig_id, writer));"
	"ALTER TABLE force_samples ADD COLUMN rx_ns INTEGER;"
	"ALTER TABLE force_samples ADD COLUMN source_id INTEGER REFERENCES sources(id);"
	"ALTER TABLE displacement_fields ADD COLUMN rx_ns INTEGER;"
	"ALTER TABLE displacement_fields ADD COLUMN source_id INTEGER REFERENCES sources(id);"
	"ALTER TABLE trials ADD COLUMN flags TEXT;"
	"ALTER TABLE trials ADD COLUMN expected_samples INTEGER;"
	"ALTER TABLE trials ADD COLUMN complete INTEGER;"
	"ALTER TABLE trials ADD COLUMN gaps TEXT;"
	"ALTER TABLE trials ADD COLUMN sha256 TEXT;",
	/* 4: safety stops, latched until an operator acknowledges them */
	"CREATE TABLE safety_stops ("
	"  id INTEGER PRIMARY KEY,"
	"  at TEXT NOT NULL DEFAULT " NOW ","
	"  campaign_id INTEGER REFERENCES campaigns(id) ON DELETE SET NULL,"
	"  trial_id INTEGER REFERENCES trials(id) ON DELETE SET NULL,"
	"  reason TEXT NOT NULL,"
	"  acked_at TEXT,"
	"  acked_by TEXT);"
};

#endif /* SCHEMA_SQL_H */
