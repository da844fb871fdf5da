// check.mjs -- every answer of the API, checked against daemon/http/openapi.json:
// the status must be documented for the operation, the Content-Type must be
// one the operation declares, and a JSON body must validate (ajv, JSON
// Schema 2020-12) against the declared schema.  Every operation in the
// document must be exercised at least once.
//
//   node check.mjs --url http://127.0.0.1:18145 --token-file DIR/token
//
// The daemon must serve a database with at least one finished campaign
// (campaign 1).  Exits 0 when every check holds, 1 otherwise.
import { readFileSync } from "node:fs";
import { fileURLToPath } from "node:url";
import path from "node:path";
import Ajv2020 from "ajv/dist/2020.js";

const here = path.dirname(fileURLToPath(import.meta.url));
const doc = JSON.parse(readFileSync(path.join(here, "../../daemon/http/openapi.json"), "utf8"));
const args = Object.fromEntries(process.argv.slice(2).reduce((a, v, i, all) =>
	(v.startsWith("--") ? [...a, [v.slice(2), all[i + 1]]] : a), []));
const base = args.url;
const token = readFileSync(args["token-file"], "utf8").trim();

const ajv = new Ajv2020({ strict: false, allErrors: true });
ajv.addSchema(doc, "openapi.json");

// The path templates, most specific (fewest parameters) first.
const templates = Object.keys(doc.paths).map((t) => ({
	t, re: new RegExp("^" + t.replace(/[.]/g, "\\.").replace(/\{[^}]+\}/g, "[^/]+") + "$"),
	nparam: (t.match(/\{/g) || []).length,
})).sort((a, b) => a.nparam - b.nparam);

let failures = 0, checks = 0;
const seen = new Set();
function fail(msg) { failures++; console.log("FAIL " + msg); }

function findOp(method, url) {
	const p = new URL(url, base).pathname;
	const tpl = templates.find((x) => x.re.test(p));
	if (!tpl) return [null, null];
	return [tpl.t, doc.paths[tpl.t][method.toLowerCase()]];
}

// One request, checked against the document; the parsed body (or text).
async function req(method, url, { body, auth = false, headers = {}, expect } = {}) {
	const h = { ...headers };
	if (auth) h.Authorization = "Bearer " + token;
	if (body !== undefined) h["Content-Type"] = "application/json";
	const res = await fetch(base + url, { method, headers: h,
		body: body === undefined ? undefined : (typeof body === "string" ? body : JSON.stringify(body)) });
	const text = await res.text();
	const label = `${method} ${url} -> ${res.status}`;
	checks++;
	if (expect !== undefined && ![].concat(expect).includes(res.status))
		fail(`${label}: expected ${expect}: ${text.slice(0, 200)}`);
	const [tpl, op] = findOp(method, url);
	if (!op) {
		// 405 on a documented path is the one undocumented-method answer
		if (res.status !== 405 || !tpl) fail(`${label}: no such operation in the document`);
		return { status: res.status, text };
	}
	seen.add(op.operationId);
	const r = op.responses[String(res.status)];
	if (!r) { fail(`${label}: status not documented for ${op.operationId}`); return { status: res.status, text }; }
	const ctype = (res.headers.get("content-type") || "").split(";")[0].trim();
	if (text.length > 0) {
		if (!r.content || !r.content[ctype]) {
			fail(`${label}: Content-Type ${ctype} not documented`);
		} else if (ctype === "application/json") {
			let v;
			try { v = JSON.parse(text); } catch (e) { fail(`${label}: not JSON: ${e}`); return { status: res.status, text }; }
			const schema = r.content[ctype].schema;
			const validate = schema.$ref ? ajv.getSchema("openapi.json" + schema.$ref) : ajv.compile(schema);
			if (!validate(v)) fail(`${label}: schema: ${ajv.errorsText(validate.errors)}`);
			return { status: res.status, json: v, headers: res.headers };
		}
	}
	return { status: res.status, text, headers: res.headers };
}

async function waitIdle() {
	for (let i = 0; i < 600; i++) {	// 60 s
		const s = await (await fetch(base + "/status")).json();
		if (s.state === "idle" && s.campaigns_queued === 0) return;
		await new Promise((r) => setTimeout(r, 100));
	}
	fail("the daemon did not become idle");
}

async function campaignStatus(id) {
	const r = await fetch(`${base}/campaigns/${id}`);
	return r.status === 200 ? (await r.json()).status : null;
}

// The answer leaves once committed (daemon/loop.c), so the first read finds it;
// the poll only bounds the wait.
async function waitExists(id) {
	for (let i = 0; i < 100; i++) {
		if (await campaignStatus(id) !== null) return;
		await new Promise((r) => setTimeout(r, 20));
	}
	fail(`campaign ${id} never appeared`);
}

async function waitStatus(id, want) {
	for (let i = 0; i < 1200; i++) {	// 60 s: a whole campaign on a busy machine
		if (await campaignStatus(id) === want) return;
		await new Promise((r) => setTimeout(r, 50));
	}
	fail(`campaign ${id} never became ${want}`);
}

const SHORT = { name: "api short", repeats: 1, hold_s: 2, depth_mm: 10 };
const LONG = { name: "api long", repeats: 2, hold_s: 1200, depth_mm: 10 };

// --- reads ------------------------------------------------------------------
const st = await req("GET", "/status", { expect: 200 });
await req("GET", "/status", { headers: { "If-None-Match": st.headers.get("etag") }, expect: 304 });
await req("GET", "/", { expect: 200 });
await req("GET", "/index.html", { expect: 200 });
await req("GET", "/metrics", { expect: 200 });
await req("GET", "/rigs", { expect: 200 });
await req("GET", "/openapi.json", { expect: 200 });
await req("GET", "/campaigns", { expect: 200 });
await req("GET", "/campaigns?status=completed&limit=5", { expect: 200 });
await req("GET", "/campaigns/1", { expect: 200 });
await req("GET", "/campaigns/1/summary", { expect: 200 });
await req("GET", "/campaigns/1/force.svg", { expect: 200 });
await req("GET", "/campaigns/1/displacement.svg", { expect: 200 });
await req("GET", "/trials", { expect: 200 });
await req("GET", "/trials?campaign=1&method=reciprocal&status=completed&limit=2&offset=1", { expect: 200 });
await req("GET", "/trials/1", { expect: 200 });
await req("GET", "/trials/1/force?points=50", { expect: 200 });
await req("GET", "/trials/1/force?format=csv&points=5", { expect: 200 });
await req("GET", "/trials/1/force", { headers: { Accept: "text/csv" }, expect: 200 });
await req("GET", "/trials/2/displacement?points=5", { expect: 200 });
await req("GET", "/trials/2/displacement?columns=t_ns,x_1_3,x_5_3&from_s=1&to_s=5", { expect: 200 });
await req("GET", "/trials/3/segments?every=10", { expect: 200 });
await req("GET", "/trials/1/force.svg", { expect: 200 });
const samples = await req("GET", "/samples", { expect: 200 });
await req("GET", "/samples?source=simulator&limit=1", { expect: 200 });
if (samples.json && samples.json.samples.length > 0)
	await req("GET", "/samples/" + encodeURIComponent(samples.json.samples[0].id), { expect: 200 });

await req("GET", "/audit", { expect: 200 });
await req("GET", "/audit?campaign=1&limit=10", { expect: 200 });

// the event stream: read its first bytes, then hang up
{
	const ac = new AbortController();
	const res = await fetch(base + "/events", { headers: { "Last-Event-ID": "0" }, signal: ac.signal });
	const [, op] = findOp("GET", "/events");
	seen.add(op.operationId);
	checks++;
	const ctype = (res.headers.get("content-type") || "").split(";")[0];
	if (res.status !== 200 || !op.responses["200"].content[ctype]) fail(`GET /events: ${res.status} ${ctype}`);
	const reader = res.body.getReader();
	const { value } = await reader.read();
	if (!new TextDecoder().decode(value).includes("retry:")) fail("GET /events: no retry: line first");
	ac.abort();
}

// --- the bad-input table: each status with its envelope ---------------------
const bad = [
	["GET", "/trials?limit=0", {}, 400],
	["GET", "/trials/1/force?format=xml", {}, 400],
	["GET", "/campaigns?status=nope", {}, 400],
	["GET", "/events?last_event_id=x", {}, 400],
	["GET", "/audit?campaign=x", {}, 400],
	["POST", "/campaigns", { body: "{", auth: true }, 400],
	["POST", "/campaigns", { body: { colour: 1 }, auth: true }, 400],
	["POST", "/campaigns/1/pause", { body: { note: 3 }, auth: true }, 400],
	["POST", "/samples", { body: { name: "x" }, auth: true }, 400],
	["POST", "/campaigns", { body: SHORT }, 401],
	["POST", "/campaigns/1/abort", {}, 401],
	["DELETE", "/campaigns/1", {}, 401],
	["POST", "/samples", { body: { id: "s" } }, 401],
	["POST", "/safety/ack", {}, 401],
	["POST", "/rig/retract", {}, 401],
	["POST", "/stop-all", {}, 401],
	["POST", "/rig/retract?rig=nope", { auth: true }, 404],
	["POST", "/campaigns", { body: SHORT, headers: { Authorization: "Bearer nope" } }, 401],
	["GET", "/campaigns/999", {}, 404],
	["GET", "/campaigns/999/summary", {}, 404],
	["GET", "/campaigns/999/force.svg", {}, 404],
	["GET", "/trials/999", {}, 404],
	["GET", "/trials/999/displacement", {}, 404],
	["GET", "/trials/999/force.svg", {}, 404],
	["GET", "/samples/none", {}, 404],
	["POST", "/campaigns/999/resume", { auth: true }, 404],
	["PUT", "/status", {}, 405],
	["DELETE", "/trials/1", {}, 405],
	["POST", "/campaigns/1/pause", { auth: true }, 409],
	["POST", "/campaigns/1/stop", { auth: true }, 409],
	["DELETE", "/campaigns/1", { auth: true }, 409],
	["POST", "/samples", { body: { id: "gel-1", recipe: "10%" }, auth: true }, 409],
	["POST", "/safety/ack", { auth: true }, 409],
	["POST", "/campaigns", { body: "{" + " ".repeat(70 * 1024) + "}", auth: true }, 413],
	["POST", "/campaigns", { body: { repeats: 1000 }, auth: true }, 422],
	["POST", "/campaigns", { body: { depth_mm: -1 }, auth: true }, 422],
	["POST", "/samples", { body: { id: "" }, auth: true }, 422],
];
const before = (await (await fetch(base + "/campaigns")).json()).total;
for (const [m, u, o, s] of bad) {
	const r = await req(m, u, { ...o, expect: s });
	if (r.json && (typeof r.json.error !== "string" || typeof r.json.detail !== "string")) fail(`${m} ${u}: no envelope`);
}
if ((await (await fetch(base + "/campaigns")).json()).total !== before) fail("bad input changed the campaigns");

// --- control ------------------------------------------------------------------
const sub = await req("POST", "/campaigns", { body: SHORT, auth: true, headers: { "X-Operator": "api-check" }, expect: 201 });
if (sub.json) await waitExists(sub.json.id);
if (sub.json) await waitStatus(sub.json.id, "completed");
await waitIdle();
if (sub.json) await req("GET", `/campaigns/${sub.json.id}`, { expect: 200 });

const a = (await req("POST", "/campaigns", { body: LONG, auth: true, expect: 201 })).json.id;
const b = (await req("POST", "/campaigns", { body: SHORT, auth: true, expect: 201 })).json.id;
const c2 = (await req("POST", "/campaigns", { body: SHORT, auth: true, expect: 201 })).json.id;
await waitExists(c2);
await waitStatus(a, "running");
await req("POST", `/campaigns/${a}/pause`, { body: { note: "check" }, auth: true, expect: [200, 202] });
await req("POST", `/campaigns/${a}/resume`, { auth: true, expect: 200 });
await req("POST", `/campaigns/${b}/stop`, { auth: true, expect: 200 });
await req("DELETE", `/campaigns/${c2}`, { auth: true, expect: 200 });
await req("POST", `/campaigns/${a}/abort`, { body: { note: "check over" }, auth: true, expect: [200, 202] });
await waitStatus(a, "aborted");
await waitIdle();
// the lab-wide stop on a one-rig daemon: that rig stops and retracts
await req("POST", "/stop-all", { auth: true, expect: 202 });
await waitIdle();
{
	const au = await req("GET", `/audit?campaign=${a}`, { expect: 200 });
	const acts = au.json ? au.json.audit.map((e) => e.action) : [];
	for (const x of ["submit", "pause", "resume", "abort"])
		if (!acts.includes(x)) fail(`audit of campaign ${a} lacks ${x}: ${acts}`);
}

// --- coverage -----------------------------------------------------------------
for (const [p, ops] of Object.entries(doc.paths))
	for (const [m, op] of Object.entries(ops))
		if (!seen.has(op.operationId)) fail(`${m.toUpperCase()} ${p} (${op.operationId}) never exercised`);

console.log(`${checks} answers checked against the document, ${failures} failure(s)`);
process.exit(failures === 0 ? 0 : 1);
