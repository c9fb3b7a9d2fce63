"""The autoencoder the trainer's tests build around an encoder, sized from a toy dataset."""

from __future__ import annotations

from dadyn.data.dataset import TransferDataset
from dadyn.models.autoencoder import Autoencoder
from dadyn.models.encoder import Encoder


def autoencoder_for(encoder: Encoder, data: TransferDataset, **kwargs: int) -> Autoencoder:
    """An :class:`Autoencoder` for the two robots of ``data`` around ``encoder``; ``kwargs``
    (e.g. ``hidden``) go to the constructor."""
    return Autoencoder(
        encoder,
        n_domains=2,
        window=data.window.length,
        n_features=data.n_features,
        action_dim=data.action_dim,
        **kwargs,
    )
