"""The mutation fuzzer's cases and their checks (issue 13, item 8), run by ``test_fuzz.py``.

Cases are made from the shipped and test inputs (``models/*.urdf``, ``tests/urdfs/*.urdf``,
``tests/urdfs/bad/*.urdf``, ``scenarios/*.toml``) by seeded mutations: delete an element or an
attribute (URDF) or a key line (TOML), swap a number for NaN / ±inf / huge / tiny / zero /
negative / garbage, cut the file at a random byte, nest deeply, duplicate a name, make a cycle
(a joint whose child is the root), point a scenario at a mutated URDF. The same seed gives the
same cases on every machine (the generator is ``random.Random(seed)`` over sorted file lists).

Each case is checked in this process through the Python API (``Arm.from_urdf_string`` then the
dynamics at q = 0; ``load_scenario_string`` then a 20 ms ``simulate``), or through the
``closedchain`` binary (``info`` / ``check``). The outcome is ``ok`` (success, every number
finite), ``error`` (a clean error: a closedchain exception or ValueError whose message names
where; exit 1 with ``closedchain: error: …``), ``nonfinite`` (a URDF of finite but extreme
numbers loads and gives NaN or inf: issue 13 item 5, asserted never to happen), or ``bad`` with
why (another exception type, an empty message, a non-finite number printed, a signal, a
timeout).

Run as a script (``python fuzz_cases.py api START STOP``), it checks the API cases
``START..STOP`` and prints one JSON line per case, ``{"start": i}`` before it (so that a parent
knows which case a crash or a hang happened in).
"""

from __future__ import annotations

import json
import math
import random
import re
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, List, Optional, Tuple

REPO_ROOT = Path(__file__).resolve().parents[2]
SEED = 13
SCENARIO_DIR = REPO_ROOT / "scenarios"

#: Replacements for a number: the non-finite, the huge, the tiny and the plainly wrong.
BAD_NUMBERS = [
    "nan", "NaN", "inf", "-inf", "1e308", "-1e308", "1e200", "1e-308",
    "0", "-1", "1e12", "", "abc", "1 2 3", "0x10", "--1",
]  # fmt: skip
TOML_BAD_NUMBERS = [
    "nan", "inf", "-inf", "1e308", "-1e308", "1e-300", "0", "-1",
    "1e12", "1e-12", "\"x\"", "[]", "true", "1000000000",
]  # fmt: skip

_NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?![\w.])")


@dataclass
class Case:
    """One fuzz case: a URDF (``tip`` set) or a scenario (``files``: URDFs it refers to)."""

    kind: str  # "urdf" or "scenario"
    name: str
    text: str
    tip: str = ""
    files: Optional[Dict[str, str]] = None
    #: A class that once crashed or hung (issue 13 item 1): run only in a subprocess.
    known: Optional[str] = None


def urdf_files() -> List[Path]:
    dirs = [REPO_ROOT / "models", REPO_ROOT / "tests" / "urdfs", REPO_ROOT / "tests" / "urdfs" / "bad"]
    return sorted(p for d in dirs for p in d.glob("*.urdf"))


def scenario_files() -> List[Path]:
    return sorted(SCENARIO_DIR.glob("*.toml"))


def deepest_leaf(text: str) -> str:
    """The tip to ask for: the leaf link farthest from the root (the first such in file order)."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return "tool0"
    parent = {}
    for j in root.iter("joint"):
        p, c = j.find("parent"), j.find("child")
        if p is not None and c is not None:
            parent[c.get("link")] = p.get("link")
    links = [link.get("name") for link in root.iter("link")]
    parents = set(parent.values())

    def depth(link: Optional[str]) -> int:
        d, seen = 0, set()
        while link in parent and link not in seen:
            seen.add(link)
            link, d = parent[link], d + 1
        return d

    leaves = [link for link in links if link not in parents and link]
    return max(leaves, key=depth) if leaves else (links[0] if links else "tool0")


# ---------------------------------------------------------------------------------------------
# URDF mutations (on the text: ElementTree would normalise what the parser must cope with).

_ELEMENT = re.compile(r"<(\w+)\b[^<>]*?(?:/>|>)", re.S)
_ATTRIBUTE = re.compile(r"\s(\w+)=\"[^\"]*\"")


def _elements(text: str) -> List[Tuple[int, int, str]]:
    """`(start, end, tag)` of every element: through its matching close tag, or `/>`."""
    out = []
    for m in _ELEMENT.finditer(text):
        tag = m.group(1)
        if tag == "robot":
            continue
        if m.group(0).endswith("/>"):
            out.append((m.start(), m.end(), tag))
            continue
        close = text.find(f"</{tag}>", m.end())
        if close >= 0:
            out.append((m.start(), close + len(tag) + 3, tag))
    return out


def delete_element(text: str, rng: random.Random) -> str:
    els = _elements(text)
    if not els:
        return text
    s, e, _ = rng.choice(els)
    return text[:s] + text[e:]


def delete_attribute(text: str, rng: random.Random) -> str:
    attrs = list(_ATTRIBUTE.finditer(text))
    if not attrs:
        return text
    m = rng.choice(attrs)
    return text[: m.start()] + text[m.end() :]


def swap_number(text: str, rng: random.Random, bad: List[str]) -> str:
    nums = list(_NUMBER.finditer(text))
    if not nums:
        return text
    m = rng.choice(nums)
    return text[: m.start()] + rng.choice(bad) + text[m.end() :]


def cut(text: str, rng: random.Random) -> str:
    data = text.encode()
    return data[: rng.randrange(len(data) + 1)].decode("utf-8", errors="ignore")


def nest(text: str, rng: random.Random, depth: int) -> str:
    """`depth` nested `<x>` elements inside `<robot>` (or inside a link)."""
    i = text.find(">", text.find("<robot")) + 1
    if rng.random() < 0.5:
        link = text.find("<link")
        if link >= 0 and not text[: text.find(">", link) + 1].endswith("/>"):
            i = text.find(">", link) + 1
    return text[:i] + "<x>" * depth + "</x>" * depth + text[i:]


def duplicate_name(text: str, rng: random.Random) -> str:
    """One link's (or joint's) name given to another of the same kind."""
    kind = rng.choice(["link", "joint"])
    names = [m for m in re.finditer(rf"<{kind}\s+name=\"([^\"]*)\"", text)]
    if len(names) < 2:
        return text
    a, b = rng.sample(names, 2)
    return text[: b.start(1)] + a.group(1) + text[b.end(1) :]


def make_cycle(text: str, rng: random.Random) -> str:
    """A joint whose child is the root link (or its own parent)."""
    children = list(re.finditer(r"<child\s+link=\"([^\"]*)\"", text))
    parents = list(re.finditer(r"<parent\s+link=\"([^\"]*)\"", text))
    if not children or not parents:
        return text
    c = rng.choice(children)
    p = rng.choice(parents[: max(1, len(parents) // 3)] if rng.random() < 0.5 else parents)
    return text[: c.start(1)] + p.group(1) + text[c.end(1) :]


def long_chain(n: int) -> str:
    """A chain of `n` fixed joints under a 6-joint arm's tip: valid, long."""
    links = ["<link name='base'/>"]
    joints = []
    prev = "base"
    for i in range(6):
        name = f"l{i}"
        links.append(
            f"<link name='{name}'><inertial><mass value='1'/>"
            "<inertia ixx='0.01' iyy='0.01' izz='0.01' ixy='0' ixz='0' iyz='0'/></inertial></link>"
        )
        joints.append(
            f"<joint name='j{i}' type='revolute'><parent link='{prev}'/><child link='{name}'/>"
            f"<origin xyz='0 0 0.1'/><axis xyz='{'0 0 1' if i % 2 == 0 else '0 1 0'}'/>"
            "<limit lower='-3' upper='3' effort='10' velocity='1'/></joint>"
        )
        prev = name
    for i in range(n):
        name = f"f{i}"
        links.append(f"<link name='{name}'/>")
        joints.append(f"<joint name='fj{i}' type='fixed'><parent link='{prev}'/><child link='{name}'/></joint>")
        prev = name
    return "<robot name='long'>" + "".join(links) + "".join(joints) + "</robot>"


URDF_MUTATIONS: List[Tuple[str, Callable[[str, random.Random], str]]] = [
    ("delete_element", delete_element),
    ("delete_attribute", delete_attribute),
    ("bad_number", lambda t, r: swap_number(t, r, BAD_NUMBERS)),
    ("cut", cut),
    ("nest", lambda t, r: nest(t, r, r.choice([2, 10, 100]))),
    ("duplicate_name", duplicate_name),
    ("cycle", make_cycle),
]


# ---------------------------------------------------------------------------------------------
# Scenario mutations (on the TOML text).


def delete_line(text: str, rng: random.Random) -> str:
    lines = text.splitlines(keepends=True)
    keys = [i for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")]
    if not keys:
        return text
    del lines[rng.choice(keys)]
    return "".join(lines)


def duplicate_line(text: str, rng: random.Random) -> str:
    lines = text.splitlines(keepends=True)
    keys = [i for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")]
    if not keys:
        return text
    i = rng.choice(keys)
    lines.insert(i, lines[i])
    return "".join(lines)


def toml_nest(text: str, rng: random.Random, depth: int) -> str:
    return "gravity = " + "[" * depth + "]" * depth + "\n" + text


SCENARIO_MUTATIONS: List[Tuple[str, Callable[[str, random.Random], str]]] = [
    ("delete_line", delete_line),
    ("duplicate_line", duplicate_line),
    ("bad_number", lambda t, r: swap_number(t, r, TOML_BAD_NUMBERS)),
    ("two_bad_numbers", lambda t, r: swap_number(swap_number(t, r, TOML_BAD_NUMBERS), r, TOML_BAD_NUMBERS)),
    ("cut", cut),
    ("nest", lambda t, r: toml_nest(t, r, r.choice([10, 100, 1000]))),
]


def _scenario_with_models(text: str) -> str:
    """A scenario's URDF paths pointed at the repository's models (absolute)."""
    return text.replace("../models/", f"{(REPO_ROOT / 'models').as_posix()}/")


def make_cases(count_urdf: int, count_scenario: int, seed: int = SEED) -> List[Case]:
    """`count_urdf` URDF cases and `count_scenario` scenario cases, deterministic in `seed`."""
    rng = random.Random(seed)
    urdfs = [(p, p.read_text(encoding="utf-8", errors="replace")) for p in urdf_files()]
    scenarios = [(p, p.read_text(encoding="utf-8")) for p in scenario_files()]
    cases: List[Case] = []
    for n in range(count_urdf):
        path, text = urdfs[n % len(urdfs)]
        name, mutate = URDF_MUTATIONS[rng.randrange(len(URDF_MUTATIONS))]
        out = text
        for _ in range(1 + (rng.random() < 0.2)):
            out = mutate(out, rng)
        cases.append(Case("urdf", f"{path.name}:{name}#{n}", out, tip=deepest_leaf(text)))
    for n in range(count_scenario):
        path, text = scenarios[n % len(scenarios)]
        base = _scenario_with_models(text)
        if rng.random() < 0.15:
            # The scenario names a mutated URDF (the first arm's model).
            upath, utext = urdfs[rng.randrange(len(urdfs))]
            uname, umutate = URDF_MUTATIONS[rng.randrange(len(URDF_MUTATIONS))]
            mutated = umutate(utext, rng)
            sc = re.sub(r'urdf = "[^"]*ur5\.urdf"', 'urdf = "mutated.urdf"', base, count=1)
            sc = sc.replace('tip = "tool0"', f'tip = "{deepest_leaf(utext)}"', 1)
            name = f"{path.name}+{upath.name}:{uname}#{n}"
            cases.append(Case("scenario", name, sc, files={"mutated.urdf": mutated}))
            continue
        name, mutate = SCENARIO_MUTATIONS[rng.randrange(len(SCENARIO_MUTATIONS))]
        cases.append(Case("scenario", f"{path.name}:{name}#{n}", mutate(base, rng)))
    return cases


def known_cases() -> List[Case]:
    """The two classes that once crashed or hung (issue 13 item 1): XML 20,000 deep and a
    chain of 20,000 fixed joints; as a URDF and named from a scenario."""
    ur5 = (REPO_ROOT / "models" / "ur5.urdf").read_text()
    deep = nest(ur5, random.Random(0), 20_000)
    scenario = _scenario_with_models((SCENARIO_DIR / "default.toml").read_text())
    deep_sc = re.sub(r'urdf = "[^"]*ur5\.urdf"', 'urdf = "deep.urdf"', scenario, count=1)
    return [
        Case("urdf", "ur5.urdf nested 20000 deep", deep, tip="tool0", known="deep"),
        Case(
            "scenario",
            "default.toml naming a URDF nested 20000 deep",
            deep_sc,
            files={"deep.urdf": deep},
            known="deep",
        ),
        Case("urdf", "a chain of 20000 fixed joints", long_chain(20_000), tip="f19999", known="long"),
    ]


# ---------------------------------------------------------------------------------------------
# Checking a case.

_NONFINITE_PRINTED = re.compile(r"(?<![\w])(?:nan|NaN|inf|-inf|∞)(?![\w])")


def _all_finite(x) -> bool:
    import numpy as np

    if isinstance(x, dict):
        return all(_all_finite(v) for v in x.values())
    if isinstance(x, (list, tuple)):
        return all(_all_finite(v) for v in x)
    if isinstance(x, (int, float)):
        return math.isfinite(x)
    a = np.asarray(x)
    return a.dtype.kind not in "fc" or bool(np.all(np.isfinite(a)))


def _clean_error(e: BaseException, place: str) -> Tuple[str, str]:
    """`("error", message)` for a clean error, else `("bad", why)`."""
    import closedchain as cc

    message = str(e)
    if not isinstance(e, (cc.ClosedChainError, ValueError)):
        return "bad", f"{type(e).__name__} (not a closedchain error): {message}"
    if not message.strip():
        return "bad", f"{type(e).__name__} with an empty message"
    if "panicked" in message or "internal error" in message:
        return "bad", f"a panic in the core: {message}"
    if place not in message:
        return "bad", f"the message does not name {place!r}: {message}"
    return "error", message


def check_api(case: Case) -> Tuple[str, str]:
    """Runs one case through the Python API in this process."""
    import numpy as np

    import closedchain as cc

    if case.kind == "urdf":
        try:
            arm = cc.Arm.from_urdf_string(case.text, case.tip)
        except Exception as e:  # noqa: BLE001 - the type is what is checked
            return _clean_error(e, "<string>")
        q = np.zeros(arm.dof)
        try:
            out = [arm.rnea(q, q, q), arm.gravity(q), arm.crba(q), arm.jacobian(q), arm.tool_pose(q), arm.total_mass]
        except Exception as e:  # noqa: BLE001
            return _clean_error(e, "")
        if not _all_finite(out):
            # Issue 13 item 5 (bounds on physical parameters).
            why = "a URDF of finite numbers gives a non-finite output at q = 0 (rnea/gravity/crba/jacobian/mass)"
            return "nonfinite", why
        return "ok", ""
    with tempfile.TemporaryDirectory(prefix="cc-fuzz-") as d:
        for name, text in (case.files or {}).items():
            (Path(d) / name).write_text(text)
        try:
            sc = cc.load_scenario_string(case.text, base_dir=d)
        except Exception as e:  # noqa: BLE001
            return _clean_error(e, "<string>")
        try:
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                r = cc.simulate(sc, duration=0.02, check=False)
        except Exception as e:  # noqa: BLE001
            return _clean_error(e, "")
        if r.stopped is None and not _all_finite(r.signals()):
            return "bad", "a run that did not stop returned non-finite signals"
        return "ok", ""


def check_cli(case: Case, exe: Path, timeout: float) -> Tuple[str, str]:
    """Runs one case through `closedchain info FILE --tip TIP` or `closedchain check FILE`."""
    with tempfile.TemporaryDirectory(prefix="cc-fuzz-cli-") as d:
        for name, text in (case.files or {}).items():
            (Path(d) / name).write_text(text)
        if case.kind == "urdf":
            path = Path(d) / "case.urdf"
            args = [str(exe), "info", str(path), "--tip", case.tip]
        else:
            path = Path(d) / "case.toml"
            args = [str(exe), "check", str(path)]
        path.write_text(case.text)
        t0 = time.monotonic()
        try:
            p = subprocess.run(args, capture_output=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return "bad", f"no answer within {timeout:g} s (a hang)"
        out = p.stdout.decode(errors="replace")
        err = p.stderr.decode(errors="replace")
        if p.returncode < 0:
            return "bad", f"killed by signal {-p.returncode}: {err[-500:]}"
        if "panicked" in err:
            return "bad", f"a panic: {err[-500:]}"
        if p.returncode == 0:
            # Names echoed from the input ('…', which a mutation may have made "-inf") aside.
            m = _NONFINITE_PRINTED.search(re.sub(r"'[^'\n]*'", "''", out))
            if m:
                line = next((line for line in out.splitlines() if m.group(0) in line), m.group(0))
                # `info` of a URDF whose numbers are extreme: issue 13 item 5.
                kind = "nonfinite" if case.kind == "urdf" else "bad"
                return kind, f"a non-finite number printed: {line!r}"
            return "ok", f"{time.monotonic() - t0:.2f} s"
        if p.returncode != 1:
            return "bad", f"exit {p.returncode}: {err[-500:]}"
        if not err.startswith("closedchain: error: ") or str(path) not in err:
            return "bad", f"exit 1 without a message naming the file: {err[-500:]!r}"
        return "error", err.strip()


def main(argv: List[str]) -> int:
    """`api START STOP COUNT_URDF COUNT_SCENARIO`: check those API cases, one JSON line each."""
    _, start, stop, nu, ns = argv[0], int(argv[1]), int(argv[2]), int(argv[3]), int(argv[4])
    cases = make_cases(nu, ns)
    for i in range(start, min(stop, len(cases))):
        print(json.dumps({"start": i}), flush=True)
        t0 = time.monotonic()
        outcome, detail = check_api(cases[i])
        print(json.dumps({"i": i, "outcome": outcome, "detail": detail[:400], "s": time.monotonic() - t0}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
