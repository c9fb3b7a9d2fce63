"""A data-folder robot: a folder with ``robot.toml`` (the descriptor) and canonical recordings,
usable wherever a robot plugin name is (``dadyn run --source ./labs/bigbot``).

``robot.toml`` holds the :class:`~dadyn.robot.RobotDescriptor` fields (``name`` defaults to
the folder's name), optionally a ``[hydrodynamics]`` table of figures for the robot's
simulated twin (:mod:`dadyn.sim.derive`) and, optionally, a ``[features]`` table that gives the
recordings canonical columns they lack, so that two robots with different fin layouts can share
one feature set::

    [features]
    fin3_amp = 0.0            # a constant
    fin3_offset = "fin1_offset"   # a copy of another column

A robot reference is a *path* when it contains a path separator or starts with ``.``, or when
it names an existing folder that is not also an installed plugin's name; otherwise it is a
plugin name (see :func:`is_robot_path`).
"""

from __future__ import annotations

import difflib
import json
import math
import os
import tomllib
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pydantic import Field, ValidationError

from dadyn.data.recording import Recording
from dadyn.data.schema import FIN_FREQ_COLUMN, column_role, known_columns, parse_fin_column
from dadyn.data.validate import RecordingError, validate_table
from dadyn.errors import DadynError, Issue, validation_issues, validation_message
from dadyn.names import name_issue
from dadyn.plugin import PluginConfig
from dadyn.registry import PluginConfigError, PluginError, registry
from dadyn.robot import Robot, RobotDescriptor

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "ROBOT_FILE",
    "FolderRobot",
    "FolderRobotConfig",
    "FolderRobotError",
    "check_feature_sets",
    "descriptor_to_toml",
    "folder_robot",
    "is_robot_path",
    "load_hydrodynamics",
    "load_robot_file",
    "resolve_robot",
    "robot_label",
    "validate_robot_params",
]

ROBOT_FILE = "robot.toml"
TWIN_PREFIX = "twin:"
"""``twin:REF`` names the simulated twin of the robot ``REF`` (:mod:`dadyn.sim.twin`)."""
Features = dict[str, float | str]


class FolderRobotError(PluginError, DadynError):
    """A robot folder that is missing, has no ``robot.toml``, or whose ``robot.toml`` is bad."""


def _features(raw: object, source: str) -> tuple[Features, list[Issue]]:
    if not isinstance(raw, dict):
        return {}, [Issue(source, "features", "must be a table of column = value")]
    issues = []
    vocabulary = known_columns(8)
    out: Features = {}
    for key, value in raw.items():
        where = f"features.{key}"
        if column_role(key) is None or key == "time":
            issues.append(Issue(source, where, f"{key!r} is not a canonical column"))
            continue
        if isinstance(value, bool) or not isinstance(value, int | float | str):
            issues.append(
                Issue(source, where, "give a number (a constant) or a column name (a copy)")
            )
        elif isinstance(value, str) and column_role(value) is None:
            close = difflib.get_close_matches(value, vocabulary, n=1, cutoff=0.6)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            issues.append(Issue(source, where, f"{value!r} is not a canonical column{hint}"))
        elif not isinstance(value, str) and not math.isfinite(value):
            issues.append(Issue(source, where, f"{value!r} is not a finite number"))
        else:
            out[key] = value if isinstance(value, str) else float(value)
    return out, issues


def load_robot_file(path: Path | str) -> tuple[RobotDescriptor, Features]:
    """Read ``robot.toml``: the descriptor, and the ``[features]`` table (empty if absent).

    Raises
    ------
    FolderRobotError
        The file is missing, not TOML, or a field is invalid; one line per problem, located by
        key path: ``labs/bigbot/robot.toml: fins[1].area: Input should be greater than 0
        (got -0.01)``.
    """
    path = Path(path)
    source = str(path)
    try:
        data: dict[str, Any] = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise FolderRobotError(
            [Issue(source, None, f"cannot read the robot file: {exc.strerror}")]
        ) from exc
    except tomllib.TOMLDecodeError as exc:
        raise FolderRobotError([Issue(source, None, f"not valid TOML: {exc}")]) from exc
    features, issues = _features(data.pop("features", {}), source)
    if not isinstance(data.pop("hydrodynamics", {}), dict):
        issues.append(Issue(source, "hydrodynamics", "must be a table of figure = value"))
    where = "name" if "name" in data else "name (the folder's; robot.toml sets none)"
    data.setdefault("name", path.parent.resolve().name)
    name = data["name"]
    unsafe = name_issue("robot name", name, source, where) if isinstance(name, str) else None
    issues = issues if unsafe is None else [unsafe, *issues]
    try:
        descriptor = RobotDescriptor.model_validate(data)
    except ValidationError as exc:
        issues = validation_issues(exc, source, RobotDescriptor) + issues
        raise FolderRobotError(issues) from exc
    if issues:
        raise FolderRobotError(issues)
    return descriptor, features


def load_hydrodynamics(path: Path | str) -> dict[str, Any]:
    """The ``[hydrodynamics]`` table of a ``robot.toml`` (empty if absent): figures that
    override the ones its twin's rules derive (:mod:`dadyn.sim.derive`, which checks them).
    Call after :func:`load_robot_file` has accepted the file."""
    data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    table = data.get("hydrodynamics", {})
    return dict(table) if isinstance(table, dict) else {}


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    return "[" + ", ".join(_toml_value(v) for v in value) + "]"


def _is_tables(value: Any) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def _emit(table: dict[str, Any], prefix: list[str], lines: list[str]) -> None:
    for key, value in table.items():
        if value is not None and not isinstance(value, dict) and not _is_tables(value):
            lines.append(f"{key} = {_toml_value(value)}")
    for key, value in table.items():
        name = ".".join([*prefix, key])
        if isinstance(value, dict):
            if any(not isinstance(v, dict) and not _is_tables(v) for v in value.values()):
                lines += ["", f"[{name}]"]
            _emit(value, [*prefix, key], lines)
        elif _is_tables(value):
            for item in value:
                lines += ["", f"[[{name}]]"]
                _emit(item, [*prefix, key], lines)


def descriptor_to_toml(descriptor: RobotDescriptor, features: Features | None = None) -> str:
    """``robot.toml`` text for a descriptor (and a ``[features]`` table), e.g. to start a
    data-folder robot from a built-in robot's figures."""
    data = descriptor.model_dump(mode="json")
    if features:
        data["features"] = dict(features)
    lines: list[str] = []
    _emit(data, [], lines)
    return "\n".join(lines).lstrip("\n") + "\n"


class FolderRobotConfig(PluginConfig):
    """Parameters of a data-folder robot."""

    recordings: Path = Field(
        default=Path("."), description="folder of the recordings, relative to the robot folder"
    )


class FolderRobot(Robot):
    """A robot described by ``<folder>/robot.toml`` whose recordings lie in the folder.

    Not registered as an entry point: :func:`resolve_robot` builds one for a path.
    """

    name = "folder"
    Config = FolderRobotConfig

    def __init__(self, config: FolderRobotConfig | None = None, *, path: Path | str) -> None:
        self.config = config if config is not None else FolderRobotConfig()
        self.path = Path(path)
        shown = str(path)
        if not self.path.is_dir():
            what = "is not a folder" if self.path.exists() else "folder not found"
            raise FolderRobotError([Issue(shown, None, f"robot {what}")])
        toml = self.path / ROBOT_FILE
        if not toml.is_file():
            raise FolderRobotError(
                Issue(
                    shown,
                    None,
                    f"not a robot folder: it has no {ROBOT_FILE} (the robot's descriptor)",
                )
            )
        self._descriptor, self.features = load_robot_file(toml)

    def descriptor(self) -> RobotDescriptor:
        return self._descriptor

    def recordings(self) -> list[Recording]:
        """The folder's recordings, checked against the descriptor, with ``[features]`` added."""
        from dadyn.data.io import read_recording_folder

        folder = self.path / self.config.recordings
        recordings = read_recording_folder(
            folder, descriptor=self._descriptor, robot_source=str(self.path / ROBOT_FILE)
        )
        return [self._with_features(r, folder) for r in recordings]

    def _with_features(self, recording: Recording, folder: Path) -> Recording:
        if not self.features:
            return recording
        table = recording.table.copy()
        source = str(folder / f"{recording.recording_id}")
        robot_file = str(self.path / ROBOT_FILE)
        issues = []
        for column, value in self.features.items():
            where = f"features.{column}"
            rid = recording.recording_id
            if column in table.columns:
                issues.append(Issue(robot_file, where, f"the recording {rid!r} has it already"))
            elif isinstance(value, str) and value not in table.columns:
                issues.append(
                    Issue(robot_file, where, f"the recording {rid!r} has no column {value!r}")
                )
            else:
                table[column] = table[value] if isinstance(value, str) else value
        if issues:
            raise FolderRobotError(issues)
        problems = validate_table(table, source=f"{source} with [features]")
        if problems:
            raise RecordingError(problems)
        self._check_feature_ranges(table, recording.recording_id)
        return Recording(meta=recording.meta, table=table)

    def _check_feature_ranges(self, table: pd.DataFrame, rid: str) -> None:
        """The range checks of the columns ``[features]`` gave: errors raise, warnings are
        issued as :class:`~dadyn.data.ranges.RangeWarning`."""
        from dadyn.data.ranges import RangeWarning, check_table

        robot_file = str(self.path / ROBOT_FILE)
        found = check_table(
            table[list(self.features)], source=robot_file, descriptor=self._descriptor
        )
        errors, warned = (
            [
                Issue(robot_file, f"features.{i.column}", f"recording {rid!r}: {i.message}")
                for i in kind
            ]
            for kind in (found.errors, found.warnings)
        )
        for issue in warned:
            warnings.warn(str(issue), RangeWarning, stacklevel=3)
        if errors:
            raise FolderRobotError(errors)


def folder_robot(folder: Path | str) -> FolderRobot | None:
    """The data-folder robot of a folder that holds ``robot.toml``, else ``None``.

    Raises
    ------
    FolderRobotError
        The folder's ``robot.toml`` is invalid.
    """
    folder = Path(folder)
    if not (folder / ROBOT_FILE).is_file():
        return None
    ref = str(folder) if is_robot_path(str(folder)) else os.path.join(".", folder)
    robot = resolve_robot(ref)
    assert isinstance(robot, FolderRobot)
    return robot


def is_robot_path(ref: str) -> bool:
    """Whether a robot reference names a folder rather than a plugin.

    A path contains a path separator or starts with ``.``; a bare name is a folder when such
    a folder exists and no installed plugin has that name, or when it has ``robot.toml`` and
    neither does any plugin (see :func:`resolve_robot` for the clash).
    """
    if ref.startswith(TWIN_PREFIX):
        return False
    if os.sep in ref or "/" in ref or (os.altsep and os.altsep in ref) or ref.startswith("."):
        return True
    return Path(ref).is_dir() and ref not in registry("robots").names()


def _twin(ref: str, params: Mapping[str, Any] | None, loc: str = "robot") -> Robot:
    """The simulated twin ``twin:REF`` (:mod:`dadyn.sim.twin`) with its parameters validated."""
    from dadyn.sim.twin import TwinConfig, TwinRobot

    try:
        config = TwinConfig.model_validate(dict(params or {}))
    except ValidationError as exc:
        what = f"invalid parameters for the twin {ref!r}"
        raise PluginConfigError(validation_message(exc, what, prefix=f"{loc}.params")) from exc
    return TwinRobot(config, ref=ref)


def _clash(ref: str) -> None:
    if (
        not is_robot_path(ref)
        and (Path(ref) / ROBOT_FILE).is_file()
        and ref in registry("robots").names()
    ):
        raise FolderRobotError(
            f"{ref!r} names both an installed robot plugin and the robot folder ./{ref}; "
            f"write ./{ref} for the folder"
        )


def resolve_robot(ref: str, params: Mapping[str, Any] | None = None) -> Robot:
    """The robot a reference names: a robot's simulated twin for ``twin:REF``, a data-folder
    robot for a path, else a plugin.

    Parameters
    ----------
    ref
        A plugin name (``ucat``), a robot folder (``./labs/bigbot``, ``labs/bigbot``) or the
        twin of either (``twin:microcat``, ``twin:./labs/bigbot``; :mod:`dadyn.sim.twin`).
    params
        The robot's parameters (validated against its ``Config``).

    Raises
    ------
    FolderRobotError
        The folder is missing, has no ``robot.toml``, its ``robot.toml`` is invalid, or a bare
        name is both a plugin and a robot folder.
    PluginError
        As :meth:`dadyn.registry.Registry.create` for a plugin name.
    TwinError
        A twin whose descriptor or ``[hydrodynamics]`` the rules refuse.
    """
    if ref.startswith(TWIN_PREFIX):
        return _twin(ref, params)
    _clash(ref)
    if is_robot_path(ref):
        config = validate_robot_params(ref, params)
        assert isinstance(config, FolderRobotConfig)
        return FolderRobot(config, path=ref)
    return registry("robots").create(ref, params)


def validate_robot_params(
    ref: str, params: Mapping[str, Any] | None = None, *, loc: str = "robot"
) -> PluginConfig:
    """Validate a robot's parameters; for a folder, also check that the folder loads.

    The drop-in for ``registry("robots").validate_params(ref, params, loc=loc)`` that
    accepts robot folders: errors are located as ``<loc>.params.<field>``.
    """
    if ref.startswith(TWIN_PREFIX):
        return _twin(ref, params, loc).config  # type: ignore[attr-defined, no-any-return]
    _clash(ref)
    if not is_robot_path(ref):
        return registry("robots").validate_params(ref, params, loc=loc)
    try:
        config = FolderRobotConfig.model_validate(dict(params or {}))
    except ValidationError as exc:
        what = f"invalid parameters for robot folder {ref!r}"
        raise PluginConfigError(validation_message(exc, what, prefix=f"{loc}.params")) from exc
    FolderRobot(config, path=ref)
    return config


def robot_label(ref: str, robot: Robot | None = None) -> str:
    """A robot's display name: a plugin's name (its descriptor's where its parameters rename
    it ``<name>@...``, as a scaled copy ``ucat@0.5``), or a folder robot's or twin's
    descriptor name (``microcat-twin``)."""
    if ref.startswith(TWIN_PREFIX):
        return (robot or _twin(ref, None)).descriptor().name
    if isinstance(robot, FolderRobot):
        return robot.descriptor().name
    if robot is None and is_robot_path(ref):
        return FolderRobot(path=ref).descriptor().name
    if robot is not None and robot.descriptor().name.startswith(f"{ref}@"):
        return robot.descriptor().name
    return ref


def _feature_columns(recordings: list[Recording]) -> set[str]:
    return {
        str(c)
        for r in recordings
        for c in r.table.columns
        if parse_fin_column(str(c)) is not None or c == FIN_FREQ_COLUMN
    }


def _is_freq(column: str) -> bool:
    return column == FIN_FREQ_COLUMN or column.endswith("_freq")


def _advice(name: str, robot: Robot | None, lacking: list[str]) -> str:
    example = lacking[0]
    if isinstance(robot, FolderRobot):
        return (
            f"map them for {name!r} in the [features] table of {robot.path / ROBOT_FILE}, "
            f'e.g. {example} = 0.0 (a constant) or {example} = "fin1_{example.split("_")[-1]}" '
            "(a copy of another column)"
        )
    return (
        f"map them onto one fin layout for {name!r} (a robot folder maps them in the "
        f"[features] table of its {ROBOT_FILE})"
    )


def check_feature_sets(
    source: list[Recording],
    target: list[Recording],
    *,
    source_name: str,
    target_name: str,
    source_robot: Robot | None = None,
    target_robot: Robot | None = None,
) -> None:
    """Refuse two robots whose fin and frequency columns differ, saying which to map where.

    Raises
    ------
    DadynError
        ``robots 'bigbot' and 'smallbot' have different features: only 'bigbot' has
        fin3_amp, fin3_offset; map them for 'smallbot' in the [features] table of ...``.
    """
    have = {0: _feature_columns(source), 1: _feature_columns(target)}
    if have[0] == have[1]:
        return
    names = {0: source_name, 1: target_name}
    robots = {0: source_robot, 1: target_robot}
    parts = []
    for d, other in ((0, 1), (1, 0)):
        only = sorted((c for c in have[d] - have[other] if not _is_freq(c)), key=_column_order)
        if only:
            advice = _advice(names[other], robots[other], only)
            parts.append(f"only {names[d]!r} has {', '.join(only)}; {advice}")
    freq = {d: sorted((c for c in have[d] if _is_freq(c)), key=_column_order) for d in (0, 1)}
    if freq[0] != freq[1]:
        listed = " and ".join(
            f"{names[d]!r} has {', '.join(freq[d]) or 'no frequency column'}" for d in (0, 1)
        )
        parts.append(
            f"{listed}; give both the same frequency columns (one shared fin_freq, or "
            "fin{i}_freq for every fin), e.g. by importing one robot again with "
            "[columns.fin_freq] in its mapping"
        )
    raise DadynError(
        f"robots {source_name!r} and {target_name!r} have different features: " + ". ".join(parts)
    )


def _column_order(column: str) -> tuple[int, str]:
    parsed = parse_fin_column(column)
    return (parsed[0], parsed[1]) if parsed else (0, column)
