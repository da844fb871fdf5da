// lab.mjs -- the operator console of a lab in headless Chromium: one row per
// rig from /status's rigs, a campaign split over them running on every rig,
// and the lab-wide stop clicked in the page: every rig ends at the surface,
// idle, every share aborted.  A rig's own retract button names its rig.
// The daemon drives three in-process simulators (--sim --rig a,b,c, paced;
// see tests/test-page.sh).
//
//   node lab.mjs --url URL --token-file FILE [--shot FILE.png]
import { readFileSync } from "node:fs";
import { chromium } from "playwright-core";

const args = Object.fromEntries(process.argv.slice(2).reduce((a, v, i, all) =>
	(v.startsWith("--") ? [...a, [v.slice(2), all[i + 1]]] : a), []));
const token = readFileSync(args["token-file"], "utf8").trim();
const fails = [];
const fail = (m) => { fails.push(m); console.log("FAIL " + m); };
const step = (m) => console.log("step: " + m);
const rigs = async () => (await (await fetch(args.url + "/rigs")).json()).rigs;

const browser = await chromium.launch({
	executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
	args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--disable-background-networking",
		"--disable-component-update", "--disable-sync", "--no-first-run"],
});
try {
	const page = await browser.newPage({ viewport: { width: 1150, height: 900 } });
	const errors = [];
	page.on("pageerror", (e) => errors.push(String(e)));
	page.on("dialog", (d) => d.accept());
	await page.goto(args.url + "/", { waitUntil: "load" });
	await page.fill("#token", token);
	await page.click("#token-save");

	step("one row per rig");
	await page.waitForFunction(() => document.querySelectorAll("#rigs tbody tr").length === 3, null,
		{ timeout: 30000 }).catch(() => fail("not three rig rows"));
	const ids = await page.$$eval("#rigs tbody tr td:first-child", (c) => c.map((x) => x.textContent));
	if (ids.join(",") !== "a,b,c") fail("rig rows: " + ids.join(","));

	// 10 trials a rig (about 55 s at pace 20): still running when the stop
	// is clicked however slowly the steps before it ran (a sanitizer build)
	step("a campaign submitted from the page runs on every rig");
	await page.fill("#campaign-json", JSON.stringify({ name: "lab page", repeats: 30,
		methods: [{ method: "direct", speed_mm_s: 1 }] }));
	await page.click("#submit");
	const inside = async () => (await rigs()).every((r) => r.phase === "insert" && r.probe_mm > 3);
	for (let i = 0; i < 600 && !(await inside()); i++) await new Promise((r) => setTimeout(r, 100));
	if (!(await inside())) fail("not every rig inserting: " + JSON.stringify(await rigs()));
	// Each row shows its rig inserting (the rigs run their trials on their
	// own clocks: on a loaded host they need not all insert at one moment)
	await page.waitForFunction(() => {
		const seen = window.labSeenInsert = window.labSeenInsert || new Set();
		for (const tr of document.querySelectorAll("#rigs tbody tr"))
			if (tr.cells[5].textContent === "insert") seen.add(tr.cells[0].textContent);
		return seen.size === 3;
	}, null, { timeout: 30000 }).catch(() => fail("the rows do not show every rig inserting"));
	if (args.shot) await page.screenshot({ path: args.shot, fullPage: true });

	step("the lab-wide stop, clicked: every rig stops and retracts");
	await page.click("#btn-stop-all");
	await page.waitForFunction(() => /every rig stops and retracts/.test(document.getElementById("result").textContent),
		null, { timeout: 30000 }).catch(async () => fail("stop all: " + await page.textContent("#result")));
	const out = async () => (await rigs()).every((r) => r.probe_mm < 0.1 && r.state === "idle");
	for (let i = 0; i < 600 && !(await out()); i++) await new Promise((r) => setTimeout(r, 100));
	if (!(await out())) fail("not every rig idle at the surface: " + JSON.stringify(await rigs()));
	const camps = (await (await fetch(args.url + "/campaigns?limit=100")).json()).campaigns;
	if (!camps.every((c) => c.status === "aborted")) fail("not every campaign aborted: " +
		camps.map((c) => c.id + ":" + c.status).join(" "));

	step("a rig's retract button names its rig");
	await page.click('#rigs button[data-rig="b"]');
	await page.waitForFunction(() => /retract rig b: rig b: retracting/.test(document.getElementById("result").textContent),
		null, { timeout: 30000 }).catch(async () => fail("retract b: " + await page.textContent("#result")));
	if (errors.length) fail("page errors: " + errors.join("; "));
} finally {
	await browser.close();
}
if (fails.length) { console.log(`${fails.length} failure(s)`); process.exit(1); }
console.log("ok: the lab's console");
