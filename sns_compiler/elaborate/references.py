"""Neuron references: 'name', 'group', 'group[3]', 'group[2:5]', 'inst.port', 'inst.sub.port'."""

from __future__ import annotations

import re

import numpy as np

from ..errors import ErrorCollector, did_you_mean
from ..graph import InstanceInfo
from .results import Frame, Raw


class References:
    """Resolution of neuron references to indices (a part of the Elaborator)."""

    errors: ErrorCollector
    instances: dict[str, InstanceInfo]

    def resolve_ref(self, frame: Frame, ref: str, raw: Raw, want: str | None) -> np.ndarray | None:
        """Neuron indices for 'name', 'group', 'group[3]', 'inst.port' or 'inst.sub.port'."""
        m = re.fullmatch(r"\s*([A-Za-z_][\w.]*)\s*(?:\[\s*(\d+)\s*(?::\s*(\d+)\s*)?\])?\s*", ref)
        if not m:
            self.errors.add(
                raw.loc,
                f"'{ref}' is not a neuron reference",
                "'neuron', 'group[i]' or 'instance.port'",
                frame.chain,
            )
            return None
        dotted, i0, i1 = m.group(1), m.group(2), m.group(3)
        parts = dotted.split(".")
        idx: np.ndarray | None = None
        if len(parts) == 1:
            if parts[0] in frame.neurons:
                start, count = frame.neurons[parts[0]]
                idx = np.arange(start, start + max(count, 1), dtype=np.int64)
            else:
                choices = list(frame.neurons) + [
                    f"{s}.{p}" for s, inf in frame.subs.items() for p in inf.ports
                ]
                hint = did_you_mean(parts[0], choices)
                if parts[0] in frame.subs:
                    ports = ", ".join(f"{parts[0]}.{p}" for p in frame.subs[parts[0]].ports) or "none"
                    msg = f"'{ref}' is an instance, not a neuron; connect to one of its ports ({ports})"
                else:
                    msg = f"unknown neuron '{ref}'{hint}"
                self.errors.add(
                    raw.loc, msg, "a neuron, group or instance.port defined in this body", frame.chain
                )
                return None
        else:
            info = frame.subs.get(parts[0])
            if info is None:
                self.errors.add(
                    raw.loc,
                    f"unknown instance '{parts[0]}' in '{ref}'{did_you_mean(parts[0], frame.subs)}",
                    "an instance defined in this body",
                    frame.chain,
                )
                return None
            for depth, part in enumerate(parts[1:], start=1):
                last = depth == len(parts) - 1
                if last:
                    if part not in info.ports:
                        ports = ", ".join(info.ports) or "none"
                        self.errors.add(
                            raw.loc,
                            f"instance '{info.path}' (template '{info.template}') has no port "
                            f"'{part}'{did_you_mean(part, info.ports)}",
                            f"one of its ports: {ports}",
                            frame.chain,
                        )
                        return None
                    pdir, lst = info.ports[part]
                    if want and pdir not in (want, "inout"):
                        self.errors.add(
                            raw.loc,
                            f"port '{ref}' is an {pdir}put port, used as an {want}put",
                            f"an '{want}' or 'inout' port",
                            frame.chain,
                        )
                        return None
                    idx = np.asarray(lst, dtype=np.int64)
                else:
                    child = self.instances.get(f"{info.path}.{part}")
                    if child is None:
                        self.errors.add(
                            raw.loc,
                            f"instance '{info.path}' has no sub-instance '{part}'",
                            "instance.sub.port",
                            frame.chain,
                        )
                        return None
                    info = child
        assert idx is not None
        if i0 is not None:
            a = int(i0)
            b = int(i1) if i1 is not None else a + 1
            if not (0 <= a < b <= len(idx)):
                self.errors.add(
                    raw.loc,
                    f"index [{i0}{':' + i1 if i1 else ''}] is out of range for '{dotted}' "
                    f"({len(idx)} neurons)",
                    f"indices 0..{len(idx) - 1}",
                    frame.chain,
                )
                return None
            idx = idx[a:b]
        return idx
