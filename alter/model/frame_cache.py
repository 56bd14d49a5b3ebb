"""The frozen encoder runs once per frame: ``FrameCache`` crops and resizes each image to the model's input,
encodes it, and keeps the features and embedding by image time for inference, labels and training. Several
learners (ALTER and its variants) can share one cache, so a frame is encoded once whoever asks."""

from __future__ import annotations

import zlib
from collections import OrderedDict

import numpy as np
import torch

from alter.frames import CameraImage
from alter.model.device import autocast, resolve_precision
from alter.model.encoded import EncodedFrame, encode
from alter.model.encoder import FrozenEncoder
from alter.model.shape import ModelInput

__all__ = ["FrameCache", "ModelInput"]


class FrameCache:
    """Encoded frames by image time, the newest ``capacity`` kept. With ``precision`` resolving to bf16 the
    encoder runs under bf16 autocast and the features are kept in bf16 (the decoder's convolutions take them
    in bf16 anyway), which halves the cache (~1.4 MB a 512x384 frame) and the encoder's time; embeddings stay
    fp32."""

    def __init__(self, encoder: FrozenEncoder, model_input: ModelInput = ModelInput(), capacity: int = 96,
                 precision: str = "auto") -> None:
        self.encoder, self.input, self.capacity = encoder, model_input, capacity
        self.precision = resolve_precision(precision, self.device)
        self._frames: OrderedDict[float, EncodedFrame] = OrderedDict()
        self._prints: dict[float, int] = {}
        """Image fingerprint per time: a different image at a time seen before is encoded afresh."""

    @property
    def device(self) -> torch.device:
        return next(self.encoder.parameters()).device

    def encode(self, image: CameraImage) -> EncodedFrame:
        """The frame of this image, encoding it on first sight."""
        frame, print_ = self._frames.get(image.t), zlib.crc32(np.ascontiguousarray(image.image).data)
        if frame is None or self._prints.get(image.t) != print_:
            with autocast(self.precision, self.device):
                feats, emb = encode(self.encoder, self.input.crop(image.image)[None])
            dtype = torch.bfloat16 if self.precision == "bf16" else torch.float32
            frame = EncodedFrame(image.t, [f[0].to(dtype) for f in feats], emb[0].float())
            self._frames.pop(image.t, None)
            self._frames[image.t], self._prints[image.t] = frame, print_
            while len(self._frames) > self.capacity:
                self._prints.pop(self._frames.popitem(last=False)[0], None)
        return frame

    def get(self, t: float) -> EncodedFrame | None:
        return self._frames.get(t)

    def labelled(self, image: CameraImage, cost: np.ndarray) -> EncodedFrame:
        """The frame of ``image`` with its label (cost (rows, W) at image resolution, NaN unlabelled)
        attached at the model's resolution; a copy, so learners sharing the cache never see each other's
        state."""
        frame = self.encode(image)
        label = torch.from_numpy(np.ascontiguousarray(self.input.to_model(cost), np.float32)).to(self.device)
        return EncodedFrame(frame.t, frame.feats, frame.embedding, label)
