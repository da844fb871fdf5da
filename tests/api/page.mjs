// page.mjs -- load the monitoring page in headless Chromium (Debian's
// /usr/bin/chromium through playwright-core) against a running daemon and
// check that its plots have data: the finished campaign's overlaid force
// profiles and displacements (SVG from the daemon), the summary table, and
// the live force plot fed by GET /events while a campaign runs.
//
//   node page.mjs --url URL --token-file FILE [--shot FILE.png]
import { readFileSync } from "node:fs";
import { chromium } from "playwright-core";

const args = Object.fromEntries(process.argv.slice(2).reduce((a, v, i, all) =>
	(v.startsWith("--") ? [...a, [v.slice(2), all[i + 1]]] : a), []));
const token = readFileSync(args["token-file"], "utf8").trim();
const fails = [];
const fail = (m) => { fails.push(m); console.log("FAIL " + m); };

const browser = await chromium.launch({
	executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
	args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--disable-background-networking",
		"--disable-component-update", "--disable-sync", "--no-first-run"],
});
try {
	const page = await browser.newPage();
	const errors = [];
	page.on("pageerror", (e) => errors.push(String(e)));
	page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
	await page.goto(args.url + "/", { waitUntil: "load" });

	// the finished campaign: one polyline per completed trial, with points
	await page.waitForFunction(() => document.querySelectorAll("#campaign-force polyline.series").length >= 6, null, { timeout: 30000 })
		.catch(() => fail("no overlaid force profiles"));
	const force = await page.$$eval("#campaign-force polyline.series", (ls) => ls.map((l) => Number(l.dataset.n)));
	if (!force.every((n) => n > 50)) fail("a force profile without points: " + force);
	const disp = await page.$$eval("#campaign-disp polyline.series", (ls) => ls.length);
	if (disp < 12) fail("displacement plot: " + disp + " lines, want 2 per trial");
	const rows = await page.$$eval("#summary tbody tr", (r) => r.length);
	if (rows !== 3) fail("summary rows: " + rows);
	// not the paper's protocol (10 mm deep): no paper values beside it
	if (await page.$$eval("#summary tr.paper", (r) => r.length) !== 0) fail("paper rows beside a 10 mm campaign");
	// the note is written once the campaign's trials are fetched too: wait for it
	await page.waitForFunction(() => /Not the paper's protocol/.test(document.getElementById("paper-note").textContent),
		null, { timeout: 30000 }).catch(async () => fail("paper note: " + await page.textContent("#paper-note")));
	// the rule itself (70 mm, 30 s hold, the paper's three methods)
	const rule = await page.evaluate(() => [
		paperFor({ depth_mm: 70, hold_s: 30 }, { method: "direct", speed_mm_s: 1, stroke_mm: null }) !== null,
		paperFor({ depth_mm: 70, hold_s: 30 }, { method: "reciprocal", speed_mm_s: 4, stroke_mm: 5 }) !== null,
		paperFor({ depth_mm: 70, hold_s: 30 }, { method: "reciprocal", speed_mm_s: 1, stroke_mm: 1 }) === null,
		paperFor({ depth_mm: 60, hold_s: 30 }, { method: "direct", speed_mm_s: 1, stroke_mm: null }) === null,
		paperFor({ depth_mm: 70, hold_s: 10 }, { method: "direct", speed_mm_s: 1, stroke_mm: null }) === null]);
	if (!rule.every((x) => x)) fail("paper protocol rule: " + rule);
	const state = await page.textContent("#state");
	if (state !== "idle") fail("state: " + state);

	// seeded from the last trial's record
	await page.waitForFunction(() => Number(document.getElementById("live-plot").dataset.points) > 100, null, { timeout: 30000 })
		.catch(() => fail("live plot not seeded"));

	// a campaign while the page watches: the live plot follows /events
	const r = await fetch(args.url + "/campaigns", { method: "POST", headers: { Authorization: "Bearer " + token,
		"Content-Type": "application/json" }, body: JSON.stringify({ name: "page", repeats: 1, hold_s: 2, depth_mm: 10 }) });
	if (r.status !== 201) fail("submit: " + r.status);
	await page.waitForFunction(() => Number(document.getElementById("live-plot").dataset.sse) >= 20, null, { timeout: 30000 })
		.catch(() => fail("no live force from /events"));
	await page.waitForFunction(() => Number(document.getElementById("live-plot").dataset.points) >= 20 &&
		document.querySelector("#live-plot polyline.series").getAttribute("points").split(" ").length >= 20, null, { timeout: 30000 })
		.catch(() => fail("live line has few points"));
	await page.waitForFunction(() => document.getElementById("done-title").textContent.includes("campaign 2"), null, { timeout: 30000 })
		.catch(() => fail("the finished campaign 2 not shown"));
	if (args.shot) await page.screenshot({ path: args.shot, fullPage: true });
	if (errors.length) fail("page errors: " + errors.join("; "));
} finally {
	await browser.close();
}
console.log(fails.length === 0 ? "page ok" : `${fails.length} failure(s)`);
process.exit(fails.length === 0 ? 0 : 1);
