"""Debian's Chromium through Playwright, for the tests of pages (the report, the live map)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from tests.optional import needs_file, needs_module

CHROMIUM = Path("/usr/bin/chromium")
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def playwright() -> Any:
    """``playwright.sync_api`` with Debian's Chromium present (else skipped, or failed in CI)."""
    needs_file(CHROMIUM, "apt-get install chromium")
    return needs_module("playwright.sync_api", "pip install playwright")


@contextmanager
def new_page(
    sync_api: Any,
    profile: Path,
    viewport: dict[str, int],
    keep: Callable[[str], bool] = lambda url: True,
) -> Iterator[tuple[Any, list[str], list[str]]]:
    """A page in a fresh profile; (page, console errors, the URLs it requested that ``keep``
    keeps), closed after."""
    errors: list[str] = []
    requests: list[str] = []
    with sync_api.sync_playwright() as p:
        context = p.chromium.launch_persistent_context(
            str(profile),
            executable_path=str(CHROMIUM),
            headless=True,
            args=FLAGS,
            viewport=viewport,
        )
        try:
            page = context.new_page()
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("request", lambda r: requests.append(r.url) if keep(r.url) else None)
            yield page, errors, requests
        finally:
            context.close()
