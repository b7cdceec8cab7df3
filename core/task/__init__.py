"""The block-copy task of the paper: layout, rules, candidate sets (not a plugin)."""

from gazeintent.task.candidates import candidates, pick_candidates, place_candidates

__all__ = ["candidates", "pick_candidates", "place_candidates"]
