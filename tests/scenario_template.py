"""The small scenario most input and release tests start from, as TOML text with slots.

An 8 m × 6 m room with a table in the middle, regions ``l1`` (top left) and ``l2`` (top right), one
object ``m1`` near the bottom right and the robot at the bottom left.  The slots add entries where a
test needs them: ``extra`` after the known obstacles, ``regions`` after the two regions, ``objects``
after ``m1``, ``tail`` at the end (parameter tables); ``task`` is the LTL formula.  Import it
(``from scenario_template import scenario_toml``) or take the ``scenario_template`` fixture of
``tests/conftest.py``.
"""

from __future__ import annotations

TEMPLATE = """name = "{name}"
[workspace]
boundary = [[0.0, 0.0], [8.0, 0.0], [8.0, 6.0], [0.0, 6.0]]
[[workspace.obstacles]]
name = "table"
vertices = [[3.5, 2.5], [4.5, 2.5], [4.5, 3.5], [3.5, 3.5]]
{extra}
[[regions]]
name = "l1"
vertices = [[0.5, 4.5], [1.7, 4.5], [1.7, 5.5], [0.5, 5.5]]
[[regions]]
name = "l2"
vertices = [[6.3, 4.5], [7.5, 4.5], [7.5, 5.5], [6.3, 5.5]]
{regions}
[[objects]]
name = "m1"
radius = 0.2
position = [6.0, 1.2]
prior_mean = [6.0, 1.2]
prior_cov = [[0.02, 0.0], [0.0, 0.02]]
{objects}
[robot]
start = [1.0, 1.0, 0.0]
radius = 0.25
v_max = 0.5
omega_max = 1.5
sensing_range = 3.0
sigma0 = 0.01
kappa = 0.05
[task]
ltl = "{task}"
{tail}
"""


def scenario_toml(name: str = "qa", task: str = "F(grasp(m1) & F release(m1, l1))", *, extra: str = "",
                  regions: str = "", objects: str = "", tail: str = "") -> str:
    """The template with its slots filled."""
    return TEMPLATE.format(name=name, task=task, extra=extra, regions=regions, objects=objects, tail=tail)
