"""The README is a newcomer's hour: short, with the commands to type; its tables live in docs/ (tests/test_docs.py)."""

from __future__ import annotations

from pathlib import Path

from ship_msgs import topics as T

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


def test_the_readme_is_at_most_150_lines():
    assert len(README.splitlines()) <= 150


def test_the_orders_paragraph_says_how_an_order_reaches_the_graph_in_at_most_ten_lines():
    lines = README.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("**Orders.**"))
    end = next(i for i in range(start, len(lines)) if not lines[i].strip())
    paragraph = " ".join(lines[start:end])
    assert end - start <= 10
    for needed in ("/bridge/course_setpoint", "--once", "/console/course_order", "/autopilot/set_course", "plant/rejected_input"):
        assert needed in paragraph


def test_readme_pub_line_uses_the_contract_and_the_command_lines_default_wait():
    line = next(l for l in README.splitlines() if l.startswith("ros2 topic pub"))  # noqa: E741
    assert f"{T.COURSE_SETPOINT.name} {T.COURSE_SETPOINT.type_name}" in line
    assert "--once" in line and " -w" not in line  # one matching subscriber is enough: no order is lost (tests/test_live.py)


def test_the_readme_shows_the_quick_start_and_drives_the_graph_with_ros2():
    for command in ("make run", "make live", "make test", "ros2 topic pub", "ros2 topic echo", "ros2 param set"):
        assert command in README
