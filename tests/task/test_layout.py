"""Layout generation: counts, kinds, states, geometry, seeds, and refusals of impossible grids."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from pydantic import ValidationError

from gazeintent import paper
from gazeintent.task import TaskLayoutParams, generate_layout


def test_the_papers_counts() -> None:
    objects = generate_layout(TaskLayoutParams(), 0)
    targets = [o for o in objects if o.role == "target"]
    stock = [o for o in objects if o.role == "stock"]
    assert len(targets) == paper.PATTERN_PIECES
    assert Counter(o.kind for o in targets) == {k: paper.PER_KIND for k in range(paper.KINDS)}
    assert sum(o.state == "done" for o in targets) == paper.PRE_COMPLETED
    assert len(stock) == paper.TO_COMPLETE
    assert all(o.state == "available" for o in stock)
    # one stock piece for every open location, kind for kind
    assert Counter(o.kind for o in stock) == Counter(o.kind for o in targets if o.state == "open")


def test_ids_orientations_and_geometry() -> None:
    params = TaskLayoutParams()
    objects = generate_layout(params, 5)
    ids = [o.id for o in objects]
    assert ids == [f"s{i:02d}" for i in range(1, 20)] + [f"t{i:02d}" for i in range(1, 25)]
    assert {o.orientation for o in objects} <= {0, 1, 2, 3}
    assert len({o.orientation for o in objects}) > 1
    width, height = params.surface_mm
    for o in objects:
        assert 0 < o.y_mm < height
        if o.role == "stock":
            assert 0 < o.x_mm < params.stock_width_mm
        else:
            assert params.stock_width_mm < o.x_mm < width
    positions = {(o.x_mm, o.y_mm) for o in objects}
    assert len(positions) == len(objects), "no two objects share a place"


def test_same_seed_same_layout_other_seed_other_layout() -> None:
    params = TaskLayoutParams()
    assert generate_layout(params, 11) == generate_layout(params, 11)
    assert generate_layout(params, 11) == generate_layout(params, np.random.default_rng(11))
    assert generate_layout(params, 11) != generate_layout(params, 12)
    fixed = TaskLayoutParams(seed=3)
    assert generate_layout(fixed, 1) == generate_layout(fixed, 2), "params.seed wins"


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"pattern_cols": 5}, "pattern grid"),
        ({"pre_completed": 24}, "pre_completed"),
        ({"stock_cols": 2}, "stock grid"),
        ({"stock_width_mm": 900.0}, "stock_width_mm"),
        ({"pattern_cell_mm": 120.0}, "does not fit"),
        ({"unknown": 1}, "Extra inputs"),
    ],
)
def test_impossible_layouts_are_refused_with_a_reason(change: dict[str, object], words: str) -> None:
    with pytest.raises(ValidationError, match=words):
        TaskLayoutParams.model_validate(change)


def test_other_sizes() -> None:
    params = TaskLayoutParams(
        kinds=2, per_kind=4, pattern_cols=4, pattern_rows=2, pre_completed=1, stock_cols=3, stock_rows=3
    )
    objects = generate_layout(params, 0)
    assert sum(o.role == "target" for o in objects) == 8
    assert sum(o.role == "stock" for o in objects) == 7
