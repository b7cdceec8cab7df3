"""Feature vectors of the intention models, built from visual attention profile windows.

Per candidate (section "User Intention Model" of the paper):

- F1: the candidate's own VAP window (300 values at the defaults);
- F2 (picks only, ``stolzenwald``): the window of the matching open target — an open target of the
  candidate's kind — with the most attention summed over the window (zeros when none is open).

``huang`` uses F1 for pick and place; ``stolzenwald`` uses F1+F2 for pick and F1 for place. The
same functions serve training, the t_prior sweep (leading batch axis = shifts) and the online
plugins, so offline and online features cannot drift apart.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from gazeintent.sessions import Episode, Session
from gazeintent.vap import ProfileWindows, ResampledGaze, VapParams, end_ticks, profiles, resample

__all__ = [
    "FEATURE_SETS",
    "LEARNED",
    "PREDICTORS",
    "SessionProfile",
    "dwell_probabilities",
    "episode_windows",
    "f2_windows",
    "feature_matrix",
    "session_profile",
]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
Phase = Literal["pick", "place"]

#: Which features each predictor feeds its classifier, per phase.
FEATURE_SETS: dict[str, dict[Phase, tuple[str, ...]]] = {
    "huang": {"pick": ("F1",), "place": ("F1",)},
    "stolzenwald": {"pick": ("F1", "F2"), "place": ("F1",)},
    "dwell": {"pick": ("F1",), "place": ("F1",)},
}
PREDICTORS: tuple[str, ...] = ("huang", "stolzenwald", "dwell")
#: The predictors that learn (an SVM per phase); ``dwell`` sums attention instead.
LEARNED: tuple[str, ...] = ("huang", "stolzenwald")


def f2_windows(target_windows: FloatArray, target_kinds: IntArray, candidate_kinds: IntArray) -> FloatArray:
    """F2 for each candidate: the window of the open target of its kind with the most attention.

    Parameters
    ----------
    target_windows : shape (..., T, W)
        Windows of the open targets (attention in [0, 1]).
    target_kinds : shape (T,)
        Kind of each open target.
    candidate_kinds : shape (k,)
        Kind of each pick candidate.

    Returns
    -------
    shape (..., k, W); all zeros for a candidate whose kind has no open target. Ties go to the first.
    """
    lead = target_windows.shape[:-2]
    w = target_windows.shape[-1]
    k = candidate_kinds.shape[0]
    out = np.zeros((*lead, k, w))
    if target_windows.shape[-2] == 0:
        return out
    sums = target_windows.sum(axis=-1)  # (..., T)
    for kind in np.unique(candidate_kinds):
        mask = target_kinds == kind
        if not mask.any():
            continue
        masked = np.where(mask, sums, -np.inf)
        best = np.argmax(masked, axis=-1)  # (...)
        chosen = np.take_along_axis(target_windows, best[..., None, None], axis=-2)[..., 0, :]  # (..., W)
        out[..., candidate_kinds == kind, :] = chosen[..., None, :]
    return out


@dataclass(frozen=True)
class SessionProfile:
    """A session's attention profile on the model clock, with the object index and kinds."""

    session: Session
    gaze: ResampledGaze
    windows: ProfileWindows  # the attention profile, (n_ticks, m), ready to cut windows from
    column: dict[str, int]
    kinds: IntArray  # (m,)


def session_profile(session: Session, params: VapParams) -> SessionProfile:
    """Resample the session's gaze and compute every object's attention once."""
    gaze = resample(session.gaze_t_s, session.gaze_x_mm, session.gaze_y_mm, session.gaze_valid, params)
    xy = np.array([[o.x_mm, o.y_mm] for o in session.objects], dtype=float)
    column = {o.id: i for i, o in enumerate(session.objects)}
    kinds = np.array([o.kind for o in session.objects], dtype=np.int64)
    return SessionProfile(
        session, gaze, ProfileWindows(profiles(gaze, xy, params), params.n_window), column, kinds
    )


def episode_windows(
    sp: SessionProfile, episode: Episode, t_prior_s: FloatArray, params: VapParams, *, with_f2: bool
) -> FloatArray:
    """Per-candidate features of one episode for every t_prior.

    Parameters
    ----------
    sp : SessionProfile
        The episode's session, profiled.
    episode : Episode
        The pick or place decision.
    t_prior_s : shape (s,)
        Offsets before the action, s; the window ends at the newest tick at or before
        ``t_action - t_prior``.
    params : VapParams
        Window length.
    with_f2 : bool
        Append F2 (pick only).

    Returns
    -------
    shape (s, k, W) for F1, or (s, k, 2W) for F1+F2; k = number of candidates.
    """
    ends = end_ticks(sp.gaze, episode.t_action_s - np.asarray(t_prior_s, dtype=float))
    cols = np.array([sp.column[c] for c in episode.candidates], dtype=np.int64)
    f1 = sp.windows.get(ends, cols)  # (s, k, W)
    if not with_f2:
        return f1
    tcols = np.array([sp.column[t] for t in episode.open_targets], dtype=np.int64)
    tw = sp.windows.get(ends, tcols)  # (s, T, W)
    f2 = f2_windows(tw, sp.kinds[tcols], sp.kinds[cols])
    return np.concatenate([f1, f2], axis=-1)


def feature_matrix(
    profiles_: list[SessionProfile],
    eps: list[Episode],
    params: VapParams,
    *,
    with_f2: bool,
    t_prior_s: float = 0.0,
) -> tuple[FloatArray, IntArray, IntArray]:
    """Training rows: one per candidate of each episode, at one t_prior.

    Returns
    -------
    X : shape (n_rows, W or 2W)
    y : shape (n_rows,), 1 for the chosen candidate, 0 for the others.
    episode_index : shape (n_rows,), index into ``eps`` of each row.
    """
    xs: list[FloatArray] = []
    ys: list[IntArray] = []
    gs: list[IntArray] = []
    t = np.array([t_prior_s])
    for i, ep in enumerate(eps):
        feats = episode_windows(profiles_[ep.session], ep, t, params, with_f2=with_f2)[0]
        xs.append(feats)
        ys.append(np.array([c == ep.chosen for c in ep.candidates], dtype=np.int64))
        gs.append(np.full(len(ep.candidates), i, dtype=np.int64))
    width = params.n_window * (2 if with_f2 else 1)
    if not xs:
        return np.zeros((0, width)), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(gs)


def dwell_probabilities(f1: FloatArray) -> FloatArray:
    """The no-learning floor: attention summed over the window, normalised over the candidates.

    Parameters
    ----------
    f1 : shape (..., k, W)
        F1 windows of the k candidates.

    Returns
    -------
    shape (..., k), summing to 1 over the candidates (uniform when none received attention).
    """
    sums = f1.sum(axis=-1)
    total = sums.sum(axis=-1, keepdims=True)
    k = sums.shape[-1]
    uniform = np.full_like(sums, 1.0 / k) if k else sums
    out: FloatArray = np.where(total > 0, sums / np.where(total > 0, total, 1.0), uniform)
    return out
