"""The paper's numbers each carry the sentence they come from, and the sentence says the number."""

from __future__ import annotations

import re

from gazeintent import paper


def _constants() -> dict[str, object]:
    return {name: getattr(paper, name) for name in paper.__all__ if name != "SOURCES"}


def test_every_constant_has_its_sentence_and_no_sentence_is_orphaned() -> None:
    assert set(paper.SOURCES) == set(_constants())


def _numbers(value: object) -> list[float]:
    if isinstance(value, dict):
        return [float(k) for k in value] + [float(v) for v in value.values()]
    if isinstance(value, tuple):
        return [float(v) for v in value]
    assert isinstance(value, int | float)
    return [float(value)]


def test_each_sentence_states_its_numbers() -> None:
    derived = {
        "SURFACE_MM",
        "PER_KIND",
        "TRIALS_PER_PARTICIPANT",
        "WINDOW_STEP_S",
        "VALIDATION_PARTICIPANTS",
        "HARD_CASE_PICK_CANDIDATES",
    }
    for name, value in _constants().items():
        if name in derived:
            continue
        sentence = paper.SOURCES[name]
        stated = {float(x) for x in re.findall(r"(?:(?<!\d)-)?\d+(?:\.\d+)?", sentence)}
        for number in _numbers(value):
            as_percent = round(number * 100, 2)
            assert number in stated or as_percent in stated, (
                f"{name}={number} is not in its sentence: {sentence}"
            )


def test_counts_are_consistent() -> None:
    assert paper.KINDS * paper.PER_KIND == paper.PATTERN_PIECES
    assert paper.PATTERN_PIECES - paper.PRE_COMPLETED == paper.TO_COMPLETE
    assert round(paper.WINDOW_S * paper.RATE_HZ) == paper.WINDOW_SAMPLES
    # 16 participants × 3 trials × 19 pieces = 912: the paper counts one episode per pick-place cycle
    assert paper.N_PARTICIPANTS * paper.TRIALS_PER_PARTICIPANT * paper.TO_COMPLETE == paper.EPISODES
