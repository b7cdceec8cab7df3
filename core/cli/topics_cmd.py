"""``gazeintent topics echo|hz KEY``: look at a running system's bus from another process.

Connect with ``--connect tcp/HOST:PORT`` (the running system must listen there, e.g. started with
``--set bus.listen='["tcp/127.0.0.1:7447"]'``), or with the same config file it uses.
"""

from __future__ import annotations

import json
import threading
import time
from typing import Annotated, Any

import numpy as np
import typer

from gazeintent.bus.session import Bus, BusError, Inbox
from gazeintent.bus.topics import TOPICS, topic_for_key
from gazeintent.cli.common import ConfigOpt, SetOpt, fail, load, setup_logging
from gazeintent.messages import Message

__all__ = ["hz", "hz_report", "register"]

topics_app = typer.Typer(
    help="Inspect topics of a running system (echo messages, measure rates).", no_args_is_help=True
)

ConnectOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--connect",
        help="Endpoint of a running system, e.g. tcp/127.0.0.1:7447. Repeatable.",
        show_default=False,
    ),
]
KeyArg = Annotated[
    str, typer.Argument(help=f"Topic key under the namespace: {', '.join(t.key for t in TOPICS)}.")
]


def _open(config: Any, set_: list[str] | None, connect: list[str] | None) -> Bus:
    extra = [f"bus.connect={json.dumps(connect)}"] if connect else []
    cfg = load(config, set_, extra)
    try:
        return Bus(cfg.bus)
    except BusError as err:
        fail(str(err))


def _topic(key: str) -> Any:
    try:
        return topic_for_key(key)
    except KeyError as err:
        fail(str(err.args[0]))


@topics_app.command("echo")
def echo(
    key: KeyArg,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    connect: ConnectOpt = None,
    count: Annotated[
        int | None, typer.Option("--count", "-n", min=1, help="Stop after this many messages.")
    ] = None,
    duration: Annotated[
        float | None, typer.Option("--duration", min=0.0, help="Stop after this many seconds.")
    ] = None,
) -> None:
    """Print every valid message of a topic as one JSON line (invalid ones are counted and logged)."""
    setup_logging("warning")
    topic = _topic(key)
    bus = _open(config, set_, connect)
    inbox = Inbox(bus)
    seen = 0
    stop = threading.Event()

    def on_message(message: Message) -> None:
        nonlocal seen
        seen += 1
        typer.echo(message.model_dump_json())
        if count is not None and seen >= count:
            stop.set()

    bus.subscribe(topic, inbox, on_message)
    deadline = None if duration is None else time.monotonic() + duration
    try:
        while not stop.is_set() and (deadline is None or time.monotonic() < deadline):
            inbox.drain(0.1)
    except KeyboardInterrupt:
        pass
    finally:
        bus.close()


def hz_report(
    arrivals_s: list[float], nominal_hz: float | None, dropped: int, invalid: int
) -> dict[str, Any]:
    """Rate and jitter of arrival times (s).

    :param arrivals_s: receive times, increasing, shape (n,).
    :param nominal_hz: the rate the topic should have; None: take the median interval's rate.
    :returns: ``count``, ``rate_hz``, ``nominal_hz``, interval ``p50/p95/p99_ms``, ``jitter_ms`` (RMS
        deviation of the intervals from the nominal interval), ``dropped`` (gaps in seq), ``invalid``.
    """
    n = len(arrivals_s)
    out: dict[str, Any] = {"count": n, "dropped": dropped, "invalid": invalid}
    if n < 2:
        return {**out, "rate_hz": None, "nominal_hz": nominal_hz, "jitter_ms": None}
    intervals = np.diff(np.asarray(arrivals_s))
    median = float(np.median(intervals))
    nominal = nominal_hz or (1.0 / median if median > 0 else None)
    span = arrivals_s[-1] - arrivals_s[0]
    out.update(
        rate_hz=(n - 1) / span if span > 0 else None,
        nominal_hz=nominal,
        interval_p50_ms=1e3 * median,
        interval_p95_ms=1e3 * float(np.percentile(intervals, 95)),
        interval_p99_ms=1e3 * float(np.percentile(intervals, 99)),
        jitter_ms=None if not nominal else 1e3 * float(np.sqrt(np.mean((intervals - 1.0 / nominal) ** 2))),
    )
    return out


@topics_app.command("hz")
def hz(
    key: KeyArg,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    connect: ConnectOpt = None,
    duration: Annotated[
        float, typer.Option("--duration", min=0.1, help="Measure for this many seconds.")
    ] = 5.0,
    nominal: Annotated[
        float | None, typer.Option("--nominal", help="Expected rate in Hz (default: from the data).")
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print one JSON object at the end instead of lines.")
    ] = False,
) -> None:
    """Measure a topic's rate, its jitter against the nominal rate, and drops seen as gaps in seq."""
    setup_logging("warning")
    topic = _topic(key)
    bus = _open(config, set_, connect)
    inbox = Inbox(bus)
    arrivals: list[float] = []
    bus.subscribe(topic, inbox, lambda m: arrivals.append(time.perf_counter()), fetch_latest=False)
    end = time.monotonic() + duration
    next_line = time.monotonic() + 1.0
    try:
        while time.monotonic() < end:
            inbox.drain(0.05)
            if not as_json and time.monotonic() >= next_line:
                next_line += 1.0
                r = hz_report(arrivals, nominal, bus.dropped.get(topic.key, 0), bus.invalid.get(topic.key, 0))
                rate = "-" if r["rate_hz"] is None else f"{r['rate_hz']:.1f}"
                jitter = "-" if r["jitter_ms"] is None else f"{r['jitter_ms']:.2f}"
                typer.echo(
                    f"{topic.key}: {r['count']} msgs, {rate} Hz, jitter {jitter} ms, dropped {r['dropped']}"
                )
    except KeyboardInterrupt:
        pass
    finally:
        report = hz_report(arrivals, nominal, bus.dropped.get(topic.key, 0), bus.invalid.get(topic.key, 0))
        bus.close()
    report["key"] = topic.key
    if as_json:
        typer.echo(json.dumps(report))
    elif report["count"] == 0:
        typer.echo(
            f"{topic.key}: no messages in {duration:.1f} s (is the system running and reachable?)", err=True
        )
    else:
        typer.echo(json.dumps(report, indent=2))


def register(app: typer.Typer, bench: typer.Typer) -> None:
    """Add the ``topics`` group to the app."""
    app.add_typer(topics_app, name="topics")
