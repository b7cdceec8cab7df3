"""``gazeintent schema DIR`` writes one valid JSON Schema per message."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from gazeintent.cli.main import app
from gazeintent.messages import MESSAGE_TYPES, GazeSample


def test_one_schema_per_message(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["schema", str(tmp_path / "schemas")])
    assert result.exit_code == 0, result.output
    files = sorted((tmp_path / "schemas").glob("*.schema.json"))
    assert [f.name for f in files] == sorted(f"{c.__name__}.schema.json" for c in MESSAGE_TYPES)
    gaze = json.loads((tmp_path / "schemas" / "GazeSample.schema.json").read_text())
    assert gaze["$id"] == GazeSample.SCHEMA
    assert gaze["x-zenoh-encoding"] == "application/json;gazeintent.GazeSample/1"
    assert set(gaze["required"]) >= {"header", "t_device", "t_host", "x_mm", "y_mm", "valid"}
    assert gaze["properties"]["x_mm"]["anyOf"] == [{"type": "number"}, {"type": "null"}]
    header = gaze["$defs"]["Header"]
    assert "schema" in header["properties"] and header["additionalProperties"] is False
