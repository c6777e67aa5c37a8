"""The docs say what the code does: every link, module, file and command in the README and docs/ is real.

- Links: every relative link leads to a file, and its ``#anchor`` to a heading of that file.
- Names: every dotted name of a project module in inline code (``ship_sim.lockstep.PlantProtocol``) is a module,
  and the name after it is defined there (read from the source, nothing imported); every repository path
  (``src/ship_msgs/topics.py``, ``tests/test_x.py::test_y``) exists; every Python block parses and its imports resolve.
- Commands: every command shown is parsed by the real command line without running it: the scripts' argparse
  parsers (``tests/doc_commands.py``, one process), the Makefile's targets (``make -n``), pytest's options; the
  ``ros2`` lines against Jazzy's ``ros2 topic``/``ros2 param`` options, the topic contract (names, types, the
  message's fields, QoS compatibility, how many readers ``-w`` waits for) and the nodes' parameters.
- Tables: the contract's and the parameters' tables are the code's; and no line is dated or session-like.

Each failure names the file and line.
"""

from __future__ import annotations

import ast
import importlib
import json
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "src"
DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
PACKAGES = {p.name for p in SRC.iterdir() if (p / "__init__.py").is_file()}


@dataclass(frozen=True)
class Ref:
    """A piece of a document: the file, its line (1-based) and the text."""

    path: Path
    line: int
    text: str
    inline: bool = False  # inline code in prose (a mention), not a line of a code block

    def __str__(self) -> str:
        return f"{self.path.relative_to(REPO) if self.path.is_relative_to(REPO) else self.path}:{self.line}: {self.text}"


# --------------------------------------------------------------------------------------------
# Reading Markdown
# --------------------------------------------------------------------------------------------


@lru_cache(maxsize=None)
def blocks(path: Path) -> list[tuple[str, list[Ref]]]:
    """Fenced code blocks: ``(language, lines)``."""
    out, lang, lines = [], None, []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        fence = re.match(r"^\s*```\s*(\w*)", line)
        if fence and lang is None:
            lang, lines = fence.group(1), []
        elif fence:
            out.append((lang, lines))
            lang = None
        elif lang is not None:
            lines.append(Ref(path, n, line))
    return out


@lru_cache(maxsize=None)
def prose(path: Path) -> list[Ref]:
    """The lines outside fenced code blocks."""
    inside, out = False, []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if re.match(r"^\s*```", line):
            inside = not inside
        elif not inside:
            out.append(Ref(path, n, line))
    return out


def spans(path: Path) -> list[Ref]:
    """Inline code spans of the prose (the text between single backticks)."""
    return [Ref(r.path, r.line, s, inline=True) for r in prose(path) for s in re.findall(r"`([^`]+)`", r.text)]


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower().replace("`", ""))
    return text.replace(" ", "-")


@lru_cache(maxsize=None)
def anchors(path: Path) -> set[str]:
    return {slug(m.group(1)) for r in prose(path) if (m := re.match(r"^#+\s+(.*)$", r.text))}


# --------------------------------------------------------------------------------------------
# Links
# --------------------------------------------------------------------------------------------


def broken_links(path: Path) -> list[str]:
    """Relative links of a Markdown file that lead to no file or folder, or to no heading of it: ``file:line: target``."""
    bad = []
    for r in prose(path):
        for target, anchor in re.findall(r"\]\(([^)#\s]*)(?:#([^)\s]*))?\)", r.text):
            if "://" in target or target.startswith("mailto:"):
                continue
            where = (path.parent / target) if target else path
            if not where.exists():
                bad.append(str(Ref(path, r.line, target)))
            elif anchor and where.suffix == ".md" and anchor not in anchors(where):
                bad.append(str(Ref(path, r.line, f"{target}#{anchor} (no such heading)")))
    return bad


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_every_relative_link_leads_to_a_file_and_heading(path):
    assert broken_links(path) == []


def test_a_broken_link_is_found(tmp_path):
    page = tmp_path / "page.md"
    (tmp_path / "there.md").write_text("# A part\n")
    page.write_text("[ok](there.md) [web](https://example.org/x) [gone](missing.md#part)\n[anchor](there.md#a-part) [no](there.md#other)")
    assert [b.split(": ", 1)[1] for b in broken_links(page)] == ["missing.md", "there.md#other (no such heading)"]
    assert broken_links(page)[0].startswith(f"{page}:1: ")


# --------------------------------------------------------------------------------------------
# Module names and paths
# --------------------------------------------------------------------------------------------


@lru_cache(maxsize=None)
def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text())


def _defined(body: list[ast.stmt]) -> set[str]:
    """Names a module or class body defines: functions, classes, assignments, imports."""
    names: set[str] = set()
    for node in body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Assign):
            names |= {n.id for t in node.targets for n in ast.walk(t) if isinstance(n, ast.Name)}
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names |= {(a.asname or a.name).split(".")[0] for a in node.names}
        elif isinstance(node, (ast.If, ast.Try)):
            names |= _defined(node.body) | _defined(getattr(node, "orelse", []))
    return names


def _module_file(parts: list[str]) -> Path | None:
    base = SRC.joinpath(*parts)
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def unresolved(dotted: str) -> str | None:
    """Why a dotted project name does not exist (None if it does): the module, then up to two names inside it."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        module = _module_file(parts[:i])
        if module is not None:
            break
    else:
        return f"no module {parts[0]}"
    rest = parts[i:]
    if not rest:
        return None
    body = _tree(module).body
    if rest[0] not in _defined(body):
        if module.name == "__init__.py" and _module_file(parts[: i + 1]) is None:
            return f"no module or name {'.'.join(parts[: i + 1])}"
        return f"{'.'.join(parts[:i])} has no {rest[0]}"
    if len(rest) > 1:
        cls = next((n for n in body if isinstance(n, ast.ClassDef) and n.name == rest[0]), None)
        if cls is not None and rest[1] not in _defined(cls.body):
            return f"{'.'.join(parts[: i + 1])} has no {rest[1]}"
    return None


DOTTED = re.compile(r"^((?:%s)(?:\.[A-Za-z_]\w*)+)(?:\(.*)?$")
#: The last part of a dotted name that makes it a file name, not a module's.
FILE_SUFFIXES = {"py", "md", "png", "yaml", "json", "mcap", "npz", "csv", "gpx", "txt"}
PATH = re.compile(r"^(?:(src|config|scripts|tests|docs)/|(%s)/)[\w./-]*[\w/](?:::\w+)?$")


def _dotted() -> re.Pattern:
    return re.compile(DOTTED.pattern % "|".join(sorted(PACKAGES)))


def _path_re() -> re.Pattern:
    return re.compile(PATH.pattern % "|".join(sorted(PACKAGES)))


def missing_path(text: str) -> str | None:
    """Why a repository path (or ``tests/x.py::test_y``) does not exist; None if it does."""
    file, _, test = text.partition("::")
    path = REPO / file
    if not path.exists() and not (SRC / file).exists():
        return f"no file {file}"
    path = path if path.exists() else SRC / file
    if test and test not in _defined(_tree(path).body):
        return f"{file} has no {test}"
    return None


def _placeholder(text: str) -> bool:
    return any(c in text for c in "<>*{}[]|") or bool(re.search(r"(^|/)(NAME|RUN|DIR|PATH|LOG)(/|\.|$)", text))


def reference_errors(path: Path) -> list[str]:
    dotted, repo_path, bad = _dotted(), _path_re(), []
    for r in spans(path):
        text = r.text.strip()
        if (m := dotted.match(text)) and m.group(1).rsplit(".", 1)[1] not in FILE_SUFFIXES and (why := unresolved(m.group(1))):
            bad.append(f"{Ref(r.path, r.line, text)} ({why})")
        elif repo_path.match(text) and not _placeholder(text) and (why := missing_path(text)):
            bad.append(f"{Ref(r.path, r.line, text)} ({why})")
    for lang, lines in blocks(path):
        if lang != "python":
            continue
        try:
            tree = ast.parse("\n".join(r.text for r in lines))
        except SyntaxError as exc:
            bad.append(f"{Ref(path, lines[0].line + (exc.lineno or 1) - 1, 'python block')} ({exc.msg})")
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module:
                for alias in node.names:
                    if why := _import_error(node.module, alias.name):
                        bad.append(f"{Ref(path, lines[0].line + node.lineno - 1, f'from {node.module} import {alias.name}')} ({why})")
    return bad


def _import_error(module: str, name: str) -> str | None:
    if module.split(".")[0] in PACKAGES:
        return unresolved(f"{module}.{name}")
    try:
        return None if hasattr(importlib.import_module(module), name) else f"{module} has no {name}"
    except ImportError as exc:
        return str(exc)


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_every_module_file_and_import_named_in_the_docs_exists(path):
    assert reference_errors(path) == []


def test_a_module_or_file_that_moved_is_found(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("`ship_msgs.topics.TOPICS` `ship_msgs.topics.NOPE` `ship_bridge.config.load` `src/ship_msgs/topics.py`\n"
                    "`src/ship_msgs/gone.py` `tests/test_docs.py::test_a_module_or_file_that_moved_is_found` `config/scenarios/NAME.yaml`\n"
                    "```python\nfrom ship_msgs.topics import TOPICS, GONE\n```\n")
    assert [b.split(" (")[0].split(": ", 1)[1] for b in reference_errors(page)] == [
        "ship_msgs.topics.NOPE", "ship_bridge.config.load", "src/ship_msgs/gone.py", "from ship_msgs.topics import GONE"]
    assert reference_errors(page)[0].startswith(f"{page}:1: ")


# --------------------------------------------------------------------------------------------
# Commands
# --------------------------------------------------------------------------------------------

#: Scripts that take no arguments (no argparse): shown without any, and not run.
NO_OPTIONS = {"scripts/bench_hostile.py", "scripts/contract_table.py"}
COMMAND_WORDS = ("make", "python", "python3", ".venv/bin/python", "ros2", ".venv/bin/dask", "dask", "pip")
#: Options whose value names a configuration file (``ship_base.config.resolve``'s folder), per script.
CONFIG_OPTIONS = {"scripts/bringup.py": {"scenario": "scenarios", "vessel": "vessels", "gains": "gains"},
                  "scripts/campaign.py": {"grid": "campaigns"},
                  "scripts/reproduce.py": {"config": "stabilizer", "energy_gains": "gains", "heading_gains": "gains",
                                           "scenario": "scenarios"},
                  "scripts/tune_autopilot.py": {"vessel": "vessels"}}


def commands() -> list[Ref]:
    """Every command line shown: in shell blocks, and inline code that starts with a command."""
    out = []
    for path in DOCS:
        for lang, lines in blocks(path):
            if lang in ("", "bash", "sh", "shell", "console"):
                out += [r for r in lines if r.text.split() and r.text.split()[0] in COMMAND_WORDS]
        out += [r for r in spans(path) if re.match(r"^(make|python|ros2|PYTHONPATH=\S+ python) \S", r.text)
                or re.match(r"^(scripts/)?\w+\.py \S", r.text)]
    return out


def words(ref: Ref) -> list[str]:
    """The command's words: comments, output redirection and leading environment assignments dropped."""
    w = shlex.split(ref.text, comments=True)
    if ">" in w:
        w = w[: w.index(">")]
    while w and re.match(r"^[A-Z_]+=", w[0]):
        w = w[1:]
    return w


def _script(word: str) -> str:
    return word if word.startswith("scripts/") else f"scripts/{word}"


def _make_lines(args: list[str]) -> list[list[str]]:
    """What ``make -n`` would run for ``args``: the commands of the project's scripts and pytest."""
    proc = subprocess.run(["make", "-n", "-s", *args], cwd=REPO, capture_output=True, text=True, env={"PATH": "/usr/bin:/bin"})
    assert proc.returncode == 0, proc.stderr
    return [shlex.split(line) for line in proc.stdout.splitlines() if "scripts/" in line or "-m pytest" in line]


def _makefile() -> tuple[set[str], set[str]]:
    text = (REPO / "Makefile").read_text()
    phony = set(re.search(r"^\.PHONY:(.*)$", text, re.M).group(1).split())
    return phony, set(re.findall(r"^(\w+)\s*\?=", text, re.M))


@dataclass
class Plan:
    """The checks of all commands: jobs for ``tests/doc_commands.py`` and the errors found here."""

    jobs: list
    owners: list
    errors: list


def plan(refs: list[Ref]) -> Plan:
    p = Plan([], [], [])
    phony, variables = _makefile()
    markers = _markers()

    def script(ref, path, args):
        if not (REPO / path).is_file():
            p.errors.append(f"{ref} (no script {path})")
        elif path in NO_OPTIONS:
            if args:
                p.errors.append(f"{ref} ({path} takes no arguments)")
        else:
            p.jobs.append(["script", path, args])
            p.owners.append((ref, path))

    def pytest_args(ref, args):
        kept, it = [], iter(args)
        for a in it:
            if a == "-m":
                expr = next(it, "")
                for word in re.findall(r"[\w-]+", expr):
                    if word not in {"and", "or", "not"} and word not in markers:
                        p.errors.append(f"{ref} (no pytest marker {word})")
                kept += ["-m", expr]
            elif a.endswith(".py") or "::" in a or a.startswith("tests/"):
                if why := missing_path(a):
                    p.errors.append(f"{ref} ({why})")
            else:
                kept.append(a)
        p.jobs.append(["pytest", kept])
        p.owners.append((ref, "pytest"))

    for ref in refs:
        w = words(ref)
        if not w:
            continue
        if w[0] == "make":
            targets = [a for a in w[1:] if "=" not in a]
            assigned = [a.split("=", 1)[0] for a in w[1:] if "=" in a]
            unknown = [t for t in targets if t not in phony] + [v for v in assigned if v not in variables]
            if unknown:
                p.errors.append(f"{ref} (the Makefile has no {', '.join(unknown)})")
                continue
            for line in _make_lines(w[1:]):
                at = next(i for i, x in enumerate(line) if x.startswith("scripts/") or x == "-m")
                if line[at] == "-m":
                    pytest_args(ref, line[at + 2:])
                else:
                    script(ref, line[at], line[at + 1:])
        elif w[0] in ("python", "python3", ".venv/bin/python"):
            if w[1:3] == ["-m", "pytest"]:
                pytest_args(ref, w[3:])
            else:
                script(ref, w[1], w[2:])
        elif w[0].endswith(".py"):
            script(ref, _script(w[0]), w[1:])
        elif w[0] == "ros2":
            p.errors += [f"{ref} ({why})" for why in ros2_errors(w, ref.text, mention=ref.inline)]
        elif w[0] in (".venv/bin/dask", "dask"):
            if w[1] not in ("scheduler", "worker"):
                p.errors.append(f"{ref} (dask has no command {w[1]})")
        elif w[0] == "pip":
            extras = _extras()
            for a in w[2:]:
                for extra in re.findall(r"\[([\w,]+)\]", a):
                    if not set(extra.split(",")) <= extras:
                        p.errors.append(f"{ref} (no extra {extra} in pyproject.toml)")
    return p


def _pyproject_section(name: str) -> str:
    """The text of one ``[name]`` table of pyproject.toml (read as text: tomllib is Python 3.11+)."""
    text = (REPO / "pyproject.toml").read_text()
    return re.search(rf"^\[{re.escape(name)}\]\n(.*?)(?=^\[|\Z)", text, re.M | re.S).group(1)


def _markers() -> set[str]:
    """pytest's registered markers."""
    return set(re.findall(r'^\s*"(\w+):', _pyproject_section("tool.pytest.ini_options"), re.M))


def _extras() -> set[str]:
    """The optional-dependency groups (``pip install -e '.[name]'``)."""
    return set(re.findall(r"^(\w+)\s*=", _pyproject_section("project.optional-dependencies"), re.M))


def _config_errors(path: str, parsed: dict) -> list[str]:
    from ship_base.config import ConfigError, resolve

    out = []
    for option, folder in CONFIG_OPTIONS.get(path, {}).items():
        value = parsed.get(option)
        if value in (None, "None") or value.startswith("["):
            continue
        try:
            resolve(value, folder)
        except ConfigError as exc:
            out.append(str(exc))
    return out


def command_errors(refs: list[Ref]) -> list[str]:
    p = plan(refs)
    distinct = sorted({json.dumps(job) for job in p.jobs})  # many lines share a command
    proc = subprocess.run([sys.executable, str(REPO / "tests" / "doc_commands.py")], input=f"[{','.join(distinct)}]", cwd=REPO,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    by_job = dict(zip(distinct, json.loads(proc.stdout)))
    errors = list(p.errors)
    for (ref, path), result in zip(p.owners, (by_job[json.dumps(job)] for job in p.jobs)):
        if not result["ok"]:
            errors.append(f"{ref} ({result['error']})")
        else:
            errors += [f"{ref} ({why})" for why in _config_errors(path, result.get("args", {}))]
    return errors


@pytest.mark.graph  # the scripts' parsers run in one Python process
def test_every_command_in_the_docs_parses_against_the_real_command_line():
    refs = commands()
    assert len(refs) > 40  # the README's quick start, the ros2 lines, the reproductions, the docs' commands
    assert command_errors(refs) == []


@pytest.mark.graph  # the scripts' parsers run in one Python process
def test_a_wrong_command_is_found(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("```bash\npython scripts/bringup.py --scenario course_change_30 --bogus 1   # no such flag\n"
                    "make run SCENARIO=nowhere\nmake deploy\npython scripts/reproduce.py roll --only sideways\n"
                    "python -m pytest -m 'not slow' tests/test_gone.py\nros2 topic pub --once /ship/state std_msgs/msg/Float64 \"{data: 1.0}\"\n"
                    "python scripts/bringup.py --seed 3\n```\n")
    refs = [r for _, lines in blocks(page) for r in lines]
    errors = command_errors(refs)
    lines = sorted({int(e.split(":")[1]) for e in errors})
    assert lines == [2, 3, 4, 5, 6, 7], errors  # every line but the last, which is right
    assert any("unrecognized arguments: --bogus" in e for e in errors)
    assert any("nowhere" in e for e in errors) and any("no deploy" in e for e in errors)
    assert any("no pytest marker slow" in e for e in errors) and any("no file tests/test_gone.py" in e for e in errors)


# --------------------------------------------------------------------------------------------
# ros2 lines: Jazzy's options, the contract, the parameters
# --------------------------------------------------------------------------------------------


def _qos_options(parser) -> None:
    """``--qos-*`` of ros2topic (Jazzy): the names and choices as ``ros2 topic pub/echo --help`` lists them."""
    parser.add_argument("--qos-profile", choices=["unknown", "system_default", "sensor_data", "services_default", "parameters",
                                                  "parameter_events", "action_status_default", "best_available", "default"])
    parser.add_argument("--qos-depth", type=int)
    parser.add_argument("--qos-history", choices=["system_default", "keep_last", "keep_all", "unknown"])
    parser.add_argument("--qos-reliability", choices=["system_default", "reliable", "best_effort", "unknown", "best_available"])
    parser.add_argument("--qos-durability", choices=["system_default", "transient_local", "volatile", "unknown", "best_available"])
    parser.add_argument("--qos-liveliness")
    parser.add_argument("--qos-liveliness-lease-duration-seconds", type=float)
    parser.add_argument("--spin-time", type=float)
    parser.add_argument("-s", "--use-sim-time", action="store_true")


def _ros2_parser():
    import argparse

    class Refused(Exception):
        pass

    class Parser(argparse.ArgumentParser):
        def error(self, message):
            raise Refused(message)

    top = Parser(prog="ros2")
    verbs = top.add_subparsers(dest="command", required=True)
    topic = verbs.add_parser("topic").add_subparsers(dest="verb", required=True)
    pub = topic.add_parser("pub")
    pub.add_argument("topic_name")
    pub.add_argument("message_type")
    pub.add_argument("values", nargs="?", default="{}")
    pub.add_argument("-r", "--rate", type=float, default=1.0)
    pub.add_argument("-p", "--print", type=int, default=1)
    once = pub.add_mutually_exclusive_group()
    once.add_argument("-1", "--once", action="store_true")
    once.add_argument("-t", "--times", type=int, default=0)
    pub.add_argument("-w", "--wait-matching-subscriptions", type=int, default=None)
    pub.add_argument("--max-wait-time-secs", type=float)
    pub.add_argument("--keep-alive", type=float, default=0.1)
    pub.add_argument("-n", "--node-name")
    _qos_options(pub)
    echo = topic.add_parser("echo")
    echo.add_argument("topic_name")
    echo.add_argument("message_type", nargs="?")
    for flag in ("--csv", "--full-length", "--no-arr", "--no-str", "--flow-style", "--no-lost-messages", "--raw", "--once",
                 "--include-message-info"):
        echo.add_argument(flag, action="store_true")
    echo.add_argument("--field")
    echo.add_argument("--filter")
    echo.add_argument("--timeout", type=float)
    _qos_options(echo)
    for name in ("info", "hz", "type", "bw"):
        topic.add_parser(name).add_argument("topic_name")
    param = verbs.add_parser("param").add_subparsers(dest="verb", required=True)
    for name, extra in (("list", ()), ("dump", ()), ("describe", ("parameter_name",)), ("get", ("parameter_name",)),
                        ("set", ("parameter_name", "value"))):
        sub = param.add_parser(name)
        sub.add_argument("node_name")
        for arg in extra:
            sub.add_argument(arg)
    bag = verbs.add_parser("bag").add_subparsers(dest="verb", required=True)
    for name in ("info", "play", "reindex"):
        sub = bag.add_parser(name)
        sub.add_argument("bag_path")
        sub.add_argument("--clock", nargs="?", const=40.0, type=float)
    security = verbs.add_parser("security").add_subparsers(dest="verb", required=True)
    for name in ("create_keystore", "create_enclave"):
        security.add_parser(name).add_argument("rest", nargs="*")
    return top, Refused


def node_parameters() -> dict[tuple[str, str], object]:
    """Every run-time parameter a node declares from its settings: ``(node, name) -> Param``."""
    from roll_stabilizer.node import PARAMS as STABILIZER
    from ship_autopilot.node import AUTOTUNE_REPORTS, AUTOTUNE_REVERSALS, AUTOTUNE_RUN, PARAMS
    from ship_msgs import topics as T
    from ship_msgs.params import Param
    from ship_sim.plant_params import sea_params
    from ship_sim.vessel import vessel_info

    autotune = (Param(AUTOTUNE_RUN, "", kind=bool), Param(AUTOTUNE_REVERSALS, "", kind=int),
                *(Param(name, "", kind=str, read_only=True) for name in AUTOTUNE_REPORTS))  # declared by the node itself
    plant = {p for v in ("cruise_ship", "ore_carrier") for p in sea_params(vessel_info(v))}
    return {(node, p.name): p for node, ps in ((T.AUTOPILOT, (*PARAMS, *autotune)), (T.STABILIZER, STABILIZER), (T.PLANT, plant))
            for p in ps}


def settable_parameters() -> set[tuple[str, str]]:
    return {key for key, p in node_parameters().items() if not p.read_only}


def _fill(msg, values: dict, where: str = "") -> None:
    """Set ``values`` (a YAML mapping) on ``msg`` field by field, as ``ros2 topic pub`` does: unknown fields fail."""
    fields = msg.get_fields_and_field_types()
    for key, value in values.items():
        if key not in fields:
            raise ValueError(f"{type(msg).__name__} has no field {where}{key}")
        kind = fields[key]
        if isinstance(value, dict):
            _fill(getattr(msg, key), value, f"{where}{key}.")
        elif isinstance(value, list) and kind.startswith("sequence<") and "/" in kind:
            pkg, name = kind[len("sequence<"):-1].split("/")
            cls = getattr(importlib.import_module(f"{pkg}.msg"), name)
            items = []
            for i, item in enumerate(value):
                items.append(cls())
                _fill(items[-1], item, f"{where}{key}[{i}].")
            setattr(msg, key, items)
        else:
            setattr(msg, key, float(value) if kind in ("double", "float") and isinstance(value, int) else value)


#: DDS request/offer order: an offer matches a request it equals or exceeds.
_RANK = {"best_effort": 0, "reliable": 1, "volatile": 0, "transient_local": 1}
#: What a ``--qos-profile`` offers when no ``--qos-reliability``/``--qos-durability`` overrides it (rclpy's presets).
_PROFILES = {"default": ("reliable", "volatile"), "system_default": ("reliable", "volatile"), "sensor_data": ("best_effort", "volatile"),
             "services_default": ("reliable", "volatile"), "parameters": ("reliable", "volatile"),
             "parameter_events": ("reliable", "volatile"), "action_status_default": ("reliable", "transient_local")}


def ros2_errors(w: list[str], line: str, mention: bool = False) -> list[str]:
    """Why a ``ros2`` command line would not work against the graph ([] if it would).

    ``mention``: inline code in prose, where ``ros2 topic echo`` names the tool; it is checked as far as it goes.
    """
    from ship_msgs import topics as T

    parser, Refused = _ros2_parser()
    try:
        a = parser.parse_args(w[1:])
    except Refused as exc:
        if mention and "arguments are required" in str(exc):
            return []
        return [f"ros2: {exc}"]
    if a.command == "topic":
        topic = next((t for t in T.TOPICS if t.name == a.topic_name), None)
        if topic is None:
            return [f"{a.topic_name} is not a topic of the contract"]
        if getattr(a, "message_type", None) and a.message_type != topic.type_name:
            return [f"{a.topic_name} is {topic.type_name}, not {a.message_type}"]
        reliability, durability = _PROFILES.get(getattr(a, "qos_profile", None) or "default", ("reliable", "volatile"))
        if a.verb == "pub":
            if topic.publisher != "user":
                return [f"{a.topic_name} is written by the {topic.publisher}, not by users"]
            try:
                _fill(topic.msg_class(), yaml.safe_load(a.values) or {})
            except (ValueError, TypeError, AssertionError, AttributeError) as exc:
                return [f"the message does not fit {topic.type_name}: {exc}"]
            offered = (a.qos_reliability or reliability, a.qos_durability or durability)
            requested = ("reliable", "transient_local" if topic.qos.latched else "volatile")
            if any(_RANK[o] < _RANK[r] for o, r in zip(offered, requested)):
                return [f"a publisher offering {offered} does not match the graph's readers of {a.topic_name}, which request {requested}"]
            wait = a.wait_matching_subscriptions if a.wait_matching_subscriptions is not None else int(a.once or a.times > 0)
            if wait > len(topic.subscribers):
                return [f"-w {wait}: {a.topic_name} has {len(topic.subscribers)} reader(s) in the graph ({', '.join(topic.subscribers)})"]
        elif a.verb == "echo":
            offered = ("reliable", topic.qos.durability.value)
            requested = (a.qos_reliability or "best_effort", a.qos_durability or "volatile")
            if any(_RANK[o] < _RANK[r] for o, r in zip(offered, requested) if r in _RANK):
                return [f"requesting {requested} hears no publisher of {a.topic_name}, which offers {offered}"]
    elif a.command == "param":
        node = a.node_name.lstrip("/")
        params = node_parameters()
        if node not in {n for n, _ in params}:
            return [f"no node /{node} with parameters"]
        if a.verb in ("describe", "get", "set") and (node, a.parameter_name) not in params:
            return [f"/{node} has no parameter {a.parameter_name}"]
        if a.verb == "set":
            return _value_errors(params[(node, a.parameter_name)], a.value, refused="Setting parameter failed" in line)
    return []


def _value_errors(param, text: str, refused: bool) -> list[str]:
    """A ``ros2 param set`` value against the parameter's kind and range; ``refused``: the docs show it refused."""
    from ship_base.config import bounds

    if param.read_only:
        return [f"{param.name} is read-only"]
    value = yaml.safe_load(text)
    kinds = {float: (int, float), int: (int,), bool: (bool,), str: (str,), list: (list,)}[param.kind]
    ok = isinstance(value, kinds) and not (param.kind in (int, float) and isinstance(value, bool))
    if ok and param.kind in (int, float) and param.within is not None:
        lo, hi, _ = bounds(param.within, param.name.split(".")[-1])
        ok = (lo is None or value >= lo) and (hi is None or value <= hi)
    if ok == refused:
        return [f"{param.name} {text} is {'accepted' if ok else 'refused'}, the docs say {'refused' if refused else 'set'}"]
    return []


# --------------------------------------------------------------------------------------------
# Tables and dates
# --------------------------------------------------------------------------------------------


@pytest.mark.graph
def test_the_contract_table_in_the_docs_is_the_contracts():
    table = subprocess.run([sys.executable, str(REPO / "scripts" / "contract_table.py")], capture_output=True, text=True, check=True).stdout
    assert table.strip() and table in (REPO / "docs" / "contract.md").read_text()


def _tables(path: Path) -> list[list[str]]:
    """The Markdown tables of a file, as lists of row lines."""
    out, rows = [], []
    for line in path.read_text().splitlines() + [""]:
        if line.startswith("|"):
            rows.append(line)
        elif rows:
            out.append(rows)
            rows = []
    return out


def test_every_topic_table_of_the_contract_lists_every_topic_with_its_type():
    from ship_msgs import topics as T

    tables = [t for t in _tables(REPO / "docs" / "contract.md") if t[0].startswith("| topic | type |")]
    assert len(tables) == 2
    for table in tables:
        rows = {m.group(1): m.group(2) for r in table if (m := re.match(r"^\| `(/[\w/]+)` \| `(\w+/msg/\w+)` \|", r))}
        assert rows == {t.name: t.type_name for t in T.TOPICS}


def test_the_parameter_table_is_every_settable_parameter():
    rows = set()
    for m in re.finditer(r"^\| `/(\w+)` \| ((?:`[\w.]+`(?:, )?)+) \|", (REPO / "docs" / "live.md").read_text(), re.M):
        rows |= {(m.group(1), name) for name in re.findall(r"`([\w.]+)`", m.group(2))}
    assert rows == settable_parameters()


#: Lines that date the text or tell its history: they belong in the commit log.
DATED = [r"\btoday\b", r"\bmeasured last\b", r"\bissues? ?#?\d+", r"\bissue-\d+", r"\byesterday\b", r"\bthis (week|session)\b",
         r"\b\d{1,2} (Jan|Feb|Mar|Apr|May|Jun|Jul|Aug|Sep|Oct|Nov|Dec)[a-z]* 20\d\d\b", r"\b20\d\d-\d\d-\d\d \d\d:\d\d\b",
         r"another engineer"]


def dated_lines(path: Path) -> list[str]:
    return [str(r) for r in (Ref(path, n, line) for n, line in enumerate(path.read_text().splitlines(), 1))
            if "EPOCH" not in r.text and any(re.search(p, r.text, re.I) for p in DATED)]


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_no_line_is_dated_or_tells_the_history_of_the_work(path):
    assert dated_lines(path) == []
