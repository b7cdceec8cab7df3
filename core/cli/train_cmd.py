"""``gazeintent train DATASET --predictor stolzenwald -o model.skops``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import sklearn
import typer

from gazeintent.cli.common import fail, stderr
from gazeintent.learning.default_model import DEFAULT_GRID
from gazeintent.learning.features import LEARNED
from gazeintent.learning.model_file import save_model
from gazeintent.learning.training import HyperGrid, train_model
from gazeintent.progress import progress_bar
from gazeintent.sessions import SessionFormatError, dataset_sha256, load_dataset
from gazeintent.vap import VapParams

__all__ = ["register", "train"]


def _presets(sessions: list[object]) -> list[str]:
    found = set()
    for s in sessions:
        source = getattr(s, "extra", {}).get("source", {})
        found.add(str(source.get("preset", "recorded")) if isinstance(source, dict) else "recorded")
    return sorted(found)


def train(
    dataset: Annotated[Path, typer.Argument(help="Dataset folder (sessions below it, DESIGN §9).")],
    predictor: Annotated[
        str, typer.Option(help="Which model to train: huang or stolzenwald.")
    ] = "stolzenwald",
    output: Annotated[Path, typer.Option("--output", "-o", help="Model file to write (.skops).")] = Path(
        "model.skops"
    ),
    grid: Annotated[
        str, typer.Option(help="Hyperparameter grid: full (3×3 C, gamma) or quick (2×2).")
    ] = "full",
    as_json: Annotated[bool, typer.Option("--json", help="Print the model's metadata as JSON.")] = False,
) -> None:
    """Train a predictor's pick and place SVMs on every episode of DATASET and write a model file.

    C and gamma are chosen by cross-validation grouped by participant; the file stores the dataset
    hash, the parameters, the scikit-learn version and the CV scores.
    """
    if predictor not in LEARNED:
        fail(f"--predictor {predictor!r}: choose one of {', '.join(LEARNED)} (dwell does not learn)")
    if grid not in ("full", "quick"):
        fail(f"--grid {grid!r}: choose full or quick")
    try:
        sessions = load_dataset(dataset)
        digest = dataset_sha256(dataset)
    except SessionFormatError as err:
        fail(str(err))
    hyper = HyperGrid() if grid == "full" else DEFAULT_GRID
    with progress_bar(console=stderr, disable=as_json) as progress:
        task = progress.add_task(f"training {predictor}", total=2)
        started: list[str] = []

        def step(label: str) -> None:
            if started:
                progress.advance(task)
            started.append(label)
            progress.update(task, description=label)

        try:
            model = train_model(
                predictor,
                sessions,
                VapParams(),
                hyper,
                metadata={
                    "dataset": str(dataset),
                    "dataset_sha256": digest,
                    "presets": _presets(list(sessions)),
                    "sklearn": sklearn.__version__,
                },
                progress=step,
            )
        except ValueError as err:
            fail(f"{dataset}: {err}")
        progress.update(task, completed=2)
    save_model(model, output)
    meta = {"model": str(output), "predictor": predictor, **model.metadata}
    if as_json:
        typer.echo(json.dumps(meta))
    else:
        pick, place = model.metadata["pick"], model.metadata["place"]
        typer.echo(
            f"wrote {output}: {predictor} trained on {len(sessions)} sessions "
            f"(pick C={pick['C']:g}, inner-CV top-1 {pick['cv_top1']}; place C={place['C']:g}, "
            f"inner-CV top-1 {place['cv_top1']})"
        )


def register(app: typer.Typer, bench: typer.Typer) -> None:
    """Add ``train``."""
    app.command("train")(train)
