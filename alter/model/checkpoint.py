"""Checkpoints of an ensemble's heads (decoder weights, embedding bank, usability) with a schema version
and what they were trained with, so a stale or foreign file fails loudly instead of loading wrongly."""

from __future__ import annotations

import os
from pathlib import Path

import torch

from alter.model.decoder import UNetDecoder
from alter.model.ensemble import Head

SCHEMA = "alter-sim/heads"
VERSION = 2
ENCODER = "efficientnet-lite0"


class CheckpointError(ValueError):
    """A checkpoint that cannot be used: missing, corrupt, another schema or version, another model shape."""


def save_heads(path: Path, heads: list[Head], decoder_widths: tuple[int, ...], input_size: tuple[int, int],
               meta: dict | None = None) -> None:
    """Write heads atomically (a temporary file renamed into place): a killed run leaves no half file."""
    payload = {"schema": SCHEMA, "version": VERSION, "encoder": ENCODER, "decoder_widths": list(decoder_widths),
               "input_size": list(input_size), "meta": meta or {},
               "heads": [{"id": h.id, "state_dict": h.decoder.state_dict(), "bank": h.bank.cpu(),
                          "usable": h.usable} for h in heads]}
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + f".tmp{os.getpid()}")
    torch.save(payload, tmp)
    os.replace(tmp, path)


def _read(path: Path) -> dict:
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for a damaged file
        raise CheckpointError(f"checkpoint {path} is corrupt or not a torch file ({type(exc).__name__})") from None
    if not isinstance(payload, dict) or payload.get("schema") != SCHEMA:
        raise CheckpointError(f"checkpoint {path} is not an alter-sim heads file (schema "
                              f"{payload.get('schema') if isinstance(payload, dict) else None!r})")
    return payload


def load_heads(path: Path, decoder_widths: tuple[int, ...], input_size: tuple[int, int]) -> tuple[list[Head], dict]:
    """Heads and the saved metadata; fails with CheckpointError naming what does not match."""
    path = Path(path)
    payload = _read(path)
    if payload.get("version") != VERSION:
        raise CheckpointError(f"checkpoint {path} has schema version {payload.get('version')}, this alter-sim "
                              f"reads version {VERSION}: rebuild it")
    for key, want in (("encoder", ENCODER), ("decoder_widths", list(decoder_widths)),
                      ("input_size", list(input_size))):
        if payload.get(key) != want:
            raise CheckpointError(f"checkpoint {path} was made with {key} = {payload.get(key)}, not {want}")
    heads = []
    for h in payload["heads"]:
        decoder = UNetDecoder(tuple(decoder_widths))
        try:
            decoder.load_state_dict(h["state_dict"], strict=True)
        except RuntimeError as exc:
            raise CheckpointError(f"checkpoint {path}: head {h['id']} does not fit the decoder: {exc}") from None
        heads.append(Head(int(h["id"]), decoder, torch.optim.Adam(decoder.parameters()), h["bank"].float(),
                          bool(h["usable"])))
    return heads, payload["meta"]
