"""Benchmark: the live page at 10 tells a second: how soon each new sample shows, and memory.

A session (one UAV on the reference study's 9 x 14 m area, MaxVar after a
random-walk opening, the Wi-Fi field's noisy values) is told a measurement every
``1 / --rate`` seconds for ``--seconds`` (30; ``--minutes 10`` for the long
run), each followed by an ``ask`` and the live view's update, in this process,
as a robot's own process would drive :class:`adaptsamp.live.LiveView`. Debian's
Chromium (Playwright through ``executable_path``) shows the page; a
MutationObserver in the page stamps each change of its sample counter with the
wall clock, so each sample's latency is the time from the start of its
``tell`` to the first moment the page showed at least that many samples.

Printed, not asserted: the latency's median, 95th percentile and largest, the
samples shown later than 1 s, the tells that fell behind the schedule, and the
resident memory of this process (session and server) and the page's JS heap
at the start and at the end (``--baseline``: first the same tells without the page,
so that the session's own growth is told apart from the server's). Run as
``python benchmarks/bench_live.py``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import torch

from adaptsamp import Session
from adaptsamp.fields import FIELDS
from adaptsamp.live import LiveView

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run"]
OBSERVE = """() => {
  window.seen = [];
  const el = document.getElementById("samples");
  new MutationObserver(() => window.seen.push([Number(el.textContent), Date.now()]))
    .observe(el, {childList: true, characterData: true, subtree: true});
}"""


def config(samples: int) -> dict:
    return {
        "name": "bench-live",
        "seed": 5,
        "scenarios": {"RW": {"team": {"battery_s": 5.0 * samples + 100}}},
        "run": {"max_samples": samples + 100},
        "sweep": {"scenarios": ["RW"], "variants": ["MaxVar"], "sources": [[4, 7]]},
    }


def rss_mb() -> float:
    """Resident memory of this process (MiB), from /proc."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(q * (len(ordered) - 1)))]


def driver(count: int) -> tuple[Session, Callable[[], None]]:
    """A fresh session, and one ask and tell of it (the field's noisy value at the target)."""
    session = Session.from_config(config(count))
    field = FIELDS.build({"name": "wifi", "source": [4.0, 7.0]}, bounds=session.workspace.bounds)
    noise = torch.Generator().manual_seed(11)

    def tell() -> None:
        target = session.ask(0)
        assert target is not None, "the battery ran out: raise it"
        x, y = target.tolist()
        session.tell(0, x, y, float(field(target, generator=noise)))

    return session, tell


def main() -> None:
    p = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    p.add_argument("--seconds", type=float, default=30.0, help="how long to tell (30)")
    p.add_argument("--minutes", type=float, help="how long to tell, in minutes (10: the target)")
    p.add_argument("--rate", type=float, default=10.0, help="tells a second (10)")
    p.add_argument(
        "--baseline",
        action="store_true",
        help="first drive a session the same way without the page, for its memory alone",
    )
    p.add_argument("--json", type=Path, help="also write the figures here")
    args = p.parse_args()
    from playwright.sync_api import sync_playwright

    seconds = args.minutes * 60 if args.minutes else args.seconds
    count = int(seconds * args.rate)
    period = 1.0 / args.rate
    baseline = None
    if args.baseline:
        session, tell = driver(count)
        tell()
        start_mb = rss_mb()
        start = time.monotonic()
        for k in range(count):
            time.sleep(max(0.0, start + k * period - time.monotonic()))
            tell()
        baseline = (start_mb, rss_mb())
        del session, tell
    session, tell = driver(count)
    tell()  # the page's first map
    tells: list[float] = []
    behind = 0
    with LiveView(session) as view, sync_playwright() as pw, tempfile.TemporaryDirectory() as tmp:
        browser = pw.chromium.launch_persistent_context(
            tmp, executable_path=CHROMIUM, headless=True, args=FLAGS
        )
        page = browser.new_page()
        page.goto(view.url, wait_until="load", timeout=60_000)
        page.wait_for_function(
            "document.getElementById('samples').textContent === '1'", timeout=60_000
        )
        page.evaluate(OBSERVE)
        heap = "performance.memory ? performance.memory.usedJSHeapSize / 1048576 : null"
        rss_start, heap_start = rss_mb(), page.evaluate(heap)
        start = time.monotonic()
        for k in range(count):
            due = start + k * period
            wait = due - time.monotonic()
            if wait > 0:
                time.sleep(wait)
            else:
                behind += 1
            tells.append(time.time())
            tell()
            view.update()
        try:
            page.wait_for_function(
                f"Number(document.getElementById('samples').textContent) >= {count + 1}",
                timeout=60_000,
            )
        except Exception:
            shown = {k: page.text_content(f"#{k}") for k in ("samples", "status", "mapstate")}
            shown["reconnects"] = page.evaluate("document.body.dataset.reconnects || '0'")
            raise SystemExit(
                f"the page did not show all {count + 1} samples within 60 s of the last tell: "
                f"it shows {shown}; the feed is at version {view.feed.version}"
            ) from None
        elapsed = time.monotonic() - start
        seen = page.evaluate("window.seen")
        reconnects = int(page.evaluate("document.body.dataset.reconnects || '0'"))
        rss_end, heap_end = rss_mb(), page.evaluate(heap)
        browser.close()
    latencies = []
    j = 0
    for k, told in enumerate(tells):
        want = k + 2  # sample k of the loop is the page's (k + 2)-th
        while j < len(seen) and seen[j][0] < want:
            j += 1
        latencies.append(seen[j][1] / 1e3 - told)
    figures = {
        "tells": count,
        "rate_per_s": args.rate,
        "seconds": elapsed,
        "latency_ms_median": 1e3 * statistics.median(latencies),
        "latency_ms_p95": 1e3 * percentile(latencies, 0.95),
        "latency_ms_max": 1e3 * max(latencies),
        "later_than_1s": sum(t > 1.0 for t in latencies),
        "tells_behind_schedule": behind,
        "page_reconnects": reconnects,
        "rss_mb_start": rss_start,
        "rss_mb_end": rss_end,
        "page_heap_mb_start": heap_start,
        "page_heap_mb_end": heap_end,
        "samples_at_end": session.num_samples,
        "baseline_rss_mb_start": None if baseline is None else baseline[0],
        "baseline_rss_mb_end": None if baseline is None else baseline[1],
    }
    print(
        f"{count:,} tells at {args.rate:g}/s over {elapsed:.1f} s "
        f"({behind} behind schedule, {reconnects} reconnects of the page); the page showed "
        f"each new sample after "
        f"{figures['latency_ms_median']:.0f} ms median, {figures['latency_ms_p95']:.0f} ms p95, "
        f"{figures['latency_ms_max']:.0f} ms at most; {figures['later_than_1s']} later than 1 s"
    )
    print(
        f"memory: this process (session + server) {rss_start:.0f} -> {rss_end:.0f} MiB RSS; "
        f"the page's JS heap {heap_start or float('nan'):.1f} -> {heap_end or float('nan'):.1f} MiB"
    )
    if baseline is not None:
        print(
            f"the same tells without the page (before it, in this process): "
            f"{baseline[0]:.0f} -> {baseline[1]:.0f} MiB RSS"
        )
    if args.json:
        args.json.write_text(json.dumps(figures, indent=1) + "\n")


if __name__ == "__main__":
    main()
