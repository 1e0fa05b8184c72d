"""``sns graph`` without Graphviz (issue 10, point 5): the instance nesting is kept (a box per
instance inside its parent's box), weights are written on the edges, the key is not clipped."""

from __future__ import annotations

import textwrap

import pytest

from sns_compiler import drawing
from sns_compiler.cli import main
from sns_compiler.elaborate import elaborate

NESTED = textwrap.dedent("""\
    version: 1
    neuron_types:
      nrn: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: "20 mV"}
    templates:
      gain:
        synapse_types:
          transmit: {dE: "220 mV", g_max: "0.3 uS"}
        neurons:
          input: {type: nrn}
          output: {type: nrn}
        synapses:
          - {from: input, to: output, type: transmit}
        ports:
          in: {dir: in, neuron: input}
          out: {dir: out, neuron: output}
      pair:
        instances:
          first: {template: gain}
          second: {template: gain}
        neurons:
          hub: {type: nrn}
        synapse_types:
          add: {dE: "220 mV", g_max: "0.1 uS"}
        synapses:
          - {from: first.out, to: second.in, type: add}
          - {from: second.out, to: hub, type: add}
        ports:
          out: {dir: out, neuron: hub}
    instances:
      c: {template: pair}
    neurons:
      solo: {type: nrn}
    synapse_types:
      add: {dE: "220 mV", g_max: "0.1 uS"}
    synapses:
      - {from: c.out, to: solo, type: add}
    """)


@pytest.fixture
def nested(tmp_path):
    p = tmp_path / "nested.yaml"
    p.write_text(NESTED)
    return p


def _inside(inner, outer) -> bool:
    _, x, y, w, h = inner
    _, X, Y, W, H = outer
    return X < x and x + w < X + W and Y > y and y - h > Y - H  # y is a box's top edge (y up)


def test_layout_keeps_the_nesting(nested):
    g = elaborate(nested)
    root = drawing._tree(g, "authoring")
    drawing._layout(root, g, True, wrap=18.0)
    boxes = {b[0]: b for b in root.boxes}
    assert set(boxes) == {"c", "c.first", "c.second"}
    assert _inside(boxes["c.first"], boxes["c"]) and _inside(boxes["c.second"], boxes["c"])
    pos = {g.names[m]: xy for m, xy in root.rel.items()}
    _, X, Y, W, H = boxes["c"]
    x, y = pos["c.hub"]
    assert X < x < X + W and Y - H < y < Y  # c's own neuron is in c's box
    x, y = pos["solo"]
    assert not (X < x < X + W and Y - H < y < Y)  # 'solo' is outside it
    # along the signal flow: first, second, hub, then solo
    assert pos["c.first.output"][0] < pos["c.second.input"][0] < pos["c.hub"][0] < pos["solo"][0]


def test_graph_without_graphviz(nested, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(drawing.shutil, "which", lambda name: None)
    texts: list[str] = []
    import matplotlib.axes

    orig = matplotlib.axes.Axes.text
    monkeypatch.setattr(matplotlib.axes.Axes, "text",
                        lambda self, x, y, s, *a, **k: texts.append(s) or orig(self, x, y, s, *a, **k))
    out = tmp_path / "g.png"
    assert main(["graph", str(nested), "--out", str(out)]) == 0
    assert "(authoring view, matplotlib)" in capsys.readouterr().out and out.stat().st_size > 5000
    assert {"c : pair", "first : gain", "second : gain"} <= set(texts)  # box titles
    assert texts.count("0.3") == 2 and texts.count("0.1") == 3  # every synapse's g_max (µS)
    assert {"input", "output", "hub", "solo"} <= set(texts)  # labels relative to their box


def test_parallel_instances_are_stacked_not_crossed():
    """Two instances feeding one neuron (networks/examples/two_channels.yaml): side by side the
    edge from the first would cross the second's box; stacked in one column, both boxes are
    left of the sum and neither lies between the other and it."""
    from pathlib import Path

    g = elaborate(Path(__file__).resolve().parents[1] / "networks" / "examples" / "two_channels.yaml")
    root = drawing._tree(g, "authoring")
    drawing._layout(root, g, True, wrap=18.0)
    boxes = {b[0]: b for b in root.boxes}
    _, xa, ya, wa, ha = boxes["a"]
    _, xb, yb, wb, hb = boxes["b"]
    assert xa == xb and (ya - ha >= yb or yb - hb >= ya)  # one column, not overlapping
    x_sum, _ = {g.names[m]: xy for m, xy in root.rel.items()}["sum"]
    assert x_sum > max(xa + wa, xb + wb)
