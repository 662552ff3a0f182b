"""The names of the excitations an identification run can play (§4.4's PRBS and beyond it).

One home for the words ``--excitation`` offers and :func:`identification.input_design.design`
makes. It imports nothing, so that ``tasrobot --help`` can list the kinds without loading
numpy or the rest of :mod:`identification`.
"""

from __future__ import annotations

__all__ = ["KINDS"]

#: The kinds :func:`identification.input_design.design` makes: a maximal-length PRBS
#: (SYSID1's at 12 stages), a Schroeder-phased multisine and a swept-sine chirp.
KINDS: tuple[str, ...] = ("prbs", "multisine", "chirp")
