"""SNSError survives pickling (sns_compiler.errors): an error raised in a worker process (sweeps,
tuning, test fixtures in a process pool) reaches the parent with its diagnostics intact."""

from __future__ import annotations

import pickle

from sns_compiler.errors import Loc, SNSError


def test_pickled_error_keeps_its_diagnostics():
    e = SNSError.at(Loc("net.yaml", 3, 5), "unknown key 'x'", "one of a, b", "in template t")
    f = pickle.loads(pickle.dumps(e))
    assert type(f) is SNSError
    assert f.diagnostics == e.diagnostics
    assert str(f) == str(e) == "net.yaml:3:5: unknown key 'x'; expected one of a, b\n    in template t"


def test_pickled_error_of_two_diagnostics():
    e = SNSError([SNSError.at(Loc("a.yaml", 1, 1), "first").diagnostics[0],
                  SNSError.at(None, "second", "something").diagnostics[0]])
    f = pickle.loads(pickle.dumps(e))
    assert len(f.diagnostics) == 2 and str(f) == str(e)
