"""The dashboard's speed: the real ``execplain serve`` on loopback with a temporary
SQLite file, Debian's Chromium driven by Playwright. Measures

- the success-map PNG: cold (the first request for a model version, which renders it: F on a
  101 x 101 grid per panel, clingo's verdict on the same grid, matplotlib) and cached;
- the first page load of /ui in a fresh browser context (navigation start to the model list
  drawn), and of a model's page with its two plots;

then takes the README's screenshots (docs/ui_*.png). Targets: success map < 300 ms, first page
load < 1 s.

    python bench/bench_ui.py [--versions 5] [--loads 5] [--shots docs] [--no-shots]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import httpx

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_service import free_port, start_server  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
BAD_GRASP = {"dx": -0.12, "dy": 0.0, "dz": 0.08}


def ms(seconds: float) -> str:
    return f"{seconds * 1000:.0f} ms"


CPU_MS: list[float] = []  # the server's own CPU time per render (Server-Timing), independent of other load


def timed_get(c: httpx.Client, path: str) -> float:
    t = time.perf_counter()
    r = c.get(path)
    r.raise_for_status()
    elapsed = time.perf_counter() - t
    for part in r.headers.get("server-timing", "").split(","):
        if part.strip().startswith("cpu;dur="):
            CPU_MS.append(float(part.strip()[8:]) / 1e3)
    return elapsed


def bench_plots(c: httpx.Client, versions: int) -> dict[str, Any]:
    """Cold: the first GET of each of `versions` new model versions (learned here from the seed
    experiences); the server has rendered one plot before, so imports are not counted. Cached:
    20 GETs of one version."""
    timed_get(c, "/v1/models/2/plots/success_map.png")  # warm the process: imports (done already if screenshots ran)
    ids = [c.post("/v1/models", json={"action": "grasp_handle", "object": "drawer_handle"}).json()["id"] for _ in range(versions)]
    ids += [c.post("/v1/models", json={"action": "pull", "object": "cup"}).json()["id"] for _ in range(versions)]
    CPU_MS.clear()
    cold_grasp = [timed_get(c, f"/v1/models/{i}/plots/success_map.png") for i in ids[:versions]]
    cpu_grasp = CPU_MS[:]
    CPU_MS.clear()
    cold_pull = [timed_get(c, f"/v1/models/{i}/plots/success_map.png") for i in ids[versions:]]
    cpu_pull = CPU_MS[:]
    cold_points = [timed_get(c, f"/v1/models/{i}/plots/training_points.png") for i in ids]
    cached = [timed_get(c, f"/v1/models/{ids[0]}/plots/success_map.png") for _ in range(20)]
    return {
        "cold_grasp": cold_grasp,
        "cpu_grasp": cpu_grasp,
        "cpu_pull": cpu_pull,
        "cold_pull": cold_pull,
        "cold_points": cold_points,
        "cached": cached,
    }


def page_load(browser: Any, base: str, fragment: str, ready: str) -> float:
    """Navigation start to `ready` (a JS condition) in a fresh context (no cache), seconds."""
    context = browser.new_context(viewport={"width": 1400, "height": 900})
    page = context.new_page()
    page.goto(f"{base}/ui{fragment}")
    page.wait_for_function(f"() => {ready}")
    elapsed = page.evaluate("() => performance.now()") / 1000.0
    context.close()
    return float(elapsed)


def seed_with_rejections(base: str, page: Any) -> int:
    """A sampling seed whose 8 draws in the form's context include rejected candidates (asked of the API)."""
    cells = page.locator("[data-context]").evaluate_all("els => els.map(e => [e.dataset.context, +e.dataset.index, +e.value])")
    context: dict[str, list[float]] = {}
    for name, index, value in cells:
        context.setdefault(name, [0.0, 0.0, 0.0])[index] = value
    with httpx.Client(base_url=base, timeout=60) as c:
        for seed in range(200):
            body = {"context": context, "count": 8, "seed": seed, "include_rejected": True}
            if c.post("/v1/models/1/sample", json=body).json()["rejected"]:
                return seed
    return 0


def screenshots(browser: Any, base: str, out: Path) -> list[Path]:
    """One screenshot per page, each after a flow: the list, model 1, try it (a rejected
    explanation with its fix, and a sample with a rejection and why), simulate (model 3: one
    episode and an experiment job)."""
    out.mkdir(parents=True, exist_ok=True)
    context = browser.new_context(viewport={"width": 1360, "height": 900}, device_scale_factor=1)
    page = context.new_page()
    page.set_default_timeout(90_000)
    shots = []

    def shot(name: str) -> None:
        path = out / f"ui_{name}.png"
        page.evaluate("window.scrollTo(0, 0)")  # a full-page shot draws the sticky header where the page was scrolled
        page.screenshot(path=str(path), full_page=True)
        shots.append(path)

    page.goto(f"{base}/ui")
    page.wait_for_selector("[data-testid=model-row]")
    shot("models")
    page.goto(f"{base}/ui#/models/1")
    page.wait_for_function(
        "() => document.querySelector('[data-testid=success-map]')?.naturalWidth > 0"
        " && document.querySelector('[data-testid=training-points]')?.naturalWidth > 0"
    )
    shot("model")
    page.goto(f"{base}/ui#/models/1/try")
    page.wait_for_selector("[data-testid=explain-form] [data-parameter]")
    for name, value in BAD_GRASP.items():
        page.fill(f"input[name={name}]", str(value))
    page.click("[data-testid=explain-submit]")
    page.wait_for_selector("[data-testid=apply-fix]")
    seed = seed_with_rejections(base, page)
    page.fill("input[name=count]", "8")
    page.fill("input[name=seed]", str(seed))
    page.click("[data-testid=sample-submit]")
    page.wait_for_selector("[data-testid=sample-result] table")
    page.locator("[data-testid=sample-rejected] [data-testid=why]").first.click()
    page.wait_for_selector("[data-testid=sample-rejected] .why > *")
    shot("try")
    page.goto(f"{base}/ui#/models/3/simulate")  # the cup: an episode, and a small experiment (24 training, 2 per method)
    page.click("[data-testid=sim-run]")
    page.wait_for_function("() => document.querySelector('[data-testid=sim-snapshot]').naturalWidth > 0")
    page.fill("input[name=n_train]", "24")
    page.fill("input[name=n_eval]", "2")
    page.locator("[data-testid=experiment-start]").locator("xpath=..").locator("input[name=seed]").fill("5")
    page.click("[data-testid=experiment-start]")
    page.wait_for_selector("[data-testid=experiment-status][data-status]", timeout=180_000)
    shot("simulate")
    context.close()
    return shots


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--versions", type=int, default=5, help="new model versions per action for the cold success-map timing")
    ap.add_argument("--loads", type=int, default=5, help="fresh-context page loads to time")
    ap.add_argument("--shots", default=str(ROOT / "docs"), help="folder for the screenshots (docs/ui_*.png)")
    ap.add_argument("--no-shots", action="store_true", help="skip the screenshots")
    ap.add_argument("--chromium", default="/usr/bin/chromium")
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright  # deferred: `--help` starts without it

    load0 = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        port = free_port()
        proc = start_server(Path(tmp) / "ui.db", port, 1)
        base = f"http://127.0.0.1:{port}"
        try:
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=args.chromium, args=CHROMIUM_ARGS)
                shots = [] if args.no_shots else screenshots(browser, base, Path(args.shots))  # on the seeded database as shipped
                with httpx.Client(base_url=base, timeout=60) as c:
                    plots = bench_plots(c, args.versions)
                page_load(browser, base, "", "document.body.dataset.ready === '1'")  # the browser's own first start
                lists = [
                    page_load(browser, base, "", "document.querySelectorAll('[data-testid=model-row]').length > 0")
                    for _ in range(args.loads)
                ]
                ready = (
                    "document.querySelector('[data-testid=success-map]')?.naturalWidth > 0"
                    " && document.querySelector('[data-testid=training-points]')?.naturalWidth > 0"
                )
                page_load(browser, base, "#/models/1", ready)  # renders model 1's plots if the screenshots did not
                models = [page_load(browser, base, "#/models/1", ready) for _ in range(args.loads)]
                browser.close()
        finally:
            proc.terminate()
            proc.wait(15)

    def row(name: str, xs: list[float], target: str) -> str:
        return f"| {name} | {len(xs)} | {ms(statistics.median(xs))} | {ms(max(xs))} | {target} |"

    print(f"load average before / after: {load0[0]:.1f} / {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print("| what (loopback, 1 uvicorn worker) | n | median | max | target |")
    print("|---|---:|---:|---:|---|")
    print(row("success map PNG, grasp model, cold (renders)", plots["cold_grasp"], "< 300 ms"))
    print(row("  the server's CPU time for that render (Server-Timing)", plots["cpu_grasp"], ""))
    print(row("success map PNG, pull model, cold (renders)", plots["cold_pull"], "< 300 ms"))
    print(row("  the server's CPU time for that render (Server-Timing)", plots["cpu_pull"], ""))
    print(row("training points PNG, cold (renders)", plots["cold_points"], ""))
    print(row("success map PNG, cached", plots["cached"], "< 300 ms"))
    print(row("first page load /ui (fresh context, to the model list drawn)", lists, "< 1 s"))
    print(row("model page /ui#/models/1 (fresh context, both plots shown, plots cached)", models, ""))
    for s in shots:
        print(f"wrote {s.relative_to(ROOT) if s.is_relative_to(ROOT) else s}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
