"""A seeded mutation fuzzer over the shipped and test URDFs and scenarios (issue 13, item 8):
whatever a user feeds closedchain, the answer is a success or a clean error naming where —
never a crash, a signal, a hang or a non-finite number (the cases: ``fuzz_cases.py``).

The API cases run in a worker process (in-process calls, fast) so that a crash cannot take
pytest down: the worker announces each case before it runs it, and when it dies or stops
answering the case is reported and a new worker resumes after it. A few hundred cases also go
through the ``closedchain`` binary (``info`` / ``check``), each with a timeout.

Two classes that once crashed or hung (issue 13 item 1: XML nested 20,000 deep overflowed the
stack; a chain of 20,000 fixed joints took tens of seconds) run one by one in a subprocess with a
timeout, so that a regression fails the test instead of killing pytest.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Dict, List, Tuple

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import fuzz_cases  # noqa: E402

REPO_ROOT = Path(__file__).resolve().parents[2]
WORKER = Path(fuzz_cases.__file__)
#: API cases: URDFs, scenarios (≈ 20 s on a 2-core machine).
API_URDF, API_SCENARIO = 3000, 1000
#: CLI cases, a process each (≈ 10 s).
CLI_URDF, CLI_SCENARIO = 500, 250
#: No single API case may take longer than this (a hang), s.
CASE_TIMEOUT = 20.0


def cli_binary():
    for build in ("release", "debug"):
        exe = REPO_ROOT / "target" / build / ("closedchain.exe" if os.name == "nt" else "closedchain")
        if exe.exists():
            return exe
    return None


def _run_api(nu: int, ns: int, workdir: Path) -> Tuple[Dict[int, Tuple[str, str]], float]:
    """Every API case's `(outcome, detail)`; a new worker resumes after a crash or a hang."""
    total = nu + ns
    results: Dict[int, Tuple[str, str]] = {}
    t0 = time.monotonic()
    start = 0
    while start < total:
        out_path, err_path = workdir / f"worker_{start}.jsonl", workdir / f"worker_{start}.err"
        with open(out_path, "w") as out, open(err_path, "w") as err:
            p = subprocess.Popen(
                [sys.executable, str(WORKER), "api", str(start), str(total), str(nu), str(ns)],
                stdout=out, stderr=err,
            )  # fmt: skip
            current, since, seen, hung = None, time.monotonic(), 0, False
            while True:
                done = p.poll() is not None
                lines = out_path.read_text().split("\n")[:-1]
                for line in lines[seen:]:
                    row = json.loads(line)
                    if "start" in row:
                        current, since = row["start"], time.monotonic()
                    else:
                        results[row["i"]] = (row["outcome"], row["detail"])
                        current = None
                seen = len(lines)
                if done:
                    break
                if current is not None and time.monotonic() - since > CASE_TIMEOUT:
                    p.kill()
                    p.wait()
                    hung = True
                    break
                time.sleep(0.05)
        if current is None:
            if p.returncode != 0:
                tail = err_path.read_text()[-2000:]
                pytest.fail(f"the fuzz worker failed outside a case (exit {p.returncode}): {tail}")
            break
        why = f"no answer within {CASE_TIMEOUT:g} s (a hang)" if hung else f"the process died (exit {p.returncode})"
        results[current] = ("bad", f"{why}: {err_path.read_text()[-500:]}")
        start = current + 1
    return results, time.monotonic() - t0


def _report(cases, results, outcome: str) -> str:
    bad = [(i, results[i][1]) for i in sorted(results) if results[i][0] == outcome]
    lines = [f"{len(bad)} {outcome} outcomes:"]
    for i, why in bad[:25]:
        lines.append(f"  case {i} {cases[i].name}: {why}")
    return "\n".join(lines)


@pytest.fixture(scope="module")
def api_fuzz(tmp_path_factory):
    cases = fuzz_cases.make_cases(API_URDF, API_SCENARIO)
    results, seconds = _run_api(API_URDF, API_SCENARIO, tmp_path_factory.mktemp("fuzz"))
    outcomes = Counter(o for o, _ in results.values())
    print(f"\nfuzz (API): {len(results)} cases in {seconds:.1f} s: {dict(outcomes)}")
    return cases, results, outcomes


@pytest.fixture(scope="module")
def cli_fuzz():
    exe = cli_binary()
    if exe is None:
        pytest.skip("the closedchain binary is not built (cargo build -p cc-cli)")
    cases = fuzz_cases.make_cases(CLI_URDF, CLI_SCENARIO, seed=fuzz_cases.SEED + 1)
    t0 = time.monotonic()
    results = {i: fuzz_cases.check_cli(c, exe, timeout=30.0) for i, c in enumerate(cases)}
    outcomes = Counter(o for o, _ in results.values())
    print(f"\nfuzz (CLI): {len(results)} cases in {time.monotonic() - t0:.1f} s: {dict(outcomes)}")
    return cases, results, outcomes


def test_fuzzed_inputs_through_the_python_api_fail_cleanly_or_succeed(api_fuzz):
    cases, results, outcomes = api_fuzz
    assert len(results) == len(cases)
    # The mutations reach both ends: some inputs still load, most are refused.
    assert outcomes["ok"] > 0 and outcomes["error"] > 0, outcomes
    assert outcomes["bad"] == 0, _report(cases, results, "bad")


def test_fuzzed_inputs_through_the_command_line_exit_0_or_1_with_a_message(cli_fuzz):
    cases, results, outcomes = cli_fuzz
    assert outcomes["ok"] > 0 and outcomes["error"] > 0, outcomes
    assert outcomes["bad"] == 0, _report(cases, results, "bad")


def test_fuzzed_urdf_numbers_never_give_non_finite_outputs(api_fuzz, cli_fuzz):
    for cases, results, outcomes in (api_fuzz, cli_fuzz):
        assert outcomes["nonfinite"] == 0, _report(cases, results, "nonfinite")


def test_the_fuzzer_is_deterministic():
    a = fuzz_cases.make_cases(50, 20)
    b = fuzz_cases.make_cases(50, 20)
    assert [(c.name, c.text) for c in a] == [(c.name, c.text) for c in b]
    assert len({c.text for c in a}) > 40, "the mutations are not varied"


def test_the_checker_tells_bad_outcomes_from_clean_errors():
    """The harness itself: a crash, a non-finite output and a message without a place are
    each reported as bad (so a green run means something)."""

    class Boom(RuntimeError):
        pass

    import closedchain as cc

    assert fuzz_cases._clean_error(Boom("x"), "")[0] == "bad"
    assert fuzz_cases._clean_error(cc.ModelError(""), "")[0] == "bad"
    assert fuzz_cases._clean_error(cc.ModelError("<string>: link 'a': bad"), "<string>")[0] == "error"
    assert fuzz_cases._clean_error(cc.ModelError("custom: bad"), "<string>")[0] == "bad"
    assert not fuzz_cases._all_finite([1.0, float("nan")])
    assert fuzz_cases._NONFINITE_PRINTED.search("total mass inf kg")
    assert not fuzz_cases._NONFINITE_PRINTED.search("info: influence 1.0")

    import tempfile

    def fake(tmp: Path, body: str) -> Path:
        """A stand-in for the binary: a shell script (`$3` is the case's file)."""
        script = tmp / f"fake_{abs(hash(body))}.sh"
        script.write_text(f"#!/bin/sh\n{body}\n")
        script.chmod(0o755)
        return script

    case = fuzz_cases.Case("scenario", "x", "name = 'x'")
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        outcome = lambda body, timeout=5.0: fuzz_cases.check_cli(case, fake(tmp, body), timeout)[0]  # noqa: E731
        assert outcome("echo 'total mass nan kg'") == "bad", "a non-finite number printed"
        assert outcome("echo \"scenario 'inf' ok\"") == "ok", "a name is not a number"
        assert outcome('echo "closedchain: error: $2: bad key" >&2; exit 1') == "error"
        assert outcome("echo oops >&2; exit 1") == "bad", "exit 1 without a message naming the file"
        assert outcome("exit 3") == "bad"
        assert outcome("kill -SEGV $$") == "bad", "a signal"
        assert outcome("sleep 5", timeout=0.5) == "bad", "a hang"


_KNOWN = fuzz_cases.known_cases()


@pytest.mark.parametrize("case", _KNOWN, ids=[c.name for c in _KNOWN])
def test_deep_nesting_and_long_chains_are_answered_in_time(case, tmp_path):
    # In a subprocess: a stack overflow must not kill pytest.
    code = (
        "import sys, json; sys.path.insert(0, %r); import fuzz_cases as f; "
        "c = [c for c in f.known_cases() if c.name == %r][0]; print(json.dumps(f.check_api(c)))"
    ) % (str(WORKER.parent), case.name)
    try:
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=5)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{case.name}: no answer within 5 s")
    assert p.returncode == 0, f"{case.name}: exit {p.returncode}: {p.stderr[-500:]}"
    outcome, detail = json.loads(p.stdout.strip().splitlines()[-1])
    assert outcome in ("ok", "error"), f"{case.name}: {detail}"
    exe = cli_binary()
    if exe is not None:
        outcome, detail = fuzz_cases.check_cli(case, exe, timeout=5.0)
        assert outcome in ("ok", "error"), f"{case.name} (CLI): {detail}"


def _cases_by_mutation(cases: List) -> Counter:
    return Counter(c.name.split(":")[-1].split("#")[0] for c in cases)


def test_every_mutation_class_is_exercised():
    counts = _cases_by_mutation(fuzz_cases.make_cases(API_URDF, API_SCENARIO))
    names = {n for n, _ in fuzz_cases.URDF_MUTATIONS} | {n for n, _ in fuzz_cases.SCENARIO_MUTATIONS}
    missing = names - set(counts)
    assert not missing, f"never generated: {missing}"
