"""The one atomic JSON writer of the CLI."""

import json

import pytest

from robosubtask_cli.jsonio import write_json


def test_write_json_is_atomic_and_handles_missing_folders(tmp_path):
    target = tmp_path / "new" / "deeper" / "r.json"
    write_json(target, {"a": [1, 2]})
    assert json.loads(target.read_text()) == {"a": [1, 2]}
    write_json(target, {"a": 3}, indent=1)
    assert json.loads(target.read_text()) == {"a": 3}
    with pytest.raises(FileNotFoundError, match="does not exist"):
        write_json(tmp_path / "missing" / "r.json", {}, make_parents=False)
    with pytest.raises(TypeError):
        write_json(target, {"bad": object()})
    assert json.loads(target.read_text()) == {"a": 3}  # the old report survives a failed write
    assert sorted(p.name for p in target.parent.iterdir()) == ["r.json"]
