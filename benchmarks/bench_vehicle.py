"""Benchmark: through the MAVLink emulator, from a new position and measurement to the
next target sent, with N samples already in the map.

A one-robot MaxVar session on a site (a lat/lon box) with the map ``adaptsamp fly``
chooses (:func:`adaptsamp.cli.fly.site_config`: a refit every 100 samples or on a
4-sigma surprise, rank-one updates between; the sparse map from 500 distinct points
on more than 1,500 candidates) is told the Wi-Fi field's noisy values at ``N``
random candidates, then flown by :class:`adaptsamp.vehicle.Bridge` against the
:class:`~adaptsamp.vehicle.emulator.Emulator` on UDP loopback for ``--steps``
samples. A step is timed by the bridge: from the arrival of the measurement
message to the next ``SET_POSITION_TARGET_GLOBAL_INT`` sent (the session's tell
and ask, and the send). The state file is saved after each target is sent, off the
step (its time is printed too). The emulator runs on a thread of the same process.

Targets: median step <= 50 ms at 1,000 samples, <= 200 ms at 10,000 (sparse).

Run as ``python benchmarks/bench_vehicle.py`` (``--help`` for options).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

import torch

from adaptsamp import Session
from adaptsamp.cli.fly import site_config
from adaptsamp.vehicle import Bridge, Emulator
from adaptsamp.vehicle.emulator import wifi_field

#: Sites: (name, bbox) at 10 m spacing.
SITES = {
    # About 1 km x 1 km: 10,201 candidates (the sparse map beyond 500 distinct points).
    "1km": [8.50, 47.370, 8.5132, 47.379],
    # About 300 m x 300 m: 900 candidates (the exact map, refitted every 100).
    "300m": [8.50, 47.370, 8.50396, 47.3727],
}


def study(site: str) -> dict:
    return {
        "name": "bench-vehicle",
        "seed": 7,
        "workspace": {"bbox": SITES[site], "spacing": 10},
        "sweep": {"scenarios": ["RW"], "variants": ["MaxVar"]},
        "scenarios": {
            "RW": {"team": {"starts": [[0, 0]], "battery_s": 1e6}, "opening": {"samples": 1}}
        },
        "run": {"max_samples": 100_000, "max_time_s": 1e6},
    }


def measure(site: str, samples: int, steps: int) -> dict:
    session = Session.from_config(site_config(study(site), [], flat=True))
    ws = session.workspace
    field = wifi_field(ws, (100.0, -50.0), seed=1)
    cand = session.candidates
    g = torch.Generator().manual_seed(samples)
    index = torch.randint(len(cand), (samples,), generator=g)
    t0 = time.perf_counter()
    session.ask(0)
    for k, i in enumerate(index.tolist()):
        x, y = cand[i].tolist()
        # A millisecond apart: the mission's clock starts where the told samples end.
        session.tell(0, x, y, field(x, y), time=1e-3 * (k + 1))
    fill_s = time.perf_counter() - t0
    frame = ws.site.frame
    calls: dict[str, list[float]] = {"tell": [], "ask": []}
    kind = type(session)
    originals = {name: vars(kind)[name] for name in calls}
    for name, method in originals.items():

        def timed(self, *a, _method=method, _name=name, **k):  # the session's share of a step
            t = time.perf_counter()
            try:
                return _method(self, *a, **k)
            finally:
                calls[_name].append(1000 * (time.perf_counter() - t))

        # On the class, so the state's snapshot (the instance's objects) is as without it.
        setattr(kind, name, timed)
    lat, lon = frame.to_latlon(*session.robots[0].position.tolist())
    with tempfile.TemporaryDirectory() as tmp:
        state = Path(tmp) / "bench.session"
        saves: list[float] = []
        with Emulator(
            "udpin:127.0.0.1:0",
            home=(float(lat), float(lon)),
            frame=frame,
            speed=5000,
            field=field,
            rate_hz=50,
            measure_hz=50,
        ) as vehicle:
            bridge = Bridge(session, f"udpout:127.0.0.1:{vehicle.address[1]}", state=state)
            save = bridge._save

            def timed_save() -> None:
                t = time.perf_counter()
                save()
                saves.append(time.perf_counter() - t)

            bridge._save = timed_save  # type: ignore[method-assign]
            with bridge:
                bridge.fly(samples=steps + 1)
    for name, method in originals.items():
        setattr(kind, name, method)
    step = [s.step_ms for s in bridge.samples if s.step_ms is not None]
    return {
        "site": site,
        "candidates": len(cand),
        "samples": samples,
        "backend": session.config.model.backend.name,
        "map": type(session.field_map).__name__,
        "fill_s": round(fill_s, 1),
        "steps": len(step),
        "step_ms_median": round(statistics.median(step), 1),
        "step_ms_mean": round(statistics.mean(step), 1),
        "step_ms_max": round(max(step), 1),
        "tell_ms_median": round(statistics.median(calls["tell"][-steps:]), 1),
        "ask_ms_median": round(statistics.median(calls["ask"][-steps:]), 1),
        "save_ms_median": round(1000 * statistics.median(saves), 1),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=40, help="samples timed per case (40)")
    p.add_argument(
        "--cases",
        nargs="*",
        default=["300m:1000", "1km:1000", "1km:10000"],
        help="SITE:SAMPLES cases (300m:1000 1km:1000 1km:10000)",
    )
    args = p.parse_args()
    torch.set_num_threads(1)
    print(f"load average before: {os.getloadavg()[0]:.1f}", flush=True)
    for case in args.cases:
        site, samples = case.split(":")
        print(json.dumps(measure(site, int(samples), args.steps)), flush=True)
    print(f"load average after: {os.getloadavg()[0]:.1f}", flush=True)


if __name__ == "__main__":
    main()
