"""Steady states of the NaP gates from the packed parameters ``nap_par`` (absolute potentials).

z∞(V) = 1/(1 + K_z·exp(S_z·(E_z − V))) for z = m, h (the kernel's formula, evaluated the same way
so that results are bit-identical). The design rules in :mod:`.rules` take potentials relative to
rest instead; these take the compiled, absolute rows.
"""

from __future__ import annotations

import numpy as np

from .fields import NAP_EH, NAP_EM, NAP_KH, NAP_KM, NAP_SH, NAP_SM

__all__ = ["h_inf", "initial_gates", "m_inf"]


def h_inf(nap_par: np.ndarray, V: np.ndarray) -> np.ndarray:
    """h∞(V) (dimensionless) for each NaP column of ``nap_par``; ``V`` (mV) per NaP neuron."""
    z = nap_par[NAP_KH] * np.exp(nap_par[NAP_SH] * (nap_par[NAP_EH] - V))
    return 1.0 / (1.0 + z)


def m_inf(nap_par: np.ndarray, V: np.ndarray) -> np.ndarray:
    """m∞(V) (dimensionless) for each NaP column of ``nap_par``; ``V`` (mV) per NaP neuron."""
    return 1.0 / (1.0 + nap_par[NAP_KM] * np.exp(nap_par[NAP_SM] * (nap_par[NAP_EM] - V)))


def initial_gates(
    nap_par: np.ndarray, V: np.ndarray, m0: np.ndarray | None = None, h0: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(m, h) at the start of a run: ``m0``/``h0`` where given (not NaN), else m∞(V), h∞(V).

    ``V`` (mV) holds the initial potential of each NaP neuron (``V0[nap_idx]``).
    """
    m = m_inf(nap_par, V)
    h = h_inf(nap_par, V)
    if m0 is not None:
        m = np.where(np.isnan(m0), m, m0)
    if h0 is not None:
        h = np.where(np.isnan(h0), h, h0)
    return m, h
