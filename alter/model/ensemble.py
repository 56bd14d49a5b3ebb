"""The ensemble of heads (decoders on the shared frozen encoder) and the paper's model selection.

Training selection: the head whose training-frame embeddings are closest (cosine distance of the means)
to the validation frames' is trained; if every distance exceeds CD_new, a new head is made as a copy of the
closest one (empty bank, not usable); at capacity the least recently used head is dropped.
Inference selection: the head closest to the mean of the last incoming frames serves if its distance is
under CD_LiDAR and it is usable; otherwise the LiDAR-only prediction is used. (An ablation serves the head
published last instead of the nearest: ``serve="latest"``.)
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import torch

from alter.model.decoder import UNetDecoder


@dataclass(frozen=True)
class EnsembleConfig:
    """Thresholds from the paper; capacity and bank size are ours [R]."""

    cd_new: float = 0.45
    cd_lidar: float = 0.75
    capacity: int = 5
    bank_size: int = 100
    lr: float = 3e-3


def cosine_distance(query: torch.Tensor, bank: torch.Tensor) -> float:
    """1 - cos(mean of query rows, mean of bank rows); 1.0 for an empty bank."""
    if len(bank) == 0 or len(query) == 0:
        return 1.0
    a, b = query.mean(0), bank.mean(0)
    return float(1.0 - (a @ b) / (a.norm() * b.norm()).clamp_min(1e-12))


@dataclass(frozen=True)
class Published:
    """What inference sees of a head: a frozen copy of its decoder, bank and usability at publication."""

    decoder: UNetDecoder
    bank: torch.Tensor
    usable: bool


@dataclass
class Head:
    """One ensemble member: its decoder under training, optimiser, bank of training-frame embeddings and
    flags, and the version published for inference (None until its first training cycle has been
    published, except for pretrained heads)."""

    id: int
    decoder: UNetDecoder
    optimizer: torch.optim.Optimizer
    bank: torch.Tensor = field(default_factory=lambda: torch.zeros(0, 1280))
    usable: bool = False
    last_used: float = 0.0
    published: Published | None = None

    def remember(self, embeddings: torch.Tensor, bank_size: int) -> None:
        self.bank = torch.cat([self.bank, embeddings.detach().cpu()])[-bank_size:]

    def snapshot(self) -> Published:
        """A copy of the head as it stands, for publication once its training time has passed."""
        decoder = copy.deepcopy(self.decoder).eval()
        decoder.requires_grad_(False)
        return Published(decoder, self.bank.clone(), self.usable)


class Ensemble:
    """Heads, selection and bookkeeping; ``next_id`` numbers heads in creation order."""

    def __init__(self, config: EnsembleConfig = EnsembleConfig()) -> None:
        self.config = config
        self.heads: list[Head] = []
        self.next_id = 0
        self.latest: Head | None = None
        """The head published last (a pretrained head on adding, a trained one at its publication)."""

    def add(self, decoder: UNetDecoder, bank: torch.Tensor | None = None, usable: bool = False,
            now: float = 0.0, publish: bool = False) -> Head:
        """A new head around ``decoder`` (dropping the least recently used one at capacity); ``publish``
        makes it available to inference at once (a pretrained head)."""
        if len(self.heads) >= self.config.capacity:
            self.heads.remove(min(self.heads, key=lambda h: h.last_used))
        head = Head(self.next_id, decoder, torch.optim.Adam(decoder.parameters(), lr=self.config.lr),
                    bank if bank is not None else torch.zeros(0, 1280), usable, now)
        self.next_id += 1
        self.heads.append(head)
        if publish:
            self.publish(head, head.snapshot())
        return head

    def publish(self, head: Head, snapshot: Published) -> None:
        """Make ``snapshot`` what inference sees of ``head`` (if the head is still in the ensemble)."""
        if head in self.heads:
            head.published = snapshot
            self.latest = head

    def distances(self, query: torch.Tensor) -> list[float]:
        """Cosine distance of the query to each head's training bank, in head order."""
        return [cosine_distance(query, h.bank) for h in self.heads]

    def get(self, head_id: int) -> Head | None:
        return next((h for h in self.heads if h.id == head_id), None)

    def for_training(self, val_embeddings: torch.Tensor, now: float) -> tuple[Head, bool]:
        """The head to train on a buffer, and whether it was just created."""
        if not self.heads:
            raise RuntimeError("the ensemble is empty: add a (pretrained or fresh) head first")
        d = self.distances(val_embeddings)
        best = self.heads[min(range(len(d)), key=d.__getitem__)]
        if min(d) > self.config.cd_new:
            head = self.add(copy.deepcopy(best.decoder), now=now)
            return head, True
        best.last_used = now
        return best, False

    def for_inference(self, recent_embeddings: torch.Tensor, now: float, fallback: bool = True,
                      serve: str = "nearest", lidar_beyond: str = "cd_lidar") -> Head | None:
        """The head that should serve (its published version), or None for the LiDAR fallback; without
        ``fallback`` the chosen published head, however far or unusable. ``serve``: "nearest" (the paper's)
        or "latest" (the head published last, ignoring the distances: an ablation). ``lidar_beyond``: the
        threshold ("cd_lidar", the paper's, or "cd_new") past which the chosen head is too far to serve."""
        live = [h for h in self.heads if h.published is not None]
        if not live:
            return None
        d = {h.id: cosine_distance(recent_embeddings, h.published.bank) for h in live}
        head = self.latest if serve == "latest" and self.latest in live else min(live, key=lambda h: d[h.id])
        limit = self.config.cd_new if lidar_beyond == "cd_new" else self.config.cd_lidar
        if fallback and not (d[head.id] < limit and head.published.usable):
            return None
        head.last_used = now
        return head
