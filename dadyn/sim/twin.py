"""A robot's simulated twin: its descriptor with every hydrodynamic figure derived by the rules
of :mod:`dadyn.sim.derive` (or stated in ``robot.toml``'s ``[hydrodynamics]``), simulated like
a built-in robot.

The twin of a robot named ``bigbot`` is the robot ``bigbot-twin`` (its own programs and sensor
seeds, its own cache folder). With ``randomise`` every recording gets its own draw of the
uncertain figures from their ranges, seeded by the recording's plan entry; the ranges and the
figures of each recording go into the dataset's ``dataset.json``. Before anything is simulated
or cached, each set of figures is swum at the top gait: a top speed outside
:data:`~dadyn.sim.derive.TOP_SPEED_BAND` body lengths per second is refused with the figure.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field, model_validator

from dadyn.data.recording import Recording
from dadyn.errors import Issue
from dadyn.folder_robot import TWIN_PREFIX
from dadyn.robot import RobotDescriptor
from dadyn.sim.dataset import TwinFigures, dataset_plan
from dadyn.sim.derive import TOP_SPEED_BAND, DerivedHydro, TwinError, derive_hydro
from dadyn.sim.params import HydroParams
from dadyn.sim.robot import SimulatedRobot, SimulatedRobotConfig

TWIN_SUFFIX = "-twin"
"""Appended to the robot's name: the twin is a robot of its own."""
FIGURE_STREAM = 24
"""Mixed into each recording's seeds for its draw of the figures (independent of its sensors)."""
SPEED_CHECK_SECONDS = 40.0
"""Length of the top-gait run of the speed check [s]."""


def is_twin_ref(ref: str) -> bool:
    """Whether a robot reference names a twin (``twin:ucat``, ``twin:./labs/bigbot``)."""
    return ref.startswith(TWIN_PREFIX)


class TwinConfig(SimulatedRobotConfig):
    """A twin's parameters: a simulated robot's, and whether its figures are drawn."""

    randomise: bool = Field(
        default=False,
        description="draw the uncertain hydrodynamic figures per recording from their ranges",
    )

    @model_validator(mode="after")
    def _simulated(self) -> TwinConfig:
        if self.data_dir is not None:
            raise ValueError(
                f"data_dir={str(self.data_dir)!r}: a twin is simulated; use the robot itself "
                "for its logs"
            )
        return self


@dataclass(frozen=True)
class TwinSpec:
    """What a twin is made of: the renamed descriptor, the derived figures and their origin."""

    descriptor: RobotDescriptor
    derived: DerivedHydro
    source: str


def twin_spec(ref: str) -> TwinSpec:
    """The twin of ``ref`` (``twin:`` optional): a folder's ``robot.toml`` with its
    ``[hydrodynamics]`` table, or a plugin's descriptor alone (its own figures are not used).

    Raises
    ------
    TwinError
        The descriptor lacks what the rules need, or a stated figure is out of range.
    FolderRobotError, PluginError
        As :func:`dadyn.folder_robot.resolve_robot`.
    """
    from dadyn.folder_robot import ROBOT_FILE, FolderRobot, load_hydrodynamics, resolve_robot

    base = ref.removeprefix(TWIN_PREFIX)
    robot = resolve_robot(base)
    descriptor = robot.descriptor()
    if isinstance(robot, FolderRobot):
        source = str(robot.path / ROBOT_FILE)
        stated = load_hydrodynamics(robot.path / ROBOT_FILE)
    else:
        source, stated = f"robot {base!r}", {}
    derived = derive_hydro(descriptor, stated, source=source)
    name = f"{descriptor.name}{TWIN_SUFFIX}"
    twin = descriptor.model_copy(
        update={"name": name, "description": f"twin of {descriptor.name} (dadyn.sim.derive)"}
    )
    return TwinSpec(descriptor=twin, derived=derived, source=source)


def twin_figures(spec: TwinSpec, *, minutes: float, seed: int, randomise: bool) -> TwinFigures:
    """Each recording's figures (nominal, or drawn with ``randomise``) and the metadata."""
    plan = dataset_plan(minutes, seed, robot=spec.descriptor.name)
    per: dict[str, HydroParams] = {}
    for p in plan:
        if randomise:
            rng = np.random.default_rng([p.seed, p.program_seed, FIGURE_STREAM])
            per[p.recording_id] = spec.derived.draw(rng)
        else:
            per[p.recording_id] = spec.derived.nominal()
    metadata: dict[str, Any] = {
        "of": spec.source,
        "randomise": randomise,
        "reynolds": spec.derived.reynolds,
        "ranges": spec.derived.ranges(),
    }
    return TwinFigures(per_recording=per, metadata=metadata)


def top_speed(descriptor: RobotDescriptor, hydro: HydroParams) -> float:
    """Cycle-mean surge speed at the top gait (largest amplitude and frequency) [m/s]."""
    from dadyn.sim.calibrate import steady_speed

    amp = max(f.amplitude_range[1] for f in descriptor.fins)
    freq = max(f.frequency_range[1] for f in descriptor.fins)
    return steady_speed(descriptor, hydro, amp=amp, freq=freq, seconds=SPEED_CHECK_SECONDS)


def check_speeds(spec: TwinSpec, figures: TwinFigures) -> None:
    """Refuse a twin one of whose sets of figures swims outside the plausible band.

    Raises
    ------
    TwinError
        ``<robot.toml>: twin: recording 'train-001': simulated top speed 3.4 BL/s (0.51 m/s)
        is outside the plausible 0.2–3 BL/s; ...``.
    """
    lo, hi = TOP_SPEED_BAND
    length = spec.descriptor.length
    seen: dict[HydroParams, float] = {}
    for rid, hydro in figures.per_recording.items():
        if hydro not in seen:
            seen[hydro] = top_speed(spec.descriptor, hydro) / length
        bl = seen[hydro]
        if not lo <= bl <= hi:
            raise TwinError(
                Issue(
                    spec.source,
                    "twin",
                    f"recording {rid!r}: simulated top speed {bl:.3g} BL/s "
                    f"({bl * length:.3g} m/s) is outside the plausible {lo:g}–{hi:g} BL/s; "
                    "check mass, hull and fins, or state drag_coefficients or "
                    "thrust_coefficient in [hydrodynamics]",
                )
            )


class TwinRobot(SimulatedRobot):
    """The simulated twin of a robot (:func:`twin_spec`), built by the robot resolver for a
    ``twin:REF`` reference; not an entry point."""

    name = "twin"
    Config = TwinConfig

    def __init__(self, config: TwinConfig | None = None, *, ref: str) -> None:
        super().__init__(config)
        self.config: TwinConfig
        self.spec = twin_spec(ref)

    def descriptor(self) -> RobotDescriptor:
        return self.spec.descriptor

    def hydrodynamics(self) -> HydroParams:
        return self.spec.derived.nominal()

    def figures(self, *, minutes: float, seed: int) -> TwinFigures:
        """Each recording's figures for a dataset of ``minutes`` and ``seed``, speed-checked."""
        figures = twin_figures(
            self.spec, minutes=minutes, seed=seed, randomise=self.config.randomise
        )
        check_speeds(self.spec, figures)
        return figures

    def recordings(self) -> list[Recording]:
        """The twin's (cached) simulated dataset; a twin that swims implausibly is refused
        before anything is simulated or cached."""
        from dadyn.sim.dataset import default_dataset

        c = self.config
        return default_dataset(
            self.descriptor(),
            self.hydrodynamics(),
            seed=c.seed,
            minutes=c.minutes,
            cache_dir=Path(c.cache_dir) if c.cache_dir is not None else None,
            settings=self.sim_settings(),
            twin=self.figures(minutes=c.minutes, seed=c.seed),
            splits=c.splits(),
        )
