"""Reconstruction variants of the paper's AVIC (issue 8; docs/AVIC_LOSS.md, docs/RECONSTRUCTION.md):

* loss laws: :mod:`.lookahead`, :mod:`.rtrl`, :mod:`.refmodel` (shared pieces :mod:`.loss_common`);
* the damping map :mod:`.dampmap`;
* network variants (activation, input, outputs) :mod:`.net` (pieces :mod:`.net_pieces`);
* readable twins :mod:`.loss_twin`, :mod:`.net_twin` (need torch).

Each law file registers its law(s) in :mod:`core.force.registry`.
"""
