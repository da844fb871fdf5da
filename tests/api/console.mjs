// console.mjs -- run a campaign from the operator console in headless
// Chromium (Debian's /usr/bin/chromium through playwright-core), every step a
// click in the page: the token typed once, a campaign submitted, paused,
// resumed, a safety stop shown as an alarm and acknowledged, the campaign
// aborted; the retract button answered by the daemon.  The daemon runs the
// simulator paced, with a force limit the direct trial exceeds (see
// tests/test-page.sh).
//
// With --hw-url, a hardware-like rig (probesim --hardware-like): its
// loading phase is a prompt, and the sample form confirms the sample.
//
//   node console.mjs --url URL --token-file FILE [--hw-url URL --hw-token-file FILE]
//       [--shot PREFIX]
//   (PREFIX-alarm.png: the safety stop; PREFIX-end.png: after the abort;
//   PREFIX-loading.png: the hardware rig's prompt)
import { readFileSync } from "node:fs";
import { chromium } from "playwright-core";

const args = Object.fromEntries(process.argv.slice(2).reduce((a, v, i, all) =>
	(v.startsWith("--") ? [...a, [v.slice(2), all[i + 1]]] : a), []));
const token = readFileSync(args["token-file"], "utf8").trim();
const fails = [];
const fail = (m) => { fails.push(m); console.log("FAIL " + m); };
const step = (m) => console.log("step: " + m);

const browser = await chromium.launch({
	executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
	args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--disable-background-networking",
		"--disable-component-update", "--disable-sync", "--no-first-run"],
});
const waitState = (page, want, ms) => page.waitForFunction((w) =>
	w.includes(document.getElementById("state").className.replace("state-", "")), want, { timeout: ms });
try {
	const page = await browser.newPage({ viewport: { width: 1150, height: 900 } });
	const errors = [], urls = [];
	page.on("pageerror", (e) => errors.push(String(e)));
	page.on("console", (m) => {
		// Chromium logs every 4xx answer; the page shows those itself
		if (m.type() === "error" && !/Failed to load resource/.test(m.text())) errors.push(m.text());
	});
	page.on("request", (r) => urls.push(r.url()));
	page.on("dialog", (d) => d.accept());
	await page.goto(args.url + "/", { waitUntil: "load" });
	await waitState(page, ["idle"], 30000).catch(() => fail("not idle at the start"));

	step("an action without a token asks for it");
	await page.click("#btn-retract");
	if (!/enter the token/.test(await page.textContent("#result"))) fail("no token: " + await page.textContent("#result"));

	step("token typed once, kept in sessionStorage, not shown");
	await page.fill("#token", token);
	await page.click("#token-save");
	if (await page.evaluate(() => sessionStorage.getItem("probed.token")) !== token) fail("token not in sessionStorage");
	if (!(await page.isHidden("#token-ask"))) fail("token field still shown");

	step("retract from the page: the daemon answers it");
	await page.click("#btn-retract");
	await page.waitForFunction(() => /retract/.test(document.getElementById("result").textContent), null,
		{ timeout: 30000 }).catch(async () => fail("retract: " + await page.textContent("#result")));

	// Two reciprocal trials before the direct one: the pause lands in one of
	// them even when the simulator runs the first flat out to catch up the
	// idle time before it (the pacing after idle, issue 16).
	step("submit a campaign: reciprocal twice, then direct");
	await page.fill("#campaign-json", JSON.stringify({ name: "console", repeats: 1, hold_s: 1, depth_mm: 10,
		methods: [{ method: "reciprocal", speed_mm_s: 4 }, { method: "reciprocal", speed_mm_s: 4, stroke_mm: 4 },
			{ method: "direct" }] }));
	await page.click("#submit");
	await page.waitForFunction(() => /campaign \d+/.test(document.getElementById("result").textContent), null,
		{ timeout: 30000 }).catch(async () => fail("submit: " + await page.textContent("#result")));
	await waitState(page, ["running"], 30000).catch(() => fail("not running after submit"));
	await page.waitForFunction(() => /rig-s/.test(document.getElementById("eta").textContent), null, { timeout: 30000 })
		.catch(async () => fail("ETA: " + await page.textContent("#eta")));

	step("pause (after the current trial), then paused with its reason");
	await page.click("#btn-pause");
	await page.waitForFunction(() => /pause campaign/.test(document.getElementById("result").textContent), null, { timeout: 30000 })
		.catch(async () => fail("pause: " + await page.textContent("#result")));
	await waitState(page, ["paused"], 30000).catch(async () => fail("not paused: " + await page.textContent("#state")));
	if (await page.isHidden("#notice")) fail("paused without a notice");
	if (!/Resume/.test(await page.textContent("#notice-next"))) fail("paused: next step: " + await page.textContent("#notice-next"));

	step("resume; the direct trial trips the force limit");
	await page.click("#btn-resume");
	await waitState(page, ["running", "safety_stop"], 30000).catch(() => fail("not running after resume"));
	await waitState(page, ["safety_stop"], 45000).catch(() => fail("no safety stop"));
	await page.waitForSelector("#alarm:not([hidden])", { timeout: 30000 }).catch(() => fail("no alarm"));
	const alarm = await page.textContent("#alarm");
	if (!/SAFETY STOP/.test(alarm) || !/acknowledge/i.test(alarm)) fail("alarm text: " + alarm);
	const bg = await page.$eval("#alarm", (e) => getComputedStyle(e).borderColor);
	if (!/rgb\(119, 0, 0\)/.test(bg)) fail("alarm not red: " + bg);
	// the live plot has axes with ticks and units
	const live = await page.$eval("#live-plot", (s) => ({ x: Number(s.dataset.xticks), y: Number(s.dataset.yticks),
		n: Number(s.dataset.points), xl: s.querySelector(".xlabel").textContent, yl: s.querySelector(".ylabel").textContent }));
	if (live.x < 3 || live.y < 3 || live.n < 20 || !/\(s\)/.test(live.xl) || !/\(N\)/.test(live.yl))
		fail("live plot: " + JSON.stringify(live));
	if (args.shot) await page.screenshot({ path: args.shot + "-alarm.png", fullPage: true });

	step("acknowledge from the alarm");
	await page.click("#btn-ack");
	await page.waitForSelector("#alarm", { state: "hidden", timeout: 30000 }).catch(() => fail("alarm stays after ack"));
	await waitState(page, ["paused"], 30000).catch(async () => fail("after ack: " + await page.textContent("#state")));

	step("per-trial plots: force and X/Y displacement of a finished trial");
	await page.waitForFunction(() => Number(document.getElementById("trial-force").dataset.points) > 50 &&
		Number(document.getElementById("trial-disp").dataset.points) > 50, null, { timeout: 30000 })
		.catch(() => fail("trial plots empty"));
	const yl = await page.$eval("#trial-disp .ylabel", (e) => e.textContent);
	if (!/mm/.test(yl)) fail("displacement units: " + yl);

	step("abort");
	await page.click("#btn-abort");
	await waitState(page, ["idle"], 30000).catch(async () => fail("not idle after abort: " + await page.textContent("#state")));
	if (args.shot) await page.screenshot({ path: args.shot + "-end.png", fullPage: true });

	if (urls.some((u) => u.includes(token))) fail("the token appeared in a URL");
	if (errors.length) fail("page errors: " + errors.join("; "));

	if (args["hw-url"]) {
		step("hardware rig: loading is a prompt; the form confirms the sample");
		const hw = await browser.newPage({ viewport: { width: 1150, height: 900 } });
		hw.on("pageerror", (e) => errors.push(String(e)));
		hw.on("dialog", (d) => d.accept());
		await hw.goto(args["hw-url"] + "/", { waitUntil: "load" });
		await hw.fill("#token", readFileSync(args["hw-token-file"], "utf8").trim());
		await hw.click("#token-save");
		await hw.fill("#campaign-json", JSON.stringify({ name: "hw", repeats: 1, hold_s: 1, depth_mm: 5,
			methods: [{ method: "direct" }] }));
		await hw.click("#submit");
		await hw.waitForSelector("#prompt:not([hidden])", { timeout: 30000 }).catch(() => fail("no loading prompt"));
		if (!/waits for a fresh sample/.test(await hw.textContent("#prompt"))) fail("prompt: " + await hw.textContent("#prompt"));
		if (args.shot) await hw.screenshot({ path: args.shot + "-loading.png", fullPage: true });
		await hw.fill("#s-id", "G6-PAGE-1");
		await hw.fill("#s-recipe", "gelatin 6%");
		await hw.fill("#s-rest", "2");
		await hw.click("#s-confirm");
		await hw.waitForFunction(() => /sample G6-PAGE-1: /.test(document.getElementById("result").textContent), null,
			{ timeout: 30000 }).catch(async () => fail("confirm: " + await hw.textContent("#result")));
		if (!/ok|recorded|accepted|done|sample/i.test(await hw.textContent("#result")) || await hw.$eval("#result", (e) => e.className) !== "ok")
			fail("confirm: " + await hw.textContent("#result"));
		await hw.waitForSelector("#prompt", { state: "hidden", timeout: 30000 }).catch(() => fail("prompt stays after confirm"));
		// The sample is recorded once a trial takes it.  A lapse of the rig on
		// a loaded host (its 250 ms lease; tests/lib.sh resume_lapse) pauses
		// the campaign first, and the sample waits for the next trial:
		// resume, and say so.
		const hwAuth = { Authorization: "Bearer " + readFileSync(args["hw-token-file"], "utf8").trim(),
			"X-Operator": "tests", "Content-Type": "application/json" };
		let sm = null;
		for (const end = Date.now() + 20000; sm === null && Date.now() < end;) {
			const st = await (await fetch(args["hw-url"] + "/status")).json();
			if (st.state === "paused" && /^rig (lost|silent)/.test(st.reason || "") && st.campaign) {
				console.log(`   (campaign ${st.campaign.id} paused on a loaded host, "${st.reason}": resumed)`);
				await fetch(args["hw-url"] + "/campaigns/" + st.campaign.id + "/resume",
					{ method: "POST", headers: hwAuth });
			}
			const got = await fetch(args["hw-url"] + "/samples/G6-PAGE-1");
			if (got.status === 200) sm = await got.json();
			else await new Promise((res) => setTimeout(res, 200));
		}
		if (sm === null || sm.source !== "operator") fail("sample: " + JSON.stringify(sm));
		// the short trial may be over already; else abort what is left
		// (the trial may end between the look and the click: then there is
		// nothing left to abort, and the button is disabled again)
		if (!(await hw.isDisabled("#btn-abort")))
			await hw.click("#btn-abort", { timeout: 3000 }).catch(() => {});
		await waitState(hw, ["idle"], 30000).catch(async () => fail("hw: not idle: " + await hw.textContent("#state")));
	}
} finally {
	await browser.close();
}
// the audit log says the page did it
const audit = await (await fetch(args.url + "/audit?limit=1000")).json();
const acts = audit.audit.map((a) => a.action);
for (const a of ["submit", "pause", "resume", "ack_safety", "abort"])
	if (!acts.includes(a)) fail("audit lacks " + a + ": " + acts.join(","));
console.log(fails.length === 0 ? "console ok" : `${fails.length} failure(s)`);
process.exit(fails.length === 0 ? 0 : 1);
