"""Schema of a gait-planning task (``envs/tasks/*.yaml``): the MDP of the paper's section 4.4.

A task names a plate and a robot (paths to their own YAML files), fixes the base yaw, says how
start stances and goals are drawn at every reset, whether holes are randomly plugged per
episode, the reward coefficients, the termination rules and the fixed list of evaluation
episodes that every method is scored on. Units: millimetres and radians throughout; the reward
is dimensionless (distances inside it are divided by the plate pitch).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Discriminator, Field, Tag, model_validator

from tubeclimb.config.base import StrictModel, load_model, resolve_path
from tubeclimb.config.plate import PlateConfig

#: Upper bound of every reward coefficient. Rewards are dimensionless and a step's shaping
#: terms are of order one, so 1000 leaves room for any weighting while keeping a step's reward
#: far from overflow (``progress_weight: 1e308`` gave inf - inf = NaN rewards).
REWARD_COEFFICIENT_MAX = 1000.0
#: Largest |row| or |column| of an explicit start hole: far beyond any tube sheet (about 150
#: rows), small enough for the int64 lattice arithmetic.
MAX_HOLE_ADDRESS = 1_000_000
#: Largest search_radius_mm / search_step_mm of the base-motion grid search (points per radius).
MAX_SEARCH_STEPS = 100


class StartGoalConfig(StrictModel):
    """How a reset draws the start stance and the goal (target base position)."""

    distance_mm: tuple[float, float] = Field(
        description="Range [min, max] of the straight start-to-goal distance of the base, mm."
    )
    direction_rad: tuple[float, float] = Field(
        (0.0, 0.0),
        description="Range [min, max] of the start-to-goal direction, measured from the base x "
        "axis (the base yaw), rad; (0, 0) means straight ahead.",
    )
    start_region: tuple[float, float, float, float] | None = Field(
        None,
        description="Rectangle [xmin, ymin, xmax, ymax] in the plate frame (mm) in which the start "
        "base position is drawn; None means the whole plate.",
    )
    max_tries: int = Field(
        2000,
        gt=0,
        le=1_000_000,
        description="Draws before a reset gives up (a start stance or goal that cannot stand is "
        "redrawn); with random plugging, draws per plugging before the plugging is redrawn.",
    )

    @model_validator(mode="after")
    def _ranges_ordered(self) -> StartGoalConfig:
        lo, hi = self.distance_mm
        if not 0.0 < lo <= hi:
            raise ValueError("distance_mm must be [min, max] with 0 < min <= max (mm)")
        if self.direction_rad[0] > self.direction_rad[1]:
            raise ValueError("direction_rad must be [min, max] with min <= max (rad)")
        if self.start_region is not None:
            x0, y0, x1, y1 = self.start_region
            if not (x0 < x1 and y0 < y1):
                raise ValueError("start_region must be [xmin, ymin, xmax, ymax], min < max (mm)")
        return self


class PluggingConfig(StrictModel):
    """Random plugging regenerated at every reset (the paper's random obstacles).

    The episode's plugging seed is drawn from the reset's generator (and stored in the fixed
    evaluation cases), so an episode is reproducible from its seed alone.
    """

    fraction: float = Field(ge=0.0, lt=1.0, description="Share of the plate's holes plugged (0-1).")
    mode: Literal["uniform", "clustered", "periphery"] = Field(
        "uniform",
        description="uniform: independent holes; clustered: blobs around random centres; "
        "periphery: concentrated near the tube-field edge and the divider lane.",
    )
    n_clusters: int | None = Field(
        None, ge=1, description="clustered: number of centres (default one per 15 plugged holes)."
    )
    cluster_radius_mm: float | None = Field(
        None, gt=0.0, description="clustered: Gaussian spread around a centre, mm."
    )
    edge_scale_mm: float | None = Field(
        None, gt=0.0, description="periphery: decay length of the weight from edge and lane, mm."
    )
    max_redraws: int = Field(
        20,
        ge=0,
        le=1000,
        description="A random plugging that leaves no start and goal within start_goal.max_tries "
        "draws is replaced by a new one, at most this many times per reset; then the reset fails "
        "with a one-line error (the fraction is too high for this plate).",
    )


class RewardConfig(StrictModel):
    """Coefficients of the reward (dimensionless; see tubeclimb.env.reward for the formula).

    r = -step_penalty + progress_weight * d / d_max - centroid_base_weight * l_cb / pitch
        - centroid_line_weight * l_cl / pitch  (+ success_reward on success,
        - failure_penalty on oscillation or stuck, - invalid_action_penalty on an invalid action)
    The first four terms are the paper's three parts; set the terminal terms to 0 to get exactly
    the paper's reward. Every coefficient lies in [0, REWARD_COEFFICIENT_MAX].
    """

    step_penalty: float = Field(
        0.1, ge=0.0, le=REWARD_COEFFICIENT_MAX, description="Subtracted at every step (>= 0)."
    )
    progress_weight: float = Field(
        1.0,
        ge=0.0,
        le=REWARD_COEFFICIENT_MAX,
        description="Weight of the normalised foot progress d / d_max (in [-1, 1]).",
    )
    centroid_base_weight: float = Field(
        0.05,
        ge=0.0,
        le=REWARD_COEFFICIENT_MAX,
        description="Penalty per pitch of distance between the support-triangle centroid and the "
        "base centre (>= 0; subtracted).",
    )
    centroid_line_weight: float = Field(
        0.05,
        ge=0.0,
        le=REWARD_COEFFICIENT_MAX,
        description="Penalty per pitch of distance between the support-triangle centroid and the "
        "straight start-goal line (>= 0; subtracted).",
    )
    success_reward: float = Field(
        0.0,
        ge=0.0,
        le=REWARD_COEFFICIENT_MAX,
        description="Added on the step that reaches the goal.",
    )
    failure_penalty: float = Field(
        0.0,
        ge=0.0,
        le=REWARD_COEFFICIENT_MAX,
        description="Subtracted on a failure (oscillation, stuck).",
    )
    invalid_action_penalty: float = Field(
        1.0,
        ge=0.0,
        le=REWARD_COEFFICIENT_MAX,
        description="Subtracted when an unmasked agent picks a foot-point that is not landable; "
        "the episode then ends (terminated, reason 'invalid_action').",
    )


class TerminationConfig(StrictModel):
    """When an episode ends (see tubeclimb.env.termination)."""

    success_tolerance_mm: float = Field(
        gt=0.0, description="Success when the base is this close to the goal, mm."
    )
    max_steps: int = Field(
        gt=0, le=10_000_000, description="Truncation after this many foot moves."
    )
    oscillation_window: int = Field(
        8,
        ge=2,
        le=100_000,
        description="W, steps: failure when the base came less than oscillation_min_progress_mm "
        "closer to the goal over the last W steps.",
    )
    oscillation_min_progress_mm: float = Field(
        10.0, ge=0.0, description="Epsilon of the base-oscillation test, mm."
    )
    swing_backtrack: bool = Field(
        True,
        description="Failure when the swing foot lands in the hole it left on its previous move "
        "(A -> B -> A).",
    )


class BaseMotionConfig(StrictModel):
    """Parameters of the base motion planner run after every landing (paper section 4.2)."""

    search_radius_mm: float = Field(
        20.0, gt=0.0, description="Radius of the local search around the desired base position, mm."
    )
    search_step_mm: float = Field(
        4.0,
        gt=0.0,
        description="Grid step of that local search, mm; at least search_radius_mm / "
        f"{MAX_SEARCH_STEPS} (the grid has at most (2 * {MAX_SEARCH_STEPS} + 1)^2 points).",
    )
    trajectory_step_mm: float = Field(
        5.0,
        ge=0.5,
        description="Spacing of the checked samples along the base trajectory, mm (>= 0.5: "
        "finer than the toe's clearance in its hole gains nothing and costs a check per sample).",
    )
    margin_mm: float = Field(
        0.0,
        ge=0.0,
        description="Shrink of the support feet's bounding rectangle before the KKT problem, mm.",
    )
    max_offset_mm: float | None = Field(
        27.0,
        gt=0.0,
        description="The base target stays within this distance (heading-frame square) of the "
        "centre of the four feet, mm, so every leg keeps room for its next move; None: no limit.",
    )
    near_goal_mm: float = Field(
        110.0,
        gt=0.0,
        description="Within this distance of the goal the base heads for the goal itself; "
        "farther, for the goal's direction rounded to direction_bins headings, mm.",
    )
    direction_bins: int = Field(
        64,
        ge=8,
        le=4096,
        description="Headings a distant goal's direction is rounded to (full turn).",
    )

    @model_validator(mode="after")
    def _search_grid_bounded(self) -> BaseMotionConfig:
        if self.search_radius_mm / self.search_step_mm > MAX_SEARCH_STEPS:
            raise ValueError(
                f"search_step_mm {self.search_step_mm:g} gives a search grid of more than "
                f"{MAX_SEARCH_STEPS} steps per radius (allowed: search_step_mm >= "
                f"search_radius_mm / {MAX_SEARCH_STEPS} = "
                f"{self.search_radius_mm / MAX_SEARCH_STEPS:g} mm)"
            )
        return self


LegName = Literal["lf", "rf", "rb", "lb"]
HoleAddress = Annotated[int, Field(ge=-MAX_HOLE_ADDRESS, le=MAX_HOLE_ADDRESS)]


class EvalEpisodeConfig(StrictModel):
    """One fixed evaluation case: start base position, goal, plugging seed, optional start holes.

    ``feet`` lets an inspection engineer start from the stance the robot really stands in (as
    read off the plugging map's row/column addresses) instead of the holes nearest the nominal
    feet around ``start``.
    """

    start: tuple[float, float] = Field(description="Start base position in the plate frame, mm.")
    goal: tuple[float, float] = Field(description="Goal (target base position), plate frame, mm.")
    plugging_seed: int | None = Field(
        None,
        ge=0,
        description="Seed of the random plugging of this case (ignored without plugging).",
    )
    feet: dict[LegName, tuple[HoleAddress, HoleAddress]] | None = Field(
        None,
        description="Start hole (row, column) of each leg lf, rf, rb, lb; None: the holes nearest "
        "the nominal feet around start. Each must be a free hole (not plugged, not in a keep-out).",
    )

    @model_validator(mode="after")
    def _all_four_feet(self) -> EvalEpisodeConfig:
        if self.feet is not None and len(self.feet) != 4:
            missing = [leg for leg in ("lf", "rf", "rb", "lb") if leg not in self.feet]
            raise ValueError(f"feet needs all four legs lf, rf, rb, lb (missing: {missing})")
        return self


class EvaluationConfig(StrictModel):
    """The fixed evaluation episodes: an explicit list, or ``count`` cases drawn from ``seed``."""

    count: int = Field(
        20, gt=0, le=100_000, description="Number of generated cases (when no list is given)."
    )
    seed: int = Field(12345, ge=0, description="Seed of the generated cases (numpy, >= 0).")
    episodes: list[EvalEpisodeConfig] | None = Field(
        None, description="Explicit cases; when given, count and seed are ignored."
    )


def _plate_form(value: Any) -> str | None:
    """Which form a task's ``plate`` takes: a path, an inline plate, or neither (an error)."""
    if isinstance(value, str | Path):
        return "<path>"
    if isinstance(value, dict | PlateConfig):
        return "<inline>"
    return None


#: A plate file path or an inline plate. Choosing the member by the value's type (not by trying
#: both) makes an inline mistake report its real key, ``plate.lattice.pitch``, instead of
#: ``plate.str: Input should be a valid string``. The tags are left out of error key paths.
PlateRef = Annotated[
    Annotated[str, Tag("<path>")] | Annotated[PlateConfig, Tag("<inline>")],
    Discriminator(
        _plate_form,
        custom_error_type="plate_form",
        custom_error_message="must be the path of a plate YAML file or an inline plate mapping",
    ),
]


class TaskConfig(StrictModel):
    """A gait-planning task: plate, robot, episode distribution, reward and termination."""

    name: str = Field(description="Task name; also the gymnasium id suffix.")
    description: str = Field("", description="One line for humans.")
    plate: PlateRef = Field(
        description="Path of the plate YAML (envs/plates/*.yaml), or a plate defined inline with "
        "the same schema (for task-specific patches)."
    )
    robot: str = Field("envs/robots/spibot.yaml", description="Path of the robot YAML.")
    base_yaw_rad: float = Field(
        0.0,
        ge=-2 * math.pi,
        le=2 * math.pi,
        description="Base yaw during the task, rad, within [-2 pi, 2 pi].",
    )
    start_goal: StartGoalConfig
    plugging: PluggingConfig | None = Field(
        None, description="Random plugging regenerated per episode; None keeps the plate's own."
    )
    stability_threshold_mm: float = Field(
        5.0,
        ge=0.0,
        description="Minimum stability margin (base centre to the nearest support-triangle edge) "
        "of a stable step, mm; landable actions must meet it.",
    )
    stable_margin_mm: float | None = Field(
        None,
        ge=0.0,
        description="Margin (mm) a step needs to count as stable in the stability-rate metric; "
        "None uses stability_threshold_mm (then every masked step is stable by construction).",
    )
    reward: RewardConfig = Field(default_factory=RewardConfig)
    termination: TerminationConfig
    base_motion: BaseMotionConfig = Field(default_factory=BaseMotionConfig)
    evaluation: EvaluationConfig = Field(default_factory=EvaluationConfig)
    verify_with_pybullet: bool = Field(
        False, description="Re-check every landing and base motion in PyBullet (slow)."
    )
    compiled_masks: bool = Field(
        True,
        description="Compute the landing tables and sample episodes with the compiled (numba) "
        "twins in tubeclimb.env.compiled; the same tables as the numpy reference, only faster.",
    )
    mask_cache: bool = Field(
        True,
        description="Cache landability results by the relative (translation-invariant) stance; "
        "exact, only a speed-up.",
    )


def load_task(path: str | Path) -> tuple[TaskConfig, Path]:
    """Load a task YAML; also return its folder, against which its plate/robot paths resolve.

    Beyond the schema, the robot must fit the plate (:mod:`tubeclimb.plate.fit`: the toe enters
    a hole, a foot can step to another hole, the stance and the start region lie on the plate).
    The check builds the plate, so it is imported here lazily, the one place where the config
    layer calls the plate layer: every caller then learns of a misfit before anything is
    computed, cached or written.
    """
    from tubeclimb.plate.fit import check_task_fits

    file = Path(path)
    task = load_model(TaskConfig, file)
    base_dir = file.resolve().parent
    check_task_fits(task, base_dir, str(file))
    return task, base_dir


def robot_path(task: TaskConfig, base_dir: Path) -> Path:
    """The robot YAML path of ``task``, resolved like every other config path."""
    return resolve_path(task.robot, base_dir)
