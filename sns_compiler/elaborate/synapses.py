"""Synapse values: every pending statement evaluated against the finished neuron table.

Thresholds and reversals relative to rest read the neuron columns; a design rule in ``g_max`` is
evaluated once per distinct context (the pre/post values it depends on), not once per synapse.
"""

from __future__ import annotations

import re
from collections.abc import Callable

import numpy as np

from .. import rules as rules_mod
from ..errors import ErrorCollector, Loc
from ..units import Quantity
from .defaults import SYN_DIMS
from .results import Frame, PendingSynapses, Raw

_CALL = re.compile(r"\b(?:" + "|".join(rules_mod.RULES) + r")\s*\(")


class SynapseValues:
    """The synapse columns (a part of the Elaborator)."""

    errors: ErrorCollector
    pending: list[PendingSynapses]
    env_of: Callable[[Raw, Frame], dict[str, Quantity]]

    def resolve_synapses(
        self, cols: dict[str, np.ndarray], nap: dict[str, np.ndarray]
    ) -> tuple[list[np.ndarray], list[str], list[str], list[int]]:
        """Evaluate every pending synapse statement against the finished neuron table."""
        out_cols: dict[str, list[np.ndarray]] = {
            k: [] for k in ("pre", "post", "g_max", "E_syn", "E_lo", "E_hi", "type", "stmt")
        }
        type_names: list[str] = []
        tix: dict[str, int] = {}
        stmt_locs: list[str] = []
        E_r, R = cols["E_r"], cols["R"]
        for k, ps in enumerate(self.pending):
            frame, f = ps.frame, ps.fields
            chain = frame.chain
            a, b = ps.pre, ps.post
            n = len(a)
            stmt_loc = frame.src.loc(frame.path + ("synapses", ps.index))
            stmt_locs.append(str(stmt_loc))
            qname = (
                (frame.prefix + ps.spec.type)
                if ps.type_def.src is frame.src
                and frame.path
                and ps.type_def.path[: len(frame.path)] == frame.path
                else ps.spec.type
            )
            if qname not in tix:
                tix[qname] = len(type_names)
                type_names.append(qname)

            def val(key: str, f: dict = f, frame: Frame = frame, chain: tuple = chain) -> float | None:
                raw = f[key]
                return self.quantity(raw, SYN_DIMS[key], self.env_of(raw, frame), chain, key)  # type: ignore[attr-defined]

            ok = True
            for absn, reln in (("E_syn", "dE"),):
                if absn in f and reln in f:
                    self.errors.add(
                        f[reln].loc,
                        f"give either '{absn}' or '{reln}', not both",
                        f"'{absn}' (absolute) or '{reln}' (relative to the postsynaptic rest)",
                    )
                    ok = False
            if "E_syn" not in f and "dE" not in f:
                self.errors.add(
                    stmt_loc,
                    "synapse has no reversal potential",
                    "'E_syn' or 'dE' in the synapse type",
                    chain,
                )
                ok = False
            if not ok:
                continue
            if "E_syn" in f:
                v = val("E_syn")
                if v is None:
                    continue
                E_syn = np.full(n, v)
            else:
                v = val("dE")
                if v is None:
                    continue
                E_syn = E_r[b] + v
            if ("E_lo" in f or "E_hi" in f) and ("lo" in f or "R" in f):
                self.errors.add(
                    f.get("lo", f.get("R")).loc,
                    "thresholds are given both absolute and relative",
                    "either E_lo and E_hi, or lo and R",
                )
                continue
            if "E_lo" in f or "E_hi" in f:
                if "E_lo" not in f or "E_hi" not in f:
                    self.errors.add(
                        (f.get("E_lo") or f.get("E_hi")).loc,
                        "give both 'E_lo' and 'E_hi'",
                        "absolute thresholds in pairs",
                    )
                    continue
                lo_v, hi_v = val("E_lo"), val("E_hi")
                if lo_v is None or hi_v is None:
                    continue
                E_lo, E_hi = np.full(n, lo_v), np.full(n, hi_v)
                if hi_v <= lo_v:
                    self.errors.add(
                        f["E_hi"].loc,
                        f"E_hi ({hi_v:g} mV) must be above E_lo ({lo_v:g} mV)",
                        "E_hi > E_lo",
                        chain,
                    )
                    continue
            else:
                lo_v = val("lo") if "lo" in f else 0.0
                r_v = val("R") if "R" in f else None
                if lo_v is None or ("R" in f and r_v is None):
                    continue
                E_lo = E_r[a] + lo_v
                E_hi = E_lo + (r_v if r_v is not None else R[a])
                if r_v is not None and r_v <= 0:
                    self.errors.add(
                        f["R"].loc,
                        f"'R' must be > 0, found {r_v:g} mV",
                        "a positive range such as '20 mV'",
                        chain,
                    )
                    continue
            if "g_max" not in f and ps.g_file is None:
                self.errors.add(
                    stmt_loc,
                    "synapse has no 'g_max'",
                    "g_max in the synapse type or the statement",
                    chain,
                )
                continue
            if ps.g_file is not None and "g_max" not in ps.spec.model_fields_set:
                g = ps.g_file.astype(np.float64)
            else:
                g = self._g_max(f["g_max"], frame, a, b, E_syn, E_lo, E_hi, cols, nap)
                if g is None:
                    continue
            if np.any(g < 0):
                self.errors.add(
                    f["g_max"].loc if "g_max" in f else stmt_loc,
                    f"g_max must be ≥ 0, found {g.min():g} µS",
                    "a non-negative conductance",
                    chain,
                )
                continue
            out_cols["pre"].append(a)
            out_cols["post"].append(b)
            out_cols["g_max"].append(g)
            out_cols["E_syn"].append(np.asarray(E_syn, dtype=np.float64))
            out_cols["E_lo"].append(np.asarray(E_lo, dtype=np.float64))
            out_cols["E_hi"].append(np.asarray(E_hi, dtype=np.float64))
            out_cols["type"].append(np.full(n, tix[qname], dtype=np.int32))
            out_cols["stmt"].append(np.full(n, k, dtype=np.int32))
        arrays = [
            np.concatenate(out_cols[c])
            if out_cols[c]
            else np.zeros(
                0,
                dtype=np.int64
                if c in ("pre", "post")
                else (np.int32 if c in ("type", "stmt") else np.float64),
            )
            for c in out_cols
        ]
        return arrays, type_names, stmt_locs, []

    def _g_max(
        self,
        raw: Raw,
        frame: Frame,
        a: np.ndarray,
        b: np.ndarray,
        E_syn: np.ndarray,
        E_lo: np.ndarray,
        E_hi: np.ndarray,
        cols: dict[str, np.ndarray],
        nap: dict[str, np.ndarray],
    ) -> np.ndarray | None:
        e = self.env_of(raw, frame)
        text = raw.value
        uses_rule = isinstance(text, str) and bool(_CALL.findall(text))
        n = len(a)
        if not uses_rule or n == 0:
            v = self.quantity(raw, "conductance", e, frame.chain, "g_max")
            return None if v is None else np.full(n, v)
        E_rp = cols["E_r"][b]
        has = ~np.isnan(nap["G_Na"][b])
        ctx = np.column_stack(
            [
                E_hi - E_lo,
                E_syn - E_rp,
                cols["G_m"][b],
                cols["C"][b],
                cols["I_bias"][b],
                has.astype(float),
                np.where(has, nap["G_Na"][b], 0),
                np.where(has, nap["S_m"][b], 0),
                np.where(has, nap["E_m"][b] - E_rp, 0),
                np.where(has, nap["K_m"][b], 0),
                np.where(has, nap["S_h"][b], 0),
                np.where(has, nap["E_h"][b] - E_rp, 0),
                np.where(has, nap["K_h"][b], 0),
                np.where(has, nap["E_Na"][b] - E_rp, 0),
                np.where(has, nap["tau_h_max"][b], 0),
            ]
        )
        if n == 1:  # the commonest statement: one synapse, one context (np.unique costs ~0.2 ms)
            uniq, inverse = ctx, np.zeros(1, dtype=np.intp)
        else:
            uniq, inverse = np.unique(ctx, axis=0, return_inverse=True)
        values = np.empty(len(uniq))
        keys = (
            "R",
            "dE",
            "G_m",
            "C",
            "I_bias_post",
            "has",
            "G_Na",
            "S_m",
            "E_m",
            "K_m",
            "S_h",
            "E_h",
            "K_h",
            "dE_Na",
            "tau_h_max",
        )
        for u, row in enumerate(uniq):
            c = dict(zip(keys, (float(x) for x in row)))
            has_nap = c.pop("has") > 0
            c.pop("I_bias_post")
            if not has_nap:
                for k in ("G_Na", "S_m", "E_m", "K_m", "S_h", "E_h", "K_h", "dE_Na", "tau_h_max"):
                    c.pop(k)
            c["dE_syn"] = c["dE"]
            self.rule_ctx.values = c
            v = self.quantity(raw, "conductance", e, frame.chain, "g_max")
            self.rule_ctx.values = {}
            if v is None:
                return None
            values[u] = v
        return values[inverse.reshape(-1)]

    def _check_duplicates(
        self,
        pre: np.ndarray,
        post: np.ndarray,
        styp: np.ndarray,
        sstmt: np.ndarray,
        locs: list[str],
        type_names: list[str],
    ) -> None:
        if len(pre) < 2:
            return
        order = np.lexsort((styp, post, pre))
        p, q, t = pre[order], post[order], styp[order]
        dup = np.nonzero((p[1:] == p[:-1]) & (q[1:] == q[:-1]) & (t[1:] == t[:-1]))[0]
        reported: set[tuple[int, int]] = set()
        for d in dup[:20]:
            s1, s2 = order[d], order[d + 1]
            pair = (int(sstmt[s1]), int(sstmt[s2]))
            if pair in reported:
                continue
            reported.add(pair)
            first, second = sorted(pair)
            loc = _parse_loc(locs[second])
            self.errors.add(
                loc,
                f"duplicate synapse of type '{type_names[t[d]]}' from '{self.table.names[p[d]]}' to "
                f"'{self.table.names[q[d]]}'"
                + (
                    f" (also defined at {locs[first]})"
                    if first != second
                    else " (the statement connects the pair twice)"
                ),
                "one synapse per pair and type (use another type or a larger g_max)",
            )


def _parse_loc(text: str) -> Loc:
    m = re.fullmatch(r"(.*):(\d+):(\d+)", text)
    if m:
        return Loc(m.group(1), int(m.group(2)), int(m.group(3)))
    return Loc(text)
