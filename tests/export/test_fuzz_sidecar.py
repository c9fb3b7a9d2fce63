"""Fuzzed export sidecars: a field changed to any JSON value, dropped or added, or the file not
JSON at all, is read as an export's metadata or refused in one line naming the sidecar; a
model file's bytes are checked against the sidecar's hash before any loader reads them."""

from __future__ import annotations

import hashlib
import json
import warnings
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from dadyn.export import NotAnExportError
from dadyn.export.backends import load_backend
from dadyn.export.metadata import (
    ExportMeta,
    UncheckedExportWarning,
    meta_json,
    read_sidecar,
    sidecar_of,
)
from tests.data.fuzzing import FUZZ

MODEL = b"model bytes"


def _valid() -> dict[str, Any]:
    meta = ExportMeta(
        format="onnx",
        model="AE source head",
        robot="microcat",
        input_columns=["gyro_z"],
        input_units=["rad/s"],
        feature_names=["gyro_z"],
        sample_rate=50.0,
        window_length=50,
        scaler="zscore",
        label_scale=(1.0, 1.0, 1.0),
        run_config_hash="0123456789abcdef",
        dadyn_version="0",
        model_sha256=hashlib.sha256(MODEL).hexdigest(),
    )
    return json.loads(meta_json(meta))


_json = st.recursive(
    st.none()
    | st.booleans()
    | st.integers()
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner),
    max_leaves=8,
)
_FIELDS = sorted(_valid())


def _mutated(draw: st.DrawFn) -> str:
    data = _valid()
    how = draw(st.sampled_from(["set", "drop", "add", "text"]))
    if how == "text":
        return draw(st.text(max_size=60))
    if how == "add":
        data[draw(st.text(min_size=1, max_size=8).filter(lambda k: k not in data))] = draw(_json)
    elif how == "drop":
        del data[draw(st.sampled_from(_FIELDS))]
    else:
        data[draw(st.sampled_from(_FIELDS))] = draw(_json)
    return json.dumps(data)


@FUZZ
@given(text=st.composite(_mutated)())
def test_a_fuzzed_sidecar_is_read_or_refused_in_one_line(
    tmp_path_factory: pytest.TempPathFactory, text: str
) -> None:
    model = tmp_path_factory.mktemp("export") / "m.onnx"
    model.write_bytes(MODEL + b" changed")
    sidecar_of(model).write_text(text, encoding="utf-8")
    try:
        meta = read_sidecar(model)
    except NotAnExportError as exc:
        message = str(exc)
        assert "\n" not in message and message.startswith(str(sidecar_of(model))), message
        return
    assert isinstance(meta, ExportMeta)
    with pytest.raises(NotAnExportError) as err, warnings.catch_warnings():
        warnings.simplefilter("ignore", UncheckedExportWarning)
        load_backend(model)
    message = str(err.value)
    assert "\n" not in message and message.startswith(str(model)), message
    if meta.model_sha256 is not None:
        assert "is not the file its sidecar m.onnx.json vouches for" in message


def test_a_sidecar_hash_that_is_not_a_sha256_is_refused(tmp_path: Path) -> None:
    model = tmp_path / "m.onnx"
    model.write_bytes(MODEL)
    data = _valid()
    data["model_sha256"] = "abc"
    sidecar_of(model).write_text(json.dumps(data))
    with pytest.raises(NotAnExportError) as err:
        read_sidecar(model)
    assert str(err.value) == (
        f"{sidecar_of(model)}: model_sha256: String should match pattern '^[0-9a-f]{{64}}$'"
    )


def test_a_key_with_a_newline_is_named_on_one_line(tmp_path: Path) -> None:
    """Found by the fuzzing: an extra key ``"\\n"`` broke the error over two lines."""
    model = tmp_path / "m.onnx"
    data = {**_valid(), "\n": None}
    sidecar_of(model).write_text(json.dumps(data))
    with pytest.raises(NotAnExportError) as err:
        read_sidecar(model)
    assert str(err.value) == f"{sidecar_of(model)}: '\\n': Extra inputs are not permitted"
