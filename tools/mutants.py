"""A mutation check of our own: make one small deliberate bug at a time, run the tests that cover the
file, and count how many bugs the tests notice (issue 15).

    python tools/mutants.py                          # every target file, the default sample sizes
    python tools/mutants.py --files units.py --max 20 --seed 1
    python tools/mutants.py --list                   # print the mutants without running anything
    python tools/mutants.py --rerun                  # re-test the recorded survivors (after new tests)

The mutator works on the abstract syntax tree (``ast``) of one file and replaces one node's source
span at a time, so comments and layout elsewhere stay as they are:

* ``cmp``   a comparison operator swapped (``<`` ↔ ``<=``, ``>`` ↔ ``>=``, ``==`` ↔ ``!=``, ``is`` ↔
            ``is not``, ``in`` ↔ ``not in``);
* ``arith`` an arithmetic operator swapped (``+`` ↔ ``-``, ``*`` ↔ ``/``, ``//`` → ``/``, ``**`` → ``*``);
* ``const`` a number changed: an integer off by one (n → n + 1), a float ×10 (0.0 → 1.0);
* ``bool``  ``and`` ↔ ``or``, ``not x`` → ``x``, a unary minus dropped;
* ``raise`` a ``raise`` statement replaced by ``pass``;
* ``check`` the condition of an ``if`` whose body raises or records an error replaced by ``False``.

Docstrings, strings, f-strings, annotations and ``__all__`` are never mutated. Each mutant is written
into a private copy of the repository's committed tree (``git archive HEAD``), never into the
working tree, and the mapped test files are run there with ``pytest -x -m "not slow"`` under
``nice``, one process at a time, with a timeout of 3× the file's clean run plus a margin (plus time
for numba to recompile when the file holds jitted functions: those mutants run with a private
``NUMBA_CACHE_DIR`` so that the clean tree's cache stays valid). Outcomes: *killed* (a test failed,
or collection failed), *timeout* (counted as killed: the suite noticed something), *survived* (every
test passed). Results go to ``tools/mutants_results.json`` and a summary to ``tools/mutants_report.md``.

No third-party mutation tool is needed: the standard library and the project's pytest suffice.
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: the fast tests of the elaborator package (every module of it)
ELABORATE_TESTS: list[str] = [
    "tests/test_bad_inputs.py",
    "tests/test_compile.py",
    "tests/lib",
    "tests/test_cli.py",
    "tests/test_hardening_limits.py",
    "tests/test_fuzz_structural.py",
]

#: source file (relative to sns_compiler/) -> the fast test files that cover it
TARGETS: dict[str, list[str]] = {
    "kernel.py": [
        "tests/test_kernel_gates.py",
        "tests/test_kernel_baseline.py",
        "tests/test_kernel_analytic.py",
        "tests/test_reference_crosscheck.py",
        "tests/test_compile.py",
        "tests/lib/test_lib_addition.py",
    ],
    "compiler.py": [
        "tests/test_compile.py",
        "tests/test_hardening_snsc.py",
        "tests/test_kernel_analytic.py",
        "tests/test_reference_crosscheck.py",
        "tests/test_cli.py",
        "tests/lib/test_lib_transmission.py",
    ],
    "elaborate/core.py": ELABORATE_TESTS,
    "elaborate/builders.py": ELABORATE_TESTS,
    "elaborate/quantities.py": ELABORATE_TESTS,
    "elaborate/synapses.py": ELABORATE_TESTS,
    "elaborate/references.py": ELABORATE_TESTS,
    "elaborate/scope.py": ELABORATE_TESTS,
    "units.py": ["tests/test_units.py", "tests/test_bad_inputs.py", "tests/test_expr.py"],
    "stimuli.py": ["tests/test_cli.py", "tests/test_bad_inputs.py", "tests/test_compile.py"],
    "rules.py": ["tests/test_rules.py", "tests/lib"],
    "body/muscles.py": ["tests/body/test_muscles.py", "tests/body/test_muscle_geometry.py"],
    "design/metrics.py": ["tests/design/test_design.py"],
}

#: default number of mutants sampled per file (seeded); files with fewer candidates run them all
DEFAULT_SAMPLE: dict[str, int] = {
    "kernel.py": 30,
    "compiler.py": 47,
    "elaborate/core.py": 15,
    "elaborate/builders.py": 15,
    "elaborate/quantities.py": 10,
    "elaborate/synapses.py": 10,
    "elaborate/references.py": 5,
    "elaborate/scope.py": 5,
    "units.py": 40,
    "stimuli.py": 40,
    "rules.py": 40,
    "body/muscles.py": 30,
    "design/metrics.py": 30,
}

#: Survivors judged equivalent (or unreachable), keyed by file:line|kind|after as recorded in the results
#: JSON (the line of the first run), with the reason. Keys naming elaborate.py are of the run before
#: the elaborator became a package (tools/mutants_report.md); they match no mutant of today's files.
NOTES: dict[str, str] = {
    "kernel.py:185|const|7": "equivalent: one more scratch row in work_array; the kernel uses rows 0-5 only",
    "compiler.py:352|const|1": "equivalent: the class array of a network without synapses is only read "
    "through an empty index (cls[by_post] with S = 0)",
    "elaborate.py:216|raise|pass": "unreachable from files: the models turn a YAML boolean into 1.0 before "
    "elaboration ('C: true' is reported as 'the number 1.0 has no unit'; 'K_m: true' is accepted as 1)",
    "elaborate.py:569|check|False": "unreachable: run() counts the network's neurons exactly (_body_size: "
    "counts are integers, template sizes memoised) and refuses an oversized network before any is built",
    "elaborate.py:1273|const|1": "equivalent: the NaP columns of the rule context are filled for neurons "
    "without NaP only to make a rectangular array; _g_max pops them before any rule sees them",
    "units.py:395|cmp|(abs(d - round(d)) >= 1e-09)": "equivalent in practice: differs only when a "
    "dimension times the exponent is off an integer by exactly 1e-9",
    "stimuli.py:83|cmp|(rel > 0)": "equivalent: at rel = 0 both branches give 0 (mod(0, period) = 0)",
    "design/metrics.py:63|const|1e-11": "equivalent in practice: the window's rounding tolerance; differs "
    "only for samples within 1e-11 s of a window edge",
    "design/metrics.py:63|cmp|(t <= t0 + window - 1e-12)": "equivalent in practice: differs only for a "
    "sample exactly 1e-12 s before the window's end",
    "elaborate.py:336|cmp|(raw.value is spec.default)": "equivalent: both branches of that elif set "
    "want = None",
}

#: files with numba-jitted functions (their mutants recompile)
JITTED = {"kernel.py", "body/muscles.py"}

CMP_SWAP = {
    ast.Lt: ast.LtE,
    ast.LtE: ast.Lt,
    ast.Gt: ast.GtE,
    ast.GtE: ast.Gt,
    ast.Eq: ast.NotEq,
    ast.NotEq: ast.Eq,
    ast.Is: ast.IsNot,
    ast.IsNot: ast.Is,
    ast.In: ast.NotIn,
    ast.NotIn: ast.In,
}
ARITH_SWAP = {
    ast.Add: ast.Sub,
    ast.Sub: ast.Add,
    ast.Mult: ast.Div,
    ast.Div: ast.Mult,
    ast.FloorDiv: ast.Div,
    ast.Pow: ast.Mult,
}


@dataclass
class Mutant:
    file: str  # relative to sns_compiler/
    line: int
    col: int
    end_line: int
    end_col: int
    kind: str
    before: str
    after: str

    @property
    def key(self) -> str:
        return f"{self.file}:{self.line}:{self.col}:{self.kind}:{self.after}"


@dataclass
class Result:
    mutant: Mutant
    outcome: str  # killed | survived | timeout
    seconds: float
    detail: str = ""


# --------------------------------------------------------------------------------------- mutator
def _parents(tree: ast.AST) -> dict[ast.AST, ast.AST]:
    out: dict[ast.AST, ast.AST] = {}
    for node in ast.walk(tree):
        for child in ast.iter_child_nodes(node):
            out[child] = node
    return out


def _excluded(node: ast.AST, parents: dict[ast.AST, ast.AST]) -> bool:
    """Inside an f-string, an annotation, a docstring or ``__all__``: never mutated."""
    cur: ast.AST | None = node
    while cur is not None:
        par = parents.get(cur)
        if isinstance(cur, ast.JoinedStr):
            return True
        if isinstance(par, ast.arg) and cur is par.annotation:
            return True
        if isinstance(par, (ast.FunctionDef, ast.AsyncFunctionDef)) and cur is par.returns:
            return True
        if isinstance(par, ast.AnnAssign) and cur is par.annotation:
            return True
        if isinstance(par, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "__all__" for t in par.targets
        ):
            return True
        cur = par
    return False


def _records_error(body: list[ast.stmt]) -> bool:
    for stmt in body:
        for node in ast.walk(stmt):
            if isinstance(node, ast.Raise):
                return True
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == "add"
                and isinstance(node.func.value, ast.Attribute)
                and node.func.value.attr == "errors"
            ):
                return True
    return False


def _span(node: ast.AST) -> tuple[int, int, int, int]:
    return node.lineno, node.col_offset, node.end_lineno, node.end_col_offset  # type: ignore[attr-defined]


def mutants_of(rel: str, source: str) -> list[Mutant]:
    tree = ast.parse(source)
    parents = _parents(tree)
    lines = source.splitlines(keepends=True)

    def seg(node: ast.AST) -> str:
        return ast.get_source_segment(source, node) or ""

    out: list[Mutant] = []

    def add(node: ast.AST, kind: str, new: ast.AST | str, span: ast.AST | None = None) -> None:
        target = span or node
        before = seg(target)
        after = new if isinstance(new, str) else f"({ast.unparse(new)})"
        if not before or before == after:
            return
        out.append(Mutant(rel, *_span(target), kind, before, after))

    for node in ast.walk(tree):
        if not hasattr(node, "lineno") or _excluded(node, parents):
            continue
        if isinstance(node, ast.Compare):
            for i, op in enumerate(node.ops):
                if type(op) in CMP_SWAP:
                    m = ast.Compare(
                        left=node.left,
                        ops=[CMP_SWAP[type(o)]() if j == i else o for j, o in enumerate(node.ops)],
                        comparators=node.comparators,
                    )
                    add(node, "cmp", m)
        elif isinstance(node, ast.BinOp) and type(node.op) in ARITH_SWAP:
            if isinstance(node.left, ast.Constant) and isinstance(node.left.value, str):
                continue  # string concatenation or %-formatting
            add(node, "arith", ast.BinOp(left=node.left, op=ARITH_SWAP[type(node.op)](), right=node.right))
        elif isinstance(node, ast.AugAssign) and type(node.op) in ARITH_SWAP:
            m = ast.AugAssign(target=node.target, op=ARITH_SWAP[type(node.op)](), value=node.value)
            add(node, "arith", ast.unparse(m))
        elif isinstance(node, ast.Constant) and type(node.value) in (int, float):
            v = node.value
            new = v + 1 if isinstance(v, int) else (v * 10 if v != 0 else 1.0)
            par = parents.get(node)
            if isinstance(par, ast.UnaryOp) and isinstance(par.op, ast.USub):
                add(par, "const", repr(-new), span=par)
            else:
                add(node, "const", repr(new))
        elif isinstance(node, ast.BoolOp):
            other = ast.Or() if isinstance(node.op, ast.And) else ast.And()
            add(node, "bool", ast.BoolOp(op=other, values=node.values))
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
            add(node, "bool", f"({seg(node.operand)})")
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            if not isinstance(node.operand, ast.Constant):
                add(node, "bool", f"({seg(node.operand)})")
        elif isinstance(node, ast.Raise):
            add(node, "raise", "pass")
        elif isinstance(node, ast.If) and _records_error(node.body):
            add(node, "check", "False", span=node.test)
    # a mutant must still parse (a span replaced inside a larger construct can rarely break it)
    good = []
    for m in out:
        try:
            ast.parse(apply(source, m, lines))
        except SyntaxError:
            continue
        good.append(m)
    good.sort(key=lambda m: (m.line, m.col, m.kind, m.after))
    return good


def apply(source: str, m: Mutant, lines: list[str] | None = None) -> str:
    lines = lines if lines is not None else source.splitlines(keepends=True)
    starts = [0]
    for ln in lines:
        starts.append(starts[-1] + len(ln))

    # ast offsets are in UTF-8 bytes; convert on the affected lines
    def off(line: int, col: int) -> int:
        text = lines[line - 1]
        return starts[line - 1] + len(text.encode("utf-8")[:col].decode("utf-8", errors="ignore"))

    a, b = off(m.line, m.col), off(m.end_line, m.end_col)
    return source[:a] + m.after + source[b:]


# ---------------------------------------------------------------------------------------- runner
def make_tree(dest: Path) -> None:
    """The committed tree (``git archive HEAD``) in ``dest``: the working tree is never touched."""
    dest.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", "HEAD"], check=True, capture_output=True)
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive.stdout, check=True)


def pytest_cmd(tests: list[str], deselect: list[str]) -> list[str]:
    cmd = ["nice", "-n", "15", sys.executable, "-m", "pytest", "-x", "-q", "-m", "not slow"]
    cmd += ["-p", "no:cacheprovider", "--no-header", "-o", "addopts="]
    for d in deselect:
        cmd += ["--deselect", d]
    return cmd + tests


def run_tests(tree: Path, tests: list[str], deselect: list[str], timeout: float, env_extra: dict[str, str]):
    env = dict(os.environ, PYTHONPATH=str(tree), MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
    env.update(env_extra)
    t0 = time.monotonic()
    try:
        p = subprocess.run(
            pytest_cmd(tests, deselect), cwd=tree, env=env, capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        return "timeout", time.monotonic() - t0, ""
    dt = time.monotonic() - t0
    tail = (p.stdout.strip().splitlines() or [""])[-1]
    if p.returncode == 0:
        return "survived", dt, tail
    failed = next((ln for ln in p.stdout.splitlines() if ln.startswith(("FAILED", "ERROR"))), tail)
    return "killed", dt, failed[:200]


def baseline(tree: Path, tests: list[str]) -> tuple[float, list[str]]:
    """Clean run time of the file's tests, and the tests that already fail (deselected later)."""
    env = dict(os.environ, PYTHONPATH=str(tree), MPLBACKEND="Agg")
    cmd = [c for c in pytest_cmd(tests, []) if c != "-x"] + ["-rf"]
    t0 = time.monotonic()
    p = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True)
    dt = time.monotonic() - t0
    bad = [ln.split()[1] for ln in p.stdout.splitlines() if ln.startswith("FAILED ")]
    if p.returncode not in (0, 1):
        raise SystemExit(f"clean run of {tests} failed to run:\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
    return dt, bad


def check_imports_from(tree: Path) -> None:
    env = dict(os.environ, PYTHONPATH=str(tree))
    got = subprocess.run(
        [sys.executable, "-c", "import sns_compiler; print(sns_compiler.__file__)"],
        env=env,
        cwd=tree,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    if not got.startswith(str(tree)):
        raise SystemExit(f"the copy does not shadow the installed package: imported {got}")


def sample(muts: list[Mutant], n: int, seed: int, rel: str) -> list[Mutant]:
    if n <= 0 or n >= len(muts):
        return list(muts)
    salt = int(hashlib.sha256(rel.encode()).hexdigest()[:8], 16)
    rng = random.Random(seed * 1_000_003 + salt)
    return sorted(rng.sample(muts, n), key=lambda m: (m.line, m.col, m.kind, m.after))


def _head() -> str:
    return subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True
    ).stdout.strip()


def _relocate(m: Mutant, muts: list[Mutant], old_src: str, new_src: str) -> Mutant | None:
    """The same mutation in a (possibly edited) newer version of the file: same kind, same text
    before and after, on a line that reads as the original line did, nearest to its old place;
    None when the code it mutated is gone (a short token such as '2' must not move to another
    line that happens to hold one)."""
    old_lines, new_lines = old_src.splitlines(), new_src.splitlines()
    text = old_lines[m.line - 1].strip() if m.line <= len(old_lines) else None
    same = [
        x
        for x in muts
        if (x.kind, x.before, x.after, x.col) == (m.kind, m.before, m.after, m.col)
        and new_lines[x.line - 1].strip() == text
    ]
    return min(same, key=lambda x: abs(x.line - m.line)) if same else None


def _source_at(commit: str, rel: str) -> str:
    return subprocess.run(
        ["git", "-C", str(ROOT), "show", f"{commit}:sns_compiler/{rel}"], capture_output=True, text=True
    ).stdout


def _load(path: Path) -> dict:
    if path.is_file():
        return json.loads(path.read_text(encoding="utf-8"))
    return {"seed": None, "files": {}, "results": []}


def run(args: argparse.Namespace) -> int:
    files = args.files or list(TARGETS)
    out_json = Path(args.json)
    data = {"seed": None, "files": {}, "results": []} if args.fresh else _load(out_json)
    if args.rerun:
        pending = {
            f: [r for r in data["results"] if r["mutant"]["file"] == f and r["outcome"] == "survived"]
            for f in files
        }
        files = [f for f in files if pending[f]]
    else:
        data["seed"] = args.seed
        data["results"] = [r for r in data["results"] if r["mutant"]["file"] not in files]
    work = Path(args.workdir or tempfile.mkdtemp(prefix="sns-mutants-"))
    tree = work / "tree"
    if tree.exists():
        shutil.rmtree(tree)
    make_tree(tree)
    check_imports_from(tree)
    head = _head()
    deadline = time.time() + args.budget if args.budget else None
    for rel in files:
        src_path = tree / "sns_compiler" / rel
        original = src_path.read_text(encoding="utf-8")
        stat = src_path.stat()
        all_muts = mutants_of(rel, original)
        if args.rerun:
            chosen = []
            old_src = _source_at(data["files"][rel]["commit"], rel)
            for r in pending[rel]:
                m = _relocate(Mutant(**r["mutant"]), all_muts, old_src, original)
                if m is None:
                    r["rerun"] = {"outcome": "gone", "detail": "the mutated code changed", "commit": head}
                else:
                    chosen.append((m, r))
        elif args.lines:
            chosen = [(m, None) for m in all_muts if m.line in args.lines]
        else:
            n = args.max if args.max is not None else DEFAULT_SAMPLE.get(rel, 30)
            chosen = [(m, None) for m in sample(all_muts, n, args.seed, rel)]
        tests = [t for t in TARGETS[rel] if (tree / t).exists()]
        base_t, bad = baseline(tree, tests)
        jit = rel in JITTED
        timeout = 3 * base_t + 30 + (90 if jit else 0)
        info = {
            "candidates": len(all_muts),
            "sampled": len(chosen),
            "tests": tests,
            "baseline_s": round(base_t, 1),
            "deselected": bad,
            "commit": head,
        }
        if args.rerun:
            data["files"].setdefault(rel, info)["rerun_commit"] = head
            data["files"][rel]["rerun_tests"] = tests
        else:
            data["files"][rel] = info
        print(
            f"{rel}: {len(all_muts)} candidates, {len(chosen)} to run; clean run {base_t:.1f} s"
            + (f"; deselected {', '.join(bad)}" if bad else ""),
            flush=True,
        )
        for i, (m, prev) in enumerate(chosen, 1):
            if deadline and time.time() > deadline:
                print("  budget exhausted", flush=True)
                data["files"][rel]["stopped_at"] = i - 1
                break
            env_extra = {"NUMBA_CACHE_DIR": str(work / f"numba-{i}")} if jit else {}
            try:
                src_path.write_text(apply(original, m), encoding="utf-8")
                outcome, dt, detail = run_tests(tree, tests, bad, timeout, env_extra)
            finally:
                src_path.write_text(original, encoding="utf-8")
                os.utime(src_path, ns=(stat.st_atime_ns, stat.st_mtime_ns))  # keep numba's cache valid
                shutil.rmtree(work / f"numba-{i}", ignore_errors=True)
            if prev is not None:
                prev["rerun"] = {"outcome": outcome, "detail": detail, "commit": head, "line": m.line}
            else:
                data["results"].append(
                    dict(asdict(Result(m, outcome, round(dt, 1), detail)), mutant=asdict(m))
                )
            print(
                f"  [{i}/{len(chosen)}] {outcome:<8} {dt:5.1f}s {rel}:{m.line} {m.kind} "
                f"{m.before[:40]!r} -> {m.after[:40]!r}",
                flush=True,
            )
            if i % 5 == 0:
                write_outputs(args, data)
        write_outputs(args, data)
    write_outputs(args, data)
    if not args.keep:
        shutil.rmtree(work, ignore_errors=True)
    return 0


def _note_key(m: dict) -> str:
    return f"{m['file']}:{m['line']}|{m['kind']}|{m['after']}"


def _fate(r: dict) -> tuple[str, str]:
    """('killed' | 'equivalent' | 'open' | 'gone', text) for a survivor of the first run."""
    rr = r.get("rerun")
    if rr and rr["outcome"] in ("killed", "timeout"):
        return "killed", f"killed on re-run at {rr['commit']} ({rr['detail'][:90]})"
    if rr and rr["outcome"] == "gone":
        return "gone", f"the mutated code changed by {rr['commit']}"
    note = NOTES.get(_note_key(r["mutant"]))
    if note:
        return "equivalent", note
    return "open", "no test kills it yet"


def write_outputs(args: argparse.Namespace, data: dict) -> None:
    Path(args.json).write_text(json.dumps(data, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    results = data["results"]
    lines = [
        "# Mutation check (tools/mutants.py)",
        "",
        f"Seed {data['seed']}. Each file's mutants are sampled at random (seeded) among its candidates and",
        "run against the file's fast tests (`pytest -x -m 'not slow'`) in a copy of the committed tree.",
        "Survivors were re-run (`--rerun`) after new tests were committed; the rest are equivalent",
        "mutants, with the reason, or listed as open. Regenerate with `python tools/mutants.py`.",
        "",
        "| file | commit | candidates | run | killed | timeout | survived | killed on re-run "
        "| equivalent | open or gone |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for rel in TARGETS:
        if rel not in data["files"]:
            continue
        m = data["files"][rel]
        rs = [r for r in results if r["mutant"]["file"] == rel]
        k = sum(r["outcome"] == "killed" for r in rs)
        t = sum(r["outcome"] == "timeout" for r in rs)
        surv = [r for r in rs if r["outcome"] == "survived"]
        fates = Counter(_fate(r)[0] for r in surv)
        lines.append(
            f"| {rel} | {m.get('commit', '')} | {m['candidates']} | {len(rs)} | {k} | {t} | {len(surv)} | "
            f"{fates['killed']} | {fates['equivalent']} | {fates['open'] + fates['gone']} |"
        )
    tot = len(results)
    ks = sum(r["outcome"] != "survived" for r in results)
    fates = Counter(_fate(r)[0] for r in results if r["outcome"] == "survived")
    lines += [
        "",
        f"Total: {tot} mutants run, {ks} killed or timed out, {tot - ks} survived; of the survivors "
        f"{fates['killed']} were killed by later tests, {fates['equivalent']} are equivalent, "
        f"{fates['open']} are open and {fates['gone']} gone (the code they mutated has changed since).",
        "",
        "Tests per file: " + "; ".join(f"{rel}: {', '.join(m['tests'])}" for rel, m in data["files"].items()),
        "",
        "## Survivors of the first run and their fate",
        "",
        "| file:line | kind | before | after | fate |",
        "|---|---|---|---|---|",
    ]
    for r in results:
        if r["outcome"] != "survived":
            continue
        m = r["mutant"]
        b = m["before"].replace("|", "\\|").replace("\n", " ")[:60]
        a = m["after"].replace("|", "\\|").replace("\n", " ")[:60]
        fate, text = _fate(r)
        shown = text if text.startswith(fate) else f"{fate}: {text}"
        lines.append(f"| {m['file']}:{m['line']} | {m['kind']} | `{b}` | `{a}` | {shown} |")
    Path(args.report).write_text("\n".join(lines) + "\n", encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--files", nargs="*", help="target files relative to sns_compiler/ (default: all)")
    p.add_argument("--max", type=int, help="mutants per file (default: DEFAULT_SAMPLE; 0 = all)")
    p.add_argument("--seed", type=int, default=15)
    p.add_argument("--budget", type=float, default=0, help="stop after this many seconds (0: no limit)")
    p.add_argument("--list", action="store_true", help="print the candidate mutants and exit")
    p.add_argument("--lines", type=int, nargs="*", help="only the mutants on these lines (of --files)")
    p.add_argument("--rerun", action="store_true", help="re-test the survivors recorded in --json")
    p.add_argument("--fresh", action="store_true", help="discard the results recorded in --json")
    p.add_argument("--report-only", action="store_true", help="rewrite the report from --json and exit")
    p.add_argument("--json", default=str(ROOT / "tools" / "mutants_results.json"))
    p.add_argument("--report", default=str(ROOT / "tools" / "mutants_report.md"))
    p.add_argument("--workdir", help="where the copy of the tree goes (default: a new temporary directory)")
    p.add_argument("--keep", action="store_true", help="keep the work directory")
    args = p.parse_args(argv)
    unknown = [f for f in args.files or [] if f not in TARGETS]
    if unknown:
        p.error(f"unknown target(s) {unknown}; known: {', '.join(TARGETS)}")
    if args.report_only:
        write_outputs(args, _load(Path(args.json)))
        return 0
    if args.list:
        for rel in args.files or TARGETS:
            src = (ROOT / "sns_compiler" / rel).read_text(encoding="utf-8")
            muts = mutants_of(rel, src)
            print(f"{rel}: {len(muts)} candidates")
            for m in sample(muts, args.max if args.max is not None else 0, args.seed, rel):
                print(f"  {m.line}:{m.col} {m.kind} {m.before[:50]!r} -> {m.after[:50]!r}")
        return 0
    return run(args)


if __name__ == "__main__":
    raise SystemExit(main())
