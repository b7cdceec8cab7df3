"""The example rigs and Zenoh configs in deploy/ are valid: they load, and the router opens."""

from __future__ import annotations

from pathlib import Path

import pytest
import zenoh
from bus_fixtures import free_port

from gazeintent.bus.session import Bus
from gazeintent.config import BusConfig, load_config

DEPLOY = Path(__file__).parent.parent / "deploy"


@pytest.mark.parametrize("path", sorted(DEPLOY.rglob("*.toml")), ids=lambda p: p.name)
def test_every_rig_config_validates(path: Path) -> None:
    config = load_config(path)
    assert config.run.nodes


def test_default_file_is_the_embedded_default() -> None:
    written = load_config(DEPLOY / "default.toml").model_dump(exclude={"source"})
    embedded = load_config().model_dump(exclude={"source"})
    written["run"].pop("data_dir"), embedded["run"].pop("data_dir")
    assert written == embedded


@pytest.mark.parametrize("path", sorted(DEPLOY.rglob("*.json5")), ids=lambda p: p.name)
def test_zenoh_configs_load(path: Path) -> None:
    assert zenoh.Config.from_file(str(path)) is not None


@pytest.mark.parametrize("name", ["router.json5", "acl.json5"])
def test_router_configs_open_on_loopback(name: str) -> None:
    settings = BusConfig(
        mode="router", zenoh_config=DEPLOY / "zenoh" / name, listen=(f"tcp/127.0.0.1:{free_port()}",)
    )
    with Bus(settings) as bus:
        assert bus.session.info.zid() is not None
