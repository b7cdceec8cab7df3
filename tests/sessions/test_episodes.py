"""Episodes and candidate sets derived from the start state and the events."""

from __future__ import annotations

from itertools import pairwise

from predictor_sessions import make_session

from gazeintent.sessions import SessionEvent, candidate_timeline, episodes


def test_each_pick_and_place_is_an_episode_with_its_candidates() -> None:
    s = make_session(7, n_episodes=3)
    eps = episodes(s)
    assert [e.phase for e in eps] == ["pick", "place"] * 3
    by_id = {o.id: o for o in s.objects}
    first = eps[0]
    assert set(first.candidates) == {o.id for o in s.objects if o.role == "stock"}
    place = eps[1]
    kind = by_id[place.held].kind if place.held else -1
    assert set(place.candidates) == {
        o.id for o in s.objects if o.role == "target" and o.state == "open" and o.kind == kind
    }
    assert eps[2].chosen not in eps[2].candidates or eps[2].chosen != first.chosen
    assert first.chosen not in eps[2].candidates  # a used piece is no longer a candidate
    assert eps[1].t_start_s == eps[0].t_action_s


def test_a_reject_returns_the_piece_to_the_stock() -> None:
    s = make_session(8, n_episodes=1)
    pick, place = s.events
    events = (
        pick,
        SessionEvent(t_s=place.t_s, action="reject", object=place.object, piece=place.piece),
        SessionEvent(t_s=place.t_s + 1, action="pick", object=pick.object, piece=pick.object),
    )
    s2 = type(s)(**{**s.__dict__, "events": events})
    eps = episodes(s2)
    assert [e.outcome for e in eps] == ["pick", "reject", "pick"]
    assert pick.object in eps[2].candidates


def test_candidate_timeline_covers_the_session() -> None:
    s = make_session(9, n_episodes=2)
    spans = candidate_timeline(s)
    assert len(spans) == len(s.events) + 1
    assert [sp.phase for sp in spans[:4]] == ["pick", "place", "pick", "place"]
    assert spans[0].t_from_s == s.gaze_t_s[0]
    assert spans[-1].t_to_s == s.gaze_t_s[-1]
    assert all(a.t_to_s == b.t_from_s for a, b in pairwise(spans))
