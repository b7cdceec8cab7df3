"""``gazeintent bench chain``: typed-bus hops against raw Zenoh hops, measured side by side."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from gazeintent.bench_chain import run_chain, tail_verdict

__all__ = ["bench_chain", "register"]


def bench_chain(
    hops: Annotated[
        int, typer.Option("--hops", min=1, max=10, help="Re-publishing stages in the chain.")
    ] = 3,
    rates: Annotated[str, typer.Option("--rates", help="Comma-separated source rates in Hz.")] = "75,1200",
    duration: Annotated[
        float, typer.Option("--duration", min=0.5, help="Seconds per rate and chain kind.")
    ] = 5.0,
    p99_target_us: Annotated[
        float | None, typer.Option("--p99-target-us", help="Judge the typed p99 against this target (µs).")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Latency of a chain of re-publishing stages on the typed bus, with raw Zenoh as the reference.

    Both chains run in this process on one Zenoh session with the same hops and payload size, one
    after the other at each rate, so the machine's stalls hit both. Latencies are source publish →
    sink arrival, in µs (p50, p90, p99, max) with messages lost.
    """
    try:
        rates_hz = tuple(float(r) for r in rates.split(",") if r.strip())
    except ValueError:
        typer.echo(f"error: --rates {rates!r}: expected numbers like 75,1200", err=True)
        raise typer.Exit(2) from None
    result = run_chain(hops=hops, rates_hz=rates_hz, duration_s=duration)
    if p99_target_us is not None:
        for run in result["runs"]:  # type: ignore[attr-defined]
            run["p99_target_us"] = p99_target_us
            run["p99_met_by"] = tail_verdict(run["typed"]["p99_us"], run["raw"]["p99_us"], p99_target_us)
    if as_json:
        typer.echo(json.dumps(result))
        return
    for run in result["runs"]:  # type: ignore[attr-defined]
        t, r = run["typed"], run["raw"]
        typer.echo(
            f"{run['rate_hz']:g} Hz, {hops} hops: typed p50 {t['p50_us']:.0f} µs p99 {t['p99_us']:.0f} µs "
            f"(lost {t['lost']}); raw p50 {r['p50_us']:.0f} µs p99 {r['p99_us']:.0f} µs (lost {r['lost']})"
        )


def register(app: typer.Typer, bench: typer.Typer) -> None:
    """Add ``bench chain``."""
    bench.command("chain")(bench_chain)
