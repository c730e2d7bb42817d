"""The exported graphs as torch modules, and their input/output names: the web app's contract.
Pose units in and out (normalisation baked in); B and T dynamic.

  SAE, ASAE decoder:    latent [B,T,Z]                        → pose [B,T,D]
  CASAE, ASFSAE:        latent [B,T,Z], style [B,T,S] one-hot → pose [B,T,D]
  DASAE decoder:        content [B,T,Zc], style_code [B,T,k]  → pose [B,T,D]
  encoders:             pose [B,T,D] (+ style [B,T,S] for CASAE) → latent [B,Z]
                        (DASAE: content [B,Zc], style_code [B,k])
  style classifier:     pose [B,T,D] → style_probabilities [B,S]
"""

from __future__ import annotations

import torch
from torch import nn

from ..models.config import style_input
from ..models.model import Autoencoder


class DecoderGraph(nn.Module):
    def __init__(self, ae: Autoencoder):
        super().__init__()
        self.ae = ae

    def forward(self, latent: torch.Tensor, cond: torch.Tensor | None = None) -> torch.Tensor:
        return self.ae.decode(latent, cond)


class EncoderGraph(nn.Module):
    def __init__(self, ae: Autoencoder):
        super().__init__()
        self.ae = ae

    def forward(self, pose: torch.Tensor, style: torch.Tensor | None = None):
        x = self.ae.norm.normalize(pose)
        if style is not None:
            x = torch.cat([x, style], dim=-1)  # [B,T,D] + [B,T,S] -> [B,T,D+S]
        codes = self.ae.encoder(x)
        return tuple(codes) if len(codes) > 1 else codes[0]


class StyleClassifierGraph(nn.Module):
    def __init__(self, classifier: nn.Module):
        super().__init__()
        self.classifier = classifier

    def forward(self, pose: torch.Tensor) -> torch.Tensor:
        return torch.softmax(self.classifier(pose), dim=-1)  # [B, T, D] -> [B, S]


def io_names(kind: str) -> dict:
    if style_input(kind) == "code":
        return {
            "decoder_inputs": ["content", "style_code"],
            "encoder_inputs": ["pose"],
            "encoder_outputs": ["content", "style_code"],
        }
    return {
        "decoder_inputs": ["latent", "style"] if style_input(kind) == "one-hot" else ["latent"],
        "encoder_inputs": ["pose", "style"] if kind == "casae" else ["pose"],
        "encoder_outputs": ["latent"],
    }
