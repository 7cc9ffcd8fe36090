"""Seeds and random streams: one seed fixes a run, each stream derived by name."""

from __future__ import annotations

import hashlib

import torch


def derive_seed(*parts: object) -> int:
    """A 63-bit seed from any parts (stable across processes and Python versions)."""
    text = "\x1f".join(str(p) for p in parts)
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "big") >> 1


def generator(seed: int, *stream: object) -> torch.Generator:
    """A CPU ``torch.Generator`` for the named sub-stream of ``seed``."""
    return torch.Generator().manual_seed(derive_seed(seed, *stream))
