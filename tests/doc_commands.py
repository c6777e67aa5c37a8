"""Parse the command lines the docs show against the real command lines, without running them.

``python tests/doc_commands.py < jobs.json`` reads a JSON list of jobs and prints one result per job:

- ``["script", "scripts/bringup.py", [args...]]``: the script runs as ``__main__`` with ``args`` until its
  ``argparse`` parser has parsed them, then stops (:class:`Parsed`); an argparse error is the failure.
- ``["pytest", [args...]]``: pytest parses the options (its plugins' too) and collects nothing.

Result: ``{"ok": bool, "error": str, "args": {option: value}}`` (``args``: the parsed namespace, as text).
One process for all the jobs keeps the docs test cheap; a separate one keeps the scripts' side effects
(signal handlers, environment, ``sys.path``) out of the test session.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import runpy
import sys
import tempfile
import threading


class Parsed(Exception):
    """Raised once a script's parser has parsed its arguments: nothing after that runs."""

    def __init__(self, namespace: argparse.Namespace):
        super().__init__("parsed")
        self.namespace = namespace


class ParseExit(Exception):
    """The parser exited: ``--help`` (code 0) or an argparse error (code 2, the message on stderr)."""

    def __init__(self, code):
        super().__init__(f"exit {code}")
        self.code = code


_inside = threading.local()
_parse_args = argparse.ArgumentParser.parse_args
_parse_known_args = argparse.ArgumentParser.parse_known_args


def _stop_after_parse_args(self, args=None, namespace=None):
    _inside.depth = getattr(_inside, "depth", 0) + 1
    try:
        ns = _parse_args(self, args, namespace)
    except SystemExit as exc:
        raise ParseExit(exc.code) from None
    finally:
        _inside.depth -= 1
    raise Parsed(ns)


def _stop_after_parse_known_args(self, args=None, namespace=None):
    if getattr(_inside, "depth", 0):  # called by parse_args (or for a subparser): it decides
        return _parse_known_args(self, args, namespace)
    try:
        ns, _ = _parse_known_args(self, args, namespace)
    except SystemExit as exc:
        raise ParseExit(exc.code) from None
    raise Parsed(ns)


def run_script(path: str, args: list[str]) -> dict:
    argparse.ArgumentParser.parse_args = _stop_after_parse_args
    argparse.ArgumentParser.parse_known_args = _stop_after_parse_known_args
    saved_argv, saved_path, saved_env = sys.argv, list(sys.path), dict(os.environ)
    err = io.StringIO()
    try:
        sys.argv = [path, *args]
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            runpy.run_path(path, run_name="__main__")
        return {"ok": False, "error": f"{path} ran to its end without parsing its arguments"}
    except Parsed as parsed:
        return {"ok": True, "error": "", "args": {k: str(v) for k, v in vars(parsed.namespace).items()}}
    except ParseExit as exc:
        if exc.code in (0, None):  # --help
            return {"ok": True, "error": "", "args": {}}
        text = err.getvalue().strip()
        return {"ok": False, "error": text.splitlines()[-1] if text else f"exit {exc.code}"}
    except SystemExit as exc:
        return {"ok": False, "error": f"{path} exited ({exc.code}) without parsing its arguments"}
    except Exception as exc:  # noqa: BLE001 - any failure of the script is the answer
        return {"ok": False, "error": f"{type(exc).__name__}: {exc}"}
    finally:
        argparse.ArgumentParser.parse_args = _parse_args
        argparse.ArgumentParser.parse_known_args = _parse_known_args
        sys.argv, sys.path[:] = saved_argv, saved_path
        os.environ.clear()
        os.environ.update(saved_env)


def run_pytest(args: list[str], root: str) -> dict:
    import pytest

    with tempfile.TemporaryDirectory() as empty:
        out = io.StringIO()
        # the docs' options, then: collect an empty folder, no xdist workers, the project's configuration
        argv = [*args, "-n", "0", "--collect-only", "-q", "-p", "no:cacheprovider", "--rootdir", root,
                "-c", os.path.join(root, "pyproject.toml"), empty]
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            code = pytest.main(argv)
    ok = int(code) in (0, 5)  # 5: no tests collected
    return {"ok": ok, "error": "" if ok else out.getvalue().strip()[-400:], "args": {}}


def main() -> int:
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    os.chdir(root)
    results = []
    for job in json.load(sys.stdin):
        results.append(run_script(job[1], job[2]) if job[0] == "script" else run_pytest(job[1], root))
    json.dump(results, sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
